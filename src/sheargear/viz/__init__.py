"""figures and renderings (matplotlib lives only here)."""
