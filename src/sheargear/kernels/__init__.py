"""numba kernels: pure functions over arrays (geometry, box, neighbour lists, contacts, stepping schemes); nothing here imports from the rest of sheargear."""
