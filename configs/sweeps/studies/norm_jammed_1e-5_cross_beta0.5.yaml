# The error norm of the rkc scheme above jamming: the reproduction's beta = 0.5 cross point at
# phi = 0.78, gamma_dot = 1e-5 (the same prepared state) with rkc under the max, p99 and rms
# norms at 0.03 and 0.01 D. Here the max norm is set by the few fastest particles of a plastic
# event: at 0.03 D rkc takes about 8 force evaluations per t0 under max, 5 under p99 and 2 under
# rms, at 0.01 D 20, 11 and 3.5, against the default's 6 (benchmarks/results/error_norms.md;
# tighter tolerances cost more than the default except under rms). Compared with the default by
#   python benchmarks/studies/rkc_vs_default.py
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/norm_jammed_1e-5_cross_beta0.5.yaml -o RUNS/norm_jammed_1e-5_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.78, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: rkc}
axes: {error_norm: [max, p99, rms], tol: [0.03, 0.01]}
combine: grid
threads_per_worker: 1
retries: 1
