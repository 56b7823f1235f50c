"""the physical model: shapes, systems of particles, initial states, the Simulation that steps them, and the limits they set."""
