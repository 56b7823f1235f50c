# The default scheme with its steps limited by the measured spectral radius (stability:
# measured, dt 2x the a-priori bound by default) at gamma_dot = 1e-5: the reproduction's
# beta = 0.5 cross points (configs/sweeps/reproduction/cross_beta0.5_1e-5.yaml: same N, seed,
# strain, transient and sampling, so the same prepared states) above (phi = 0.78), near (0.70)
# and below (0.55) jamming. Compared with the default by
#   python benchmarks/studies/rkc_vs_default.py
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/measured_1e-5_cross_beta0.5.yaml -o RUNS/measured_1e-5_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.78, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: adaptive, stability: measured}
axes: {phi: [0.78, 0.7, 0.55]}
combine: grid
threads_per_worker: 1
retries: 1
