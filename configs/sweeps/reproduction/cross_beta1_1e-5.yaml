# Reproduction, stage 2: cross_beta1 at gamma_dot = 1e-5, the paper's N, strain 30
# (transient 5), packing fractions around the paper's phi_J ~ 0.67, denser near it: the
# default scheme up to 0.66 here, the four above it in cross_beta1_1e-5_measured.yaml (the
# measured stability limit, half the force evaluations). Run from the repository root
# (see results/reproduction/README.md):
#   sheargear sweep configs/sweeps/reproduction/cross_beta1_1e-5.yaml -o RUNS/cross_beta1_1e-5
base: {shape: {name: cross, alpha: 4.0, beta: 1.0},
       N: 512, phi: 0.5, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0}}
axes: {phi: [0.5, 0.58, 0.62, 0.645, 0.66]}
combine: grid
threads_per_worker: 1
retries: 1
