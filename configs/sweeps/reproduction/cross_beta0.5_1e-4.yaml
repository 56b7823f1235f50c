# Reproduction, stage 1: cross_beta0.5 at gamma_dot = 1e-4, the paper's N, strain 30
# (transient 5), 9 packing fractions around the paper's phi_J ~ 0.72 (Fig. 5's line), denser near it;
# the default scheme. Run from the repository root (see results/reproduction/README.md):
#   sheargear sweep configs/sweeps/reproduction/cross_beta0.5_1e-4.yaml -o RUNS/cross_beta0.5_1e-4
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.55, gamma_dot: 1.0e-04, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0}}
axes: {phi: [0.55, 0.63, 0.68, 0.7, 0.71, 0.72, 0.73, 0.75, 0.78]}
combine: grid
threads_per_worker: 1
retries: 1
