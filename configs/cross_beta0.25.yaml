# Paper scene (Marschall & Teitel, Sec. 2): N = 512 crosses, alpha = 4, beta = 0.25, near their
# jamming point phi_J ~ 0.78, at the paper's smallest-but-one rate and step.
# Cost at the paper's setting: strain 110 / (gamma_dot dt = 2e-7) = 5.5e8 Heun steps
# = 2.8e11 particle-steps, about 1.5 days at 2e6 particle-steps/s (see README, Performance).
# For the other rates use --gamma-dot 1e-4 (10x cheaper) or 1e-6 (10x dearer).
shape: {name: cross, alpha: 4.0, beta: 0.25}
N: 512
phi: 0.78
gamma_dot: 1.0e-5
dt: 0.02
integrator: heun
strain: 110.0
transient: 10.0
sample_interval: 0.01
snapshot_interval: 1.0
seed: 1
output: cross_beta0.25.h5
