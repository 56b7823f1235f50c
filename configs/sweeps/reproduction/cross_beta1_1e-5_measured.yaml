# Reproduction, stage 2: cross_beta1 at gamma_dot = 1e-5, the paper's N, strain 30
# (transient 5), the packing fractions above 0.66 (those below: cross_beta1_1e-5.yaml) with the
# default scheme's steps limited by the measured spectral radius (stability: measured), whose
# bias against the paper's Heun on these crosses' own steady state (phi = 0.645) is within
# the 1 % targets at half the default's force evaluations (docs/performance.md,
# coupled_bias_shapes). Run from the repository root (see results/reproduction/README.md):
#   sheargear sweep configs/sweeps/reproduction/cross_beta1_1e-5_measured.yaml -o RUNS/cross_beta1_1e-5_measured
base: {shape: {name: cross, alpha: 4.0, beta: 1.0},
       N: 512, phi: 0.67, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: adaptive, stability: measured}
axes: {phi: [0.67, 0.68, 0.7, 0.73]}
combine: grid
threads_per_worker: 1
retries: 1
