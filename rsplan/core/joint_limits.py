"""The push away from the joint-range ends that a null space can add (planar and spatial alike).

A joint is pushed once it is in the outer quarter of its half-range, with the activation
a_k = (|theta_k - mid_k| / half_k - 3/4) / (1/4) clipped to [0, 1], along
g_k = -sign(theta_k - mid_k) a_k^2; w = max_k a_k says how near the nearest end is. The
redundancy resolutions (rsplan.planar.redundancy, rsplan.spatial.path) project g into the null
space of the task Jacobian and scale it by the task rate, so the joint path stays independent of
its timing (the system stays driftless); as w grows, the base-rotation term yields to it.
"""
from __future__ import annotations

import numpy as np

LIMIT_ZONE = 0.75  # a joint is pushed beyond this fraction of its half-range from the middle
LIMIT_GAIN = 2.0  # null-space joint rate per unit of task rate at full activation, rad per reach


def limit_push(theta, ranges) -> tuple[np.ndarray, np.ndarray]:
    """(g (..., n), w (...)): the push away from the joint-range ends and its activation
    (module docstring); zero for joints without limits and inside the quarter zone."""
    theta = np.asarray(theta, dtype=float)
    lo, hi = ranges[:, 0], ranges[:, 1]
    finite = np.isfinite(lo) & np.isfinite(hi)
    mid = np.where(finite, (lo + hi) / 2, 0.0)
    half = np.where(finite, (hi - lo) / 2, 1.0)
    d = (theta - mid) / half
    a = np.where(finite, np.clip((np.abs(d) - LIMIT_ZONE) / (1.0 - LIMIT_ZONE), 0.0, 1.0), 0.0)
    return -np.sign(d) * a * a, a.max(axis=-1)
