# Paper scene (Sec. 5.1, Ref. [12]): N = 1024 bidisperse spherocylinders, alpha = 4, half with
# D_s = 1 and half with D_b = 1.4, near their jamming point phi_J ~ 0.906, at gamma_dot = 1e-5.
# Cost (benchmarks/results/budget.md, 2 cores): the default scheme (adaptive, dt_max at the
# stability bound) runs about 12.6 strain units per hour here, strain 110 in 8.7 h;
# the paper's exact protocol (add `integrator: heun` and `dt: 0.02`) runs 1.29 per hour,
# 85 h. Accuracy of the default: README, Performance.
shape: {name: rod, alpha: 4.0}
mixture:
  - {D: 1.0, fraction: 0.5}
  - {D: 1.4, fraction: 0.5}
N: 1024
phi: 0.90
gamma_dot: 1.0e-5
strain: 110.0
transient: 10.0
sample_interval: 0.01
snapshot_interval: 1.0
seed: 1
output: rods_alpha4.h5
