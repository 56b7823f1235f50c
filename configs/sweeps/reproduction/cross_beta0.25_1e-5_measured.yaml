# Reproduction, stage 2: cross_beta0.25 at gamma_dot = 1e-5, the paper's N, strain 30
# (transient 5), the packing fractions other than 0.78 (that one: cross_beta0.25_1e-5.yaml)
# with the default scheme's steps limited by the measured spectral radius (stability:
# measured), whose bias against the paper's Heun on these crosses' own steady state
# (phi = 0.78) is within the 1 % targets at half the default's force evaluations
# (docs/performance.md, coupled_bias_beta0.25). Run from the repository root (see
# results/reproduction/README.md):
#   sheargear sweep configs/sweeps/reproduction/cross_beta0.25_1e-5_measured.yaml -o RUNS/cross_beta0.25_1e-5_measured
base: {shape: {name: cross, alpha: 4.0, beta: 0.25},
       N: 512, phi: 0.6, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: adaptive, stability: measured}
axes: {phi: [0.6, 0.68, 0.73, 0.76, 0.77, 0.79, 0.8, 0.83]}
combine: grid
threads_per_worker: 1
retries: 1
