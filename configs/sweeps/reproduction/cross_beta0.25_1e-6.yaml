# Reproduction, stage 2: cross_beta0.25 at gamma_dot = 1e-6, the paper's slowest rate, N = 512,
# strain 30 (transient 5), at packing fractions of the 1e-5 sweep: those below phi_J ~ 0.78
# (the paper), where p/gamma_dot at 1e-5 and 1e-6 is compared for phi_1, and the two
# just above 1e-5's phi_2 (Z past Z_iso = 6 there), for phi_2 at this rate. The rkc scheme with
# damping 5 at tol 0.01 D: within the 1 % targets of the paper's Heun on beta = 0.5 crosses at
# 1e-6 (113x fewer force evaluations) and on beta = 0.25 and 1 crosses at their jamming at
# 1e-5, its steady states at phi = 0.55 and 1e-5 within errors of the default's over five seeds
# (docs/performance.md). Run from the repository root (see results/reproduction/README.md):
#   sheargear sweep configs/sweeps/reproduction/cross_beta0.25_1e-6.yaml -o RUNS/cross_beta0.25_1e-6
base: {shape: {name: cross, alpha: 4.0, beta: 0.25},
       N: 512, phi: 0.6, gamma_dot: 1.0e-06, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: rkc, rkc_damping: 5.0, tol: 0.01}
axes: {phi: [0.6, 0.68, 0.73, 0.76, 0.77, 0.78]}
combine: grid
threads_per_worker: 1
retries: 1
