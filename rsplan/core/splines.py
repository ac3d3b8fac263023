"""Piecewise cubic interpolation in numpy: the cubic Hermite spline of values and slopes, and the
not-a-knot cubic spline of values (SciPy's CubicHermiteSpline and CubicSpline, the same
formulas), for the run's feedforward table and the hold planner's check, without importing
scipy.interpolate (0.3 s with the scipy.optimize and scipy.special it pulls in).
tests/unit/core/test_splines.py compares both with SciPy's.
"""
from __future__ import annotations

import numpy as np


class Hermite:
    """The C1 piecewise cubic through (x_i, y_i) with slopes dy_i; ``x`` (k,) strictly
    increasing, ``y`` and ``dy`` (k, ...). Called as ``spline(t, nu=0)``: the value (nu = 0) or
    the first derivative (nu = 1) at ``t`` (m,), shape (m, ...); outside [x_0, x_k-1] the end
    cubics extrapolate, as SciPy's."""

    def __init__(self, x, y, dy):
        x, y, dy = np.asarray(x, float), np.asarray(y, float), np.asarray(dy, float)
        if x.ndim != 1 or len(x) < 2 or not np.all(np.diff(x) > 0):
            raise ValueError("Hermite: x must be 1-D, strictly increasing, with 2 points at least")
        if y.shape[0] != len(x) or dy.shape != y.shape:
            raise ValueError("Hermite: y and dy must have one row per x")
        h = np.diff(x).reshape((-1,) + (1,) * (y.ndim - 1))
        slope = np.diff(y, axis=0) / h
        t = (dy[:-1] + dy[1:] - 2 * slope) / h
        # c[0] t^3 + c[1] t^2 + c[2] t + c[3] about x_i (SciPy's PPoly layout)
        self.x = x
        self.c = np.stack([t / h, (slope - dy[:-1]) / h - t, dy[:-1], y[:-1]])

    def __call__(self, t, nu: int = 0) -> np.ndarray:
        t = np.asarray(t, float)
        i = np.clip(np.searchsorted(self.x, t, side="right") - 1, 0, len(self.x) - 2)
        s = (t - self.x[i]).reshape(t.shape + (1,) * (self.c.ndim - 2))
        c3, c2, c1, c0 = (c[i] for c in self.c)
        if nu == 0:
            return ((c3 * s + c2) * s + c1) * s + c0
        if nu == 1:
            return (3 * c3 * s + 2 * c2) * s + c1
        raise ValueError("Hermite: nu must be 0 or 1")


def not_a_knot(x, y) -> Hermite:
    """The cubic spline through (x_i, y_i) with the not-a-knot ends (the third derivative
    continuous at the second and the last-but-one knot), 4 points at least: its slopes from the
    tridiagonal system SciPy's CubicSpline solves, by the Thomas algorithm."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    n = len(x)
    if n < 4:
        raise ValueError("not_a_knot: 4 points at least")
    dx = np.diff(x)
    dxr = dx.reshape((-1,) + (1,) * (y.ndim - 1))
    slope = np.diff(y, axis=0) / dxr
    lower, diag, upper = np.zeros(n), np.zeros(n), np.zeros(n)  # row i: lower[i] s[i-1] + diag s[i] + upper s[i+1]
    b = np.empty_like(y)
    diag[1:-1] = 2 * (dx[:-1] + dx[1:])
    upper[1:-1] = dx[:-1]
    lower[1:-1] = dx[1:]
    b[1:-1] = 3 * (dxr[1:] * slope[:-1] + dxr[:-1] * slope[1:])
    d0, d1 = x[2] - x[0], x[-1] - x[-3]
    diag[0], upper[0] = dx[1], d0
    b[0] = ((dxr[0] + 2 * d0) * dxr[1] * slope[0] + dxr[0] ** 2 * slope[1]) / d0
    diag[-1], lower[-1] = dx[-2], d1
    b[-1] = (dxr[-1] ** 2 * slope[-2] + (2 * d1 + dxr[-1]) * dxr[-2] * slope[-1]) / d1
    # The Thomas algorithm, in Python floats: a row at a time over numpy rows costs more than the
    # arithmetic (the feedforward's splines have thousands of rows and a few columns).
    lo, di, up = lower.tolist(), diag.tolist(), upper.tolist()
    rows = b.reshape(n, -1).tolist()
    cp, dp = [0.0] * n, [None] * n
    cp[0] = up[0] / di[0]
    dp[0] = [v / di[0] for v in rows[0]]
    for i in range(1, n):
        m = di[i] - lo[i] * cp[i - 1]
        cp[i] = up[i] / m
        prev, li = dp[i - 1], lo[i]
        dp[i] = [(v - li * p) / m for v, p in zip(rows[i], prev)]
    for i in range(n - 2, -1, -1):
        nxt, ci = dp[i + 1], cp[i]
        dp[i] = [v - ci * q for v, q in zip(dp[i], nxt)]
    s = np.array(dp, dtype=float).reshape(b.shape)
    return Hermite(x, y, s)
