# The default scheme on the reproduction's beta = 0.5 cross point at phi = 0.55, gamma_dot =
# 1e-5 (configs/sweeps/reproduction/cross_beta0.5_1e-5.yaml) with seeds 2 to 5 (the
# reproduction's is seed 1): the reference of rkc_seed2_..., rkc_seed3_... and
# rkc_damping_seeds_1e-5_cross_beta0.5.yaml.
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/default_seed2_1e-5_cross_beta0.5.yaml -o RUNS/default_seed2_1e-5_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.55, gamma_dot: 1.0e-05, strain: 30.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0}}
axes: {seed: [2, 3, 4, 5]}
combine: grid
threads_per_worker: 1
retries: 1
