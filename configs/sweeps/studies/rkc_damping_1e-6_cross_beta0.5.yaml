# One paper point at gamma_dot = 1e-6, run whole: N = 512 beta = 0.5 crosses at phi = 0.70,
# strain 110 (transient 10, the paper's protocol), with rkc at damping 5 and tol 0.01 D, the
# setting whose bias against the paper's Heun at this rate and phi is within the 1 % targets at
# 113x fewer force evaluations (docs/performance.md, coupled_bias_1e-6). Its wall time and cost
# counts are what benchmarks/studies/slow_rate_point.py --full reports. Run from the repository
# root:
#   sheargear sweep configs/sweeps/studies/rkc_damping_1e-6_cross_beta0.5.yaml -o RUNS/rkc_damping_1e-6_cross_beta0.5
base: {shape: {name: cross, alpha: 4.0, beta: 0.5},
       N: 512, phi: 0.7, gamma_dot: 1.0e-06, strain: 110.0, transient: 10.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0},
       integrator: rkc, rkc_damping: 5.0, tol: 0.01}
axes: {phi: [0.7]}
combine: grid
threads_per_worker: 1
retries: 1
