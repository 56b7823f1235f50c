"""jit flags, in one place, and where compiled kernels are cached."""

import hashlib
import os

import numba
from numba.core import caching


KERNELS = os.path.dirname(os.path.abspath(__file__))

# How long the OpenMP threads of the parallel kernels spin between regions before they sleep:
# libgomp's 300 000 iterations make a 2-thread step tens of times slower while other processes
# hold the cores, 1000 costs nothing on an idle machine (docs/performance.md, "A step on a busy
# machine"). libgomp reads it when it loads, at the first parallel kernel; a user's own
# GOMP_SPINCOUNT or OMP_WAIT_POLICY wins.
SPIN_COUNT = "1000"
if "GOMP_SPINCOUNT" not in os.environ and "OMP_WAIT_POLICY" not in os.environ:
    os.environ["GOMP_SPINCOUNT"] = SPIN_COUNT


def kernel_cache_dir():
    """The directory of sheargear's compiled kernels, keyed by the source of every kernel
    module.

    Numba checks only the file of the function it loads from its cache: a cached
    dynamics.advance keeps running an old contacts.pair_forces inlined into it after
    contacts.py changes (numba PR #8396 is unmerged). Keying the directory by all kernel
    sources makes any edit start from a clean cache, so a stale, wrong force can never run.
    NUMBA_CACHE_DIR, if set, is the base directory.
    """
    h = hashlib.sha256()
    for name in sorted(os.listdir(KERNELS)):
        if name.endswith(".py"):
            with open(os.path.join(KERNELS, name), "rb") as fh:
                text = fh.read()
            if b"njit" in text:
                h.update(name.encode() + b"\0" + text)
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
        "sheargear")
    return os.path.join(base, f"numba-{numba.__version__}-{h.hexdigest()[:16]}")


class _KernelCacheLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
    """Numba's cache locator for the functions defined in this folder, and for no others:
    they go to kernel_cache_dir(); everyone else's code keeps numba's own choice (no global
    numba.config.CACHE_DIR is set)."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = os.path.join(_DIR, self.get_suitable_cache_subpath(py_file))

    def get_cache_path(self):
        return self._cache_path

    @classmethod
    def from_function(cls, py_func, py_file):
        if os.path.dirname(os.path.abspath(py_file)) != KERNELS:
            return None
        return super().from_function(py_func, py_file)


_DIR = kernel_cache_dir()
if _KernelCacheLocator not in caching.CacheImpl._locator_classes:
    caching.CacheImpl._locator_classes.insert(0, _KernelCacheLocator)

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
