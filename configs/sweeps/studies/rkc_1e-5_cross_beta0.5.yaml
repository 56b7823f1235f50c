# The rkc scheme against the default at gamma_dot = 1e-5: the reproduction's beta = 0.5 cross
# points (configs/sweeps/reproduction/cross_beta0.5_1e-5.yaml: same N, seeds, strain, transient
# and sampling, so the same prepared states) run with integrator rkc. Compared point by point by
#   python benchmarks/studies/rkc_vs_default.py
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/rkc_1e-5_cross_beta0.5.yaml -o RUNS/rkc_1e-5_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.55, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: rkc}
axes: {phi: [0.55, 0.63, 0.68, 0.7, 0.71]}
combine: grid
threads_per_worker: 1
retries: 1
