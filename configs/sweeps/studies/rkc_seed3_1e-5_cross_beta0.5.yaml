# A third seed of the rkc comparison at gamma_dot = 1e-5, below jamming: the reproduction's
# beta = 0.5 cross point at phi = 0.55 (configs/sweeps/reproduction/cross_beta0.5_1e-5.yaml)
# with seed 3, rkc at tol 0.003 D; default_seed2_1e-5_cross_beta0.5.yaml holds the same point
# with the default scheme. Compared by
#   python benchmarks/studies/rkc_vs_default.py
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/rkc_seed3_1e-5_cross_beta0.5.yaml -o RUNS/rkc_seed3_1e-5_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.55, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0}, seed: 3,
       integrator: rkc}
axes: {tol: [0.003]}
combine: grid
threads_per_worker: 1
retries: 1
