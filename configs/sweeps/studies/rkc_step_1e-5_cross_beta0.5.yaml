# The rkc scheme's step length at gamma_dot = 1e-5, below jamming: the reproduction's
# beta = 0.5 cross point at phi = 0.55 (configs/sweeps/reproduction/cross_beta0.5_1e-5.yaml: same
# N, seed, strain, transient and sampling, so the same prepared states) with rkc at the default
# tolerance 0.03 D and the largest step dt capped at 1, 3 and 10 t0 (uncapped its mean step is
# about 30 t0), seeds 1-3. At this tolerance rkc's contact number Z falls below the default's
# by more than its error; this sweep tells whether the step length or the tolerance sets it.
# Compared with the default by
#   python benchmarks/studies/rkc_vs_default.py
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/rkc_step_1e-5_cross_beta0.5.yaml -o RUNS/rkc_step_1e-5_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.55, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: rkc, tol: 0.03}
axes: {dt: [10.0, 3.0, 1.0], seed: [1, 2, 3]}
combine: grid
threads_per_worker: 1
retries: 1
