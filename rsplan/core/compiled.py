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
