# The error norm of the rkc scheme at gamma_dot = 1e-5, below and near jamming: the
# reproduction's beta = 0.5 cross points at phi = 0.55 and 0.70
# (configs/sweeps/reproduction/cross_beta0.5_1e-5.yaml: same N, seed, strain, transient and
# sampling, so the same prepared states) run with rkc under the p99 and rms norms. Tolerances
# [D]: below jamming p99 at about a third and rms at about a tenth of a max-norm tolerance
# take about its mean step (benchmarks/results/error_norms.md), so this grid stands beside the
# max norm at 0.03, 0.01, 0.003, 0.001 D (rkc_1e-5_..., rkc_tol_..., norm_max_...) at matched
# cost. Compared with the default by
#   python benchmarks/studies/rkc_vs_default.py
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/norm_1e-5_cross_beta0.5.yaml -o RUNS/norm_1e-5_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.55, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: rkc}
axes: {phi: [0.55, 0.7], error_norm: [p99, rms], tol: [0.01, 0.003, 0.001, 0.0003]}
combine: grid
threads_per_worker: 1
retries: 1
