"""what the measurements mean: per-sample observables, order parameters, steady-state statistics, summaries, correlations, jamming."""
