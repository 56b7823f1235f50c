# The states of the coupled bias check on disks (benchmarks/studies/coupled_bias.py, name
# coupled_bias_disks): N = 1024 bidisperse disks (D 1 : 1.4, half and half) at gamma_dot = 1e-5,
# the default scheme, phi = 0.84 (at the disks' jamming); strain 21 with 5 discarded, a
# snapshot every strain (the last 16 are the check's states).
# Run from the repository root:
#   sheargear sweep configs/sweeps/studies/coupled_disks_1e-5.yaml -o RUNS/coupled_disks_1e-5
base: {shape: {name: disk},
       mixture: [{D: 1.0, fraction: 0.5}, {D: 1.4, fraction: 0.5}],
       N: 1024, phi: 0.84, gamma_dot: 1.0e-05, strain: 21.0, transient: 5.0,
       sample_interval: 0.01, snapshot_interval: 1.0, checkpoint: {strain: 1.0}}
axes: {phi: [0.84]}
combine: grid
threads_per_worker: 1
retries: 1
