# rkc with damping 5 at the tighter tolerance 0.01 D below jamming: the reproduction's beta = 0.5
# cross point at phi = 0.55, gamma_dot = 1e-5, seeds 1-5, the same prepared states as the
# default's (configs/sweeps/reproduction/cross_beta0.5_1e-5.yaml, seed 1, and
# default_seed2_1e-5_cross_beta0.5.yaml, seeds 2-5); beside rkc_damping_1e-5_... and
# rkc_damping_seeds_1e-5_..., the same at tol 0.03 D. Compared by
#   python benchmarks/studies/rkc_vs_default.py
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/rkc_damping_tol_1e-5_cross_beta0.5.yaml -o RUNS/rkc_damping_tol_1e-5_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.55, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: rkc, tol: 0.01, rkc_damping: 5.0}
axes: {seed: [1, 2, 3, 4, 5]}
combine: grid
threads_per_worker: 1
retries: 1
