"""sweeps over parameter grids: many runs, locally or on a cluster."""
