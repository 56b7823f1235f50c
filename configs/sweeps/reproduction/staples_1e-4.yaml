# Reproduction, stage 1: staples at gamma_dot = 1e-4, the paper's N, strain 30
# (transient 5), 9 packing fractions around the paper's phi_J ~ 0.60 (Fig. 5's line), denser near it;
# the default scheme. Run from the repository root (see results/reproduction/README.md):
#   sheargear sweep configs/sweeps/reproduction/staples_1e-4.yaml -o RUNS/staples_1e-4
base: {shape: {name: staple, alpha: 4.0},
       N: 1024, phi: 0.45, gamma_dot: 1.0e-04, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0}}
axes: {phi: [0.45, 0.52, 0.56, 0.58, 0.6, 0.62, 0.64, 0.66, 0.7]}
combine: grid
threads_per_worker: 1
retries: 1
