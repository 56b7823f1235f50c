# Paper scene (Ref. [10]): N = 1024 staples (three alpha = 4 spherocylinders, Fig. 1b) near
# their jamming point phi_J ~ 0.6, at gamma_dot = 1e-5 (the paper's staple rates: 1e-4, 1e-5,
# 5e-6).
# Cost (benchmarks/results/budget.md, 2 cores): the default scheme (adaptive, dt_max at the
# stability bound) runs about 48 strain units per hour here, strain 110 in 2.3 h;
# the paper's exact protocol (add `integrator: heun` and `dt: 0.02`) runs 2.12 per hour,
# 52 h. Accuracy of the default: README, Performance.
shape: {name: staple, alpha: 4.0}
N: 1024
phi: 0.60
gamma_dot: 1.0e-5
strain: 110.0
transient: 10.0
sample_interval: 0.01
snapshot_interval: 1.0
seed: 1
output: staples.h5
