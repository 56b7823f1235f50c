# Reproduction, stage 2: rods at gamma_dot = 1e-5, the paper's N, strain 30 (transient 5),
# 9 packing fractions around the paper's phi_J ~ 0.906 (bidisperse rods, alpha = 4), denser
# near it, listed nearest phi_J first (the order the sweep runs them).
# The default scheme with its largest step at half the a-priori stability bound (dt = 0.133 of
# 0.266): on the rods' own steady state (phi = 0.9, over strain 0.03 from 16 states) the default
# step biases Z by -1.2 % and p/gamma_dot by +1.7 % against the paper's Heun, half of it keeps Z,
# p/gamma_dot and mu within 1 % and the rotation within 0.01 (docs/performance.md,
# coupled_bias_rods). Run from the repository root (see results/reproduction/README.md):
#   sheargear sweep configs/sweeps/reproduction/rods_1e-5.yaml -o RUNS/rods_1e-5
base: {shape: {name: rod, alpha: 4.0},
       mixture: [{D: 1.0, fraction: 0.5}, {D: 1.4, fraction: 0.5}],
       N: 1024, phi: 0.7, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: adaptive, dt: 0.133}
axes: {phi: [0.9, 0.91, 0.89, 0.92, 0.87, 0.94, 0.84, 0.78, 0.7]}
combine: grid
threads_per_worker: 1
retries: 1
