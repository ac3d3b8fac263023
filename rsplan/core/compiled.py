"""What the compiled kernels share (rsplan.planar.edge_kernel, rsplan.spatial.kernel,
rsplan.spatial.reach_kernel): numba's decorator, whether the kernels run, and the joint-limit
push of one state (rsplan.core.joint_limits.limit_push, operation for operation).

numba is a dependency; without it the decorator is the identity and every caller runs its numpy
code. RSPLAN_KERNEL=0 runs the numpy code too (to time it, or to check the kernels against it).
"""
from __future__ import annotations

import os

import numpy as np

try:  # numba is a dependency; everything still runs (slower) without it
    from numba import njit
except ImportError:  # pragma: no cover - exercised only where numba is missing
    njit = None

jit = njit(cache=True, error_model="numpy") if njit is not None else (lambda f: f)


def uncached(*kernels) -> list[str]:
    """The names of the compiled ``kernels`` (numba dispatchers) that numba's cache holds nothing
    for (the source changed, or this is the first run): numba compiles those on their first call,
    for seconds. Read from numba's own cache index (a private interface, so any surprise there
    reads as "cached"); [] without numba."""
    if not available():
        return []
    out = []
    for f in kernels:
        try:
            if not f._cache._cache_file._load_index():
                out.append(f"{f.py_func.__module__}.{f.py_func.__name__}")
        except Exception:  # numba's internals moved: assume cached
            continue
    return out


FIRST_COMPILE_S = {"planar": 12, "spatial": 32}  # numba's first compile of each pipeline's kernels, CPU s,
# measured on the 2-core machine (NUMBA_CACHE_DIR empty: the paper task, then tasks/spatial/spatial_6dof_reach.toml)


def compile_note(pipeline: str, *kernels) -> str:
    """The status line for a first compile of ``kernels`` (those a plan calls), or "" when numba
    has them cached."""
    if not uncached(*kernels):
        return ""
    return (f"planning: compiling the {pipeline} kernels with numba (the first run after an install or a change; "
            f"about {FIRST_COMPILE_S[pipeline]} s, cached after)")


def available() -> bool:
    """numba is installed and RSPLAN_KERNEL is not "0"."""
    return njit is not None and os.environ.get("RSPLAN_KERNEL", "1") != "0"


@jit
def limit_push_one(theta, ranges, zone):
    """(g (n,), w): rsplan.core.joint_limits.limit_push at one state, ``zone`` its LIMIT_ZONE."""
    n = len(theta)
    g = np.zeros(n)
    w = 0.0
    for k in range(n):
        lo, hi = ranges[k, 0], ranges[k, 1]
        if np.isfinite(lo) and np.isfinite(hi):
            d = (theta[k] - (lo + hi) / 2) / ((hi - lo) / 2)
            a = min(max((abs(d) - zone) / (1.0 - zone), 0.0), 1.0)
            g[k] = -np.sign(d) * a * a
            w = max(w, a)
    return g, w
