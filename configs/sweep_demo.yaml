# sheargear sweep demo: the embedded demo's crosses (beta = 0.5, N = 256) at three packing
# fractions around jamming (phi_J ~ 0.75) and two seeds, on the local pool: 6 x 1.0e8
# particle-steps, minutes on a few cores; `sheargear sweep configs/sweep_demo.yaml --dry-run`
# prints the estimate for this machine. Rerun the same command to continue after Ctrl-C.
base:                         # or a file relative to this one, e.g. base: demo.yaml
  shape: {name: cross, alpha: 4.0, beta: 0.5}
  N: 256
  phi: 0.72                   # set per point by the axes below
  gamma_dot: 1.0e-3
  dt: 0.02
  strain: 8.0
  transient: 2.0
  sample_interval: 0.005
  snapshot_interval: 0.5
axes:
  phi: {start: 0.70, stop: 0.78, num: 3}   # 0.70, 0.74, 0.78
  seed: [1, 2]
combine: grid                 # every phi with every seed
output_dir: sweep_demo        # relative to the current directory
threads_per_worker: 1         # workers default to the cores available / threads_per_worker
retries: 1
# A rate ladder instead: each gamma_dot starts from the final state of the one before (use
# integer strains so that the Lees-Edwards offset is 0 at each hand-over).
#   axes: {phi: [0.74], gamma_dot: [1.0e-3, 3.0e-4, 1.0e-4]}
#   ladder: gamma_dot
