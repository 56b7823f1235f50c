# The max norm of the rkc scheme near jamming at the tighter tolerances [D]: the reproduction's
# beta = 0.5 cross point at phi = 0.70, gamma_dot = 1e-5 (the same prepared state) at 0.01 and
# 0.003 D, the max-norm rows that norm_1e-5_cross_beta0.5.yaml's p99 and rms rows are matched
# to (at 0.03 D the point is in rkc_1e-5_cross_beta0.5.yaml; at phi = 0.55 in rkc_tol_...).
# Compared with the default by
#   python benchmarks/studies/rkc_vs_default.py
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/norm_max_1e-5_cross_beta0.5.yaml -o RUNS/norm_max_1e-5_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.7, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: rkc, error_norm: max}
axes: {tol: [0.01, 0.003]}
combine: grid
threads_per_worker: 1
retries: 1
