# Paper scene (Ref. [10]): N = 1024 staples (three alpha = 4 spherocylinders, Fig. 1b) near
# their jamming point phi_J ~ 0.6, at gamma_dot = 1e-5 (the paper's staple rates: 1e-4, 1e-5,
# 5e-6). Cost at the paper's setting: strain 110 / 2e-7 = 5.5e8 Heun steps = 5.6e11
# particle-steps, about 3 days at 2e6 particle-steps/s (see README, Performance).
shape: {name: staple, alpha: 4.0}
N: 1024
phi: 0.60
gamma_dot: 1.0e-5
dt: 0.02
integrator: heun
strain: 110.0
transient: 10.0
sample_interval: 0.01
snapshot_interval: 1.0
seed: 1
output: staples.h5
