"""one run from a config file: the config, its HDF5 output, the run loop."""
