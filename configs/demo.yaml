# sheargear demo: 256 crosses (alpha = 4, beta = 0.5) sheared near their jamming point
# (phi_J ~ 0.75 in the paper). A fast rate and a short ramp, with the default scheme (adaptive
# Heun-Euler), so that it finishes in about 4 s on two cores (plus ~45 s of one-time JIT
# compilation on a fresh install; the paper's Heun, dt = 0.02, takes 45 s). The paper's
# quasistatic rates are 1e-5 and 1e-6 (see configs/cross_beta0.5.yaml).
shape: {name: cross, alpha: 4.0, beta: 0.5}
N: 256
phi: 0.72
gamma_dot: 1.0e-3
strain: 8.0
transient: 2.0
sample_interval: 0.005
snapshot_interval: 0.5
seed: 1
output: demo.h5
