"""jit flags, in one place."""

# error_model="numpy": no Python-style ZeroDivisionError checks in kernels (measured 1.4x on a
# Heun step); fastmath stays off so that results are IEEE-exact and reproducible.
JIT = dict(cache=True, error_model="numpy", fastmath=False, nogil=True)

# The parallel twin. Whether it caches is a measured choice (numba issue #8085: cached
# parallel=True code has run slower than freshly compiled code); see benchmarks/compile_cache.py.
PJIT = dict(JIT, parallel=True)
