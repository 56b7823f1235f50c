# Reproduction, stage 2: cross_beta0.25 at gamma_dot = 1e-5, the paper's N, strain 30
# (transient 5), at the paper's phi_J ~ 0.78 with the default scheme; the eight packing
# fractions around it (0.6-0.83, denser near phi_J) are in cross_beta0.25_1e-5_measured.yaml
# (the measured stability limit, half the force evaluations), checked against the paper's
# Heun on this point's steady state. Run from the repository root (see
# results/reproduction/README.md):
#   sheargear sweep configs/sweeps/reproduction/cross_beta0.25_1e-5.yaml -o RUNS/cross_beta0.25_1e-5
base: {shape: {name: cross, alpha: 4.0, beta: 0.25},
       N: 512, phi: 0.78, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0}}
axes: {phi: [0.78]}
combine: grid
threads_per_worker: 1
retries: 1
