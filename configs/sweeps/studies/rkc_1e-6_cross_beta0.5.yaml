# The paper's slowest rate with the rkc scheme: N = 512 beta = 0.5 crosses at gamma_dot = 1e-6,
# strain 110 (transient 10), at the tolerance that agrees with the default at 1e-5
# (benchmarks/studies/rkc_vs_default.py), phi = 0.70 near jamming and 0.78 above it.
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/rkc_1e-6_cross_beta0.5.yaml -o RUNS/rkc_1e-6_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.7, gamma_dot: 1.0e-06, strain: 110.0, transient: 10.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: rkc, tol: 0.003}
axes: {phi: [0.7, 0.78]}
combine: grid
threads_per_worker: 1
retries: 1
