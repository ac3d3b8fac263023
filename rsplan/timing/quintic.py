"""Quintic velocity profile of one straight segment (Eq. 35-40).

v(t) = a0 + a1 t + ... + a5 t^5 (Eq. 37) with v(0) = v(te) = 0, v'(0) = v'(te) = 0 and the
displacement condition of Eq. 39. The paper writes that condition as the sum
sum_{i=1}^{s} v(i dt) dt = d with s = te / dt; ``rule="sum"`` (the default) keeps it, and
``rule="integral"`` uses the exact integral instead. a5 is free (Eq. 41) and 0 by default.

Eq. 40 prints closed forms for a2, a3, a4; they contain typos (a3's a5 A5 t_e^5 term has the
wrong dimension), so the 3x3 linear system of Eq. 39 is solved directly instead.

The angular velocity follows Eq. 38: omega(t) = (d_angular / d_linear) v(t). A segment with no
linear displacement (a pure turn of the end-effector) profiles its angle instead: then v is in
rad/s.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def polyval(x, c):
    """numpy.polynomial.polynomial.polyval(x, c) for 1-D coefficients ``c`` (lowest power first),
    operation for operation (Horner's steps from ``c[-1] + x * 0``), without importing
    numpy.polynomial (4 ms of a run's start). tests/unit/timing/test_profile_one.py compares them."""
    c0 = c[-1] + x * 0
    for i in range(2, len(c) + 1):
        c0 = c[-i] + c0 * x
    return c0


def polyint(c) -> np.ndarray:
    """numpy.polynomial.polynomial.polyint(c) for 1-D coefficients: the antiderivative that is 0
    at 0, operation for operation as numpy computes it (its constant from polyval at 0)."""
    c = np.array(c, dtype=float)
    n = len(c)
    if n == 1 and c[0] == 0:
        c[0] += 0  # as numpy's: a -0.0 becomes 0.0
        return c
    tmp = np.empty(n + 1)
    tmp[0] = c[0] * 0
    tmp[1] = c[0]
    for j in range(1, n):
        tmp[j + 1] = c[j] / (j + 1)
    tmp[0] += 0 - polyval(0, tmp)
    return tmp


@dataclass(frozen=True)
class Profile:
    """Timing of one segment.

    Attributes:
      coefficients: (6,) a0..a5 of v(t), m/s (rad/s for a pure turn).
      duration_s: t_e.
      distance: the displacement the profile was solved for (d_linear, or d_angular if zero).
      travelled: the exact integral of v over [0, t_e]; progress is normalised by it so the
        segment ends exactly at its end pose.
    """

    coefficients: np.ndarray
    duration_s: float
    distance: float
    travelled: float

    def velocity(self, t) -> np.ndarray:
        return polyval(np.asarray(t, dtype=float), self.coefficients)

    def progress(self, t) -> np.ndarray:
        """sigma(t) in [0, 1]: the fraction of the segment covered at time t."""
        integ = polyint(self.coefficients)
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration_s)
        if self.travelled == 0.0:
            return np.where(t >= self.duration_s, 1.0, 0.0) * 0.0
        return polyval(t, integ) / self.travelled

    def progress_rate(self, t) -> np.ndarray:
        """d sigma / dt."""
        if self.travelled == 0.0:
            return np.zeros_like(np.asarray(t, dtype=float))
        return self.velocity(t) / self.travelled

    def progress_rate_one(self, t: float) -> float:
        """d sigma / dt at one time, in Python floats: :meth:`progress_rate`'s Horner steps
        (numpy's polyval, operation for operation) without numpy's per-call cost, for an
        integrator's right-hand side."""
        if self.travelled == 0.0:
            return 0.0
        c = self.coefficients.tolist()
        v = c[-1] + t * 0.0
        for a in reversed(c[:-1]):
            v = a + v * t
        return v / self.travelled


def quintic(distance: float, duration_s: float, interval_s: float, a5: float = 0.0,
            *, rule: str = "sum") -> Profile:
    """Solve Eq. 39 for a2, a3, a4 given a5 (a0 = a1 = 0)."""
    te = float(duration_s)
    if not te > 0:
        raise ValueError("segment duration must be positive")
    if rule == "sum":
        s = int(round(te / interval_s))
        if s < 3 or abs(s * interval_s - te) > 1e-9 * te:
            raise ValueError(f"duration {te} s is not a whole number (>= 3) of intervals {interval_s} s")
        ti = np.arange(1, s + 1) * interval_s
        S = {p: float(np.sum(ti ** p) * interval_s) for p in (2, 3, 4, 5)}
    elif rule == "integral":
        S = {p: te ** (p + 1) / (p + 1) for p in (2, 3, 4, 5)}
    else:
        raise ValueError(f"unknown rule {rule!r}")
    A = np.array([
        [te ** 2, te ** 3, te ** 4],
        [2 * te, 3 * te ** 2, 4 * te ** 3],
        [S[2], S[3], S[4]],
    ])
    rhs = np.array([-a5 * te ** 5, -5 * a5 * te ** 4, distance - a5 * S[5]])
    a2, a3, a4 = np.linalg.solve(A, rhs)
    coef = np.array([0.0, 0.0, a2, a3, a4, a5])
    travelled = float(polyval(te, polyint(coef)))
    return Profile(coefficients=coef, duration_s=te, distance=float(distance), travelled=travelled)


def a5_nonnegative_range(distance: float, duration_s: float, interval_s: float, *,
                         rule: str = "sum") -> tuple[float, float]:
    """The interval of a5 for which v(t) >= 0 on [0, t_e], in closed form.

    With v(0) = v'(0) = v(t_e) = v'(t_e) = 0 the quintic factors as
    v(t) = t^2 (t_e - t)^2 (alpha + beta t) with beta = a5 and alpha = a2 / t_e^2, so v >= 0 on
    [0, t_e] exactly when alpha >= 0 and alpha + beta t_e >= 0. Both are linear in a5 (a2 is,
    by Eq. 39), which gives the interval; it contains 0 for a positive distance. The ends are
    pulled in by 1e-9 (relative) so that, after rounding, v >= 0 still holds at them.
    """
    a2_0 = quintic(distance, duration_s, interval_s, 0.0, rule=rule).coefficients[2]
    da2 = quintic(distance, duration_s, interval_s, 1.0, rule=rule).coefficients[2] - a2_0
    te = float(duration_s)
    lo, hi = -np.inf, np.inf
    for p, q in ((a2_0, da2), (a2_0 / te ** 2, da2 / te ** 2 + te)):  # p + q a5 >= 0
        if q > 0:
            lo = max(lo, -p / q)
        elif q < 0:
            hi = min(hi, -p / q)
        elif p < 0:
            return (np.nan, np.nan)
    shrink = 1.0 - 1e-9
    return float(lo * shrink if lo < 0 else lo / shrink), float(hi * shrink if hi > 0 else hi / shrink)


def sample_times(t0: float, duration_s: float, interval_s: float, *, first: bool) -> np.ndarray:
    """The times a segment from ``t0`` is sampled at, ``interval_s`` apart (a whole number of
    intervals in ``duration_s``), its start left out unless it is the ``first`` segment (the
    previous one ends there)."""
    steps = int(round(duration_s / interval_s))
    tt = t0 + np.linspace(0.0, duration_s, steps + 1)
    return tt if first else tt[1:]
