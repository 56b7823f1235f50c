# Reproduction, stage 1: rods at gamma_dot = 1e-4, the paper's N, strain 30
# (transient 5), 9 packing fractions around the paper's phi_J ~ 0.906 (bidisperse rods, alpha = 4), denser near it;
# the default scheme. Run from the repository root (see results/reproduction/README.md):
#   sheargear sweep configs/sweeps/reproduction/rods_1e-4.yaml -o RUNS/rods_1e-4
base: {shape: {name: rod, alpha: 4.0},
       mixture: [{D: 1.0, fraction: 0.5}, {D: 1.4, fraction: 0.5}],
       N: 1024, phi: 0.7, gamma_dot: 1.0e-04, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0}}
axes: {phi: [0.7, 0.78, 0.84, 0.87, 0.89, 0.9, 0.91, 0.92, 0.94]}
combine: grid
threads_per_worker: 1
retries: 1
