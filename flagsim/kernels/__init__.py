"""Bottom layer: pure Numba functions on arrays (no config objects, no I/O)."""
