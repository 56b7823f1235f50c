"""sheargear: athermal, overdamped 2D spherocylinder-union particles in steady Lees-Edwards shear."""

__version__ = "0.1.0"
