# Paper scene (Sec. 5.1, Ref. [12]): N = 1024 bidisperse spherocylinders, alpha = 4, half with
# D_s = 1 and half with D_b = 1.4, near their jamming point phi_J ~ 0.906, at gamma_dot = 1e-5.
# Cost at the paper's setting: strain 110 / 2e-7 = 5.5e8 Heun steps = 5.6e11 particle-steps,
# about 3 days at 2e6 particle-steps/s (see README, Performance).
shape: {name: rod, alpha: 4.0}
mixture:
  - {D: 1.0, fraction: 0.5}
  - {D: 1.4, fraction: 0.5}
N: 1024
phi: 0.90
gamma_dot: 1.0e-5
dt: 0.02
integrator: heun
strain: 110.0
transient: 10.0
sample_interval: 0.01
snapshot_interval: 1.0
seed: 1
output: rods_alpha4.h5
