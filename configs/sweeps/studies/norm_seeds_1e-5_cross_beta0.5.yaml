# Seeds 2 and 3 of the error-norm comparison below jamming: the reproduction's beta = 0.5 cross
# point at phi = 0.55, gamma_dot = 1e-5, with rkc under the p99 and rms norms at 0.003, 0.001
# and 0.0003 D, among them the matches by step length (norm_1e-5_cross_beta0.5.yaml says how)
# of max 0.01 and 0.003 D, whose rows for these seeds are rkc_seed2_... and rkc_seed3_...;
# default_seed2_1e-5_cross_beta0.5.yaml holds the same points with the default scheme.
# Compared by
#   python benchmarks/studies/rkc_vs_default.py
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/norm_seeds_1e-5_cross_beta0.5.yaml -o RUNS/norm_seeds_1e-5_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.55, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: rkc}
axes: {seed: [2, 3], error_norm: [p99, rms], tol: [0.003, 0.001, 0.0003]}
combine: grid
threads_per_worker: 1
retries: 1
