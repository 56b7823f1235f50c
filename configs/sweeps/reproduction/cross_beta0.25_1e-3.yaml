# Reproduction, stage 1: cross_beta0.25 at gamma_dot = 1e-3, the paper's N, strain 30
# (transient 5), 9 packing fractions around the paper's phi_J ~ 0.78, denser near it;
# the default scheme. Run from the repository root (see results/reproduction/README.md):
#   sheargear sweep configs/sweeps/reproduction/cross_beta0.25_1e-3.yaml -o RUNS/cross_beta0.25_1e-3
base: {shape: {name: cross, alpha: 4.0, beta: 0.25},
       N: 512, phi: 0.6, gamma_dot: 1.0e-03, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0}}
axes: {phi: [0.6, 0.68, 0.73, 0.76, 0.77, 0.78, 0.79, 0.8, 0.83]}
combine: grid
threads_per_worker: 1
retries: 1
