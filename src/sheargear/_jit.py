"""jit flags, in one place."""

# error_model="numpy": no Python-style ZeroDivisionError checks in kernels (measured 1.4x on a
# Heun step); fastmath stays off so that results are IEEE-exact and reproducible.
JIT = dict(cache=True, error_model="numpy", fastmath=False, nogil=True)

# The parallel twin. Whether it caches is a measured choice (numba issue #8085: cached
# parallel=True code has run slower than freshly compiled code). benchmarks/compile_cache.py
# (numba 0.68.1, 2-core AMD EPYC, N = 512 crosses, fresh subprocesses): cached code ran at
# 0.93-1.02x of fresh code on 1 thread and 1.2-1.8x on 2 (noise of a shared machine; no sign of
# the slowdown), while not caching would recompile the parallel kernels, ~45 s of the cold
# start, at every start-up instead of a 0.5 s warm start. So it caches. (The step loop runs in
# dynamics.advance, a JIT kernel whose cache entry carries the parallel kernels it calls.)
PJIT = dict(JIT, parallel=True)
