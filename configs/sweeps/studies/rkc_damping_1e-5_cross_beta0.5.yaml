# The rkc scheme with stronger damping at gamma_dot = 1e-5: the reproduction's beta = 0.5 cross
# points (configs/sweeps/reproduction/cross_beta0.5_1e-5.yaml: same N, seed, strain, transient
# and sampling, so the same prepared states) at phi = 0.55, 0.70 and 0.78 (seeds 2 and 3 at 0.55:
# rkc_damping_seeds_1e-5_cross_beta0.5.yaml), with rkc
# at its default tolerance 0.03 D and damping eps = 5 instead of 2/13. At 2/13 the stability
# polynomial keeps |R| up to 0.95 on the stiff part of its interval and rkc's steady state
# below jamming has fewer contacts than the default's; at 5, |R| <= 0.38 there
# (benchmarks/studies/coupled_bias.py measures both from the same states). Compared with the
# default by
#   python benchmarks/studies/rkc_vs_default.py
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/rkc_damping_1e-5_cross_beta0.5.yaml -o RUNS/rkc_damping_1e-5_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.55, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: rkc, tol: 0.03, rkc_damping: 5.0}
axes: {phi: [0.55, 0.7, 0.78]}
combine: grid
threads_per_worker: 1
retries: 1
