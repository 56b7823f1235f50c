# Paper scene (Marschall & Teitel, Sec. 2): N = 512 crosses, alpha = 4, beta = 0.5, near their
# jamming point phi_J ~ 0.75, at the paper's smallest-but-one rate.
# For the other rates use --gamma-dot 1e-4 (10x cheaper) or 1e-6 (10x dearer).
# Cost (benchmarks/results/budget.md, 2 cores): the default scheme (adaptive, dt_max at the
# stability bound) runs about 76.8 strain units per hour here, strain 110 in 1.4 h;
# the paper's exact protocol (add `integrator: heun` and `dt: 0.02`) runs 4.65 per hour,
# 24 h. Accuracy of the default: README, Performance.
shape: {name: cross, alpha: 4.0, beta: 0.5}
N: 512
phi: 0.74
gamma_dot: 1.0e-5
strain: 110.0
transient: 10.0
sample_interval: 0.01
snapshot_interval: 1.0
seed: 1
output: cross_beta0.5.h5
