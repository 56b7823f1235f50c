# A short demo sweep: 3 packing fractions x 2 seeds of the demo's crosses (the default
# adaptive scheme; about 17 s on 2 cores). Run with: sheargear sweep configs/sweeps/demo_sweep.yaml
base: {shape: {name: cross, alpha: 4.0, beta: 0.5}, N: 256, phi: 0.72, gamma_dot: 1.0e-3,
       strain: 8.0, transient: 2.0, sample_interval: 0.005, snapshot_interval: 0.5}
axes: {phi: {start: 0.70, stop: 0.78, num: 3}, seed: [1, 2]}
combine: grid
output_dir: sweep_demo
threads_per_worker: 1
retries: 1
