"""Quintic velocity profile of a segment (Eq. 37-40) and the paper's Table 4."""
from __future__ import annotations

import numpy as np
import pytest

from rsplan.timing.quintic import a5_nonnegative_range, quintic

TE, DT = 20.0, 0.05
S = 400


def paper_sums(s, dt):
    """A_2..A_5 and their closed forms as printed under Eq. 40."""
    i = np.arange(1, s + 1, dtype=float)
    direct = {p: float(np.sum((i * dt) ** p)) for p in (2, 3, 4, 5)}
    printed = {2: s * (s + 1) * (2 * s + 1) / 6 * dt ** 2,
               3: s ** 2 * (s + 1) ** 2 / 4 * dt ** 3,
               4: s * (s + 1) * (6 * s ** 3 + 9 * s ** 2 + s - 1) / 30 * dt ** 4,
               5: s ** 2 * (s + 1) * (2 * s ** 3 + 4 * s ** 2 + s - 1) / 12 * dt ** 5}
    return direct, printed


def test_paper_sums_closed_forms():
    direct, printed = paper_sums(S, DT)
    for p in (2, 3, 4, 5):
        assert printed[p] == pytest.approx(direct[p], rel=1e-13)


def own_solve(d, te, dt, a5):
    """Eq. 39 written out with the paper's A_p (B = d / dt), solved independently."""
    s = int(round(te / dt))
    A, _ = paper_sums(s, dt)
    M = np.array([[te ** 2, te ** 3, te ** 4], [2 * te, 3 * te ** 2, 4 * te ** 3], [A[2], A[3], A[4]]])
    rhs = np.array([-a5 * te ** 5, -5 * a5 * te ** 4, d / dt - a5 * A[5]])
    return np.linalg.solve(M, rhs)


def eq40_a5_zero(d, te, dt):
    """Eq. 40 as printed, at a5 = 0 (where its a5 terms vanish)."""
    s = int(round(te / dt))
    _, A = paper_sums(s, dt)
    B = d / dt
    den = A[4] - 2 * A[3] * te + A[2] * te ** 2
    return np.array([te ** 2 * B / den, -2 * te * B / den, B / den])


@pytest.mark.parametrize("d", [3.9296, 5.1478, 0.37, 12.0])
def test_coefficients_against_independent_solutions(d):
    p = quintic(d, TE, DT)
    a = p.coefficients
    assert a[0] == 0 and a[1] == 0 and a[5] == 0
    np.testing.assert_allclose(a[2:5], own_solve(d, TE, DT, 0.0), rtol=1e-10)
    np.testing.assert_allclose(a[2:5], eq40_a5_zero(d, TE, DT), rtol=1e-10)
    # With a5 = 0 the profile is c t^2 (te - t)^2, and the integral rule gives c = 30 d / te^5.
    c = 30 * d / TE ** 5
    np.testing.assert_allclose(quintic(d, TE, DT, rule="integral").coefficients[2:5],
                               [c * TE ** 2, -2 * c * TE, c], rtol=1e-12)


def test_table4_segment_1():
    a = quintic(3.9296, TE, DT).coefficients
    assert round(a[2], 4) == 0.0147
    assert round(a[3], 4) == -0.0015
    assert a[4] == pytest.approx(3.6840e-5, abs=5e-10)  # printed to 5 significant figures


def test_table4_segment_2():
    a = quintic(5.1478, TE, DT).coefficients
    assert round(a[2], 4) == 0.0193
    assert round(a[3], 4) == -0.0019
    # Pinned: the paper prints a4 = 4.8140e-5, a typo. The exact solution is 4.8261e-5: with
    # a5 = 0, a4 = a2 / te^2 for both segments (segment 1: 0.014736 / 400 = 3.6840e-5, as
    # printed), and the paper's own a2 = 0.0193 gives 0.0193 / 400 = 4.825e-5, not 4.814e-5.
    assert a[4] == pytest.approx(4.8261e-5, abs=5e-10)
    assert abs(a[4] - 4.8140e-5) > 1e-7
    assert a[4] == pytest.approx(a[2] / TE ** 2, rel=1e-6)


@pytest.mark.parametrize("a5", [0.0, 1e-7, -3e-7, 2e-6])
@pytest.mark.parametrize("rule", ["sum", "integral"])
def test_boundary_conditions(a5, rule):
    d = 3.9296
    p = quintic(d, TE, DT, a5, rule=rule)
    a = p.coefficients
    assert a[5] == a5
    P = np.polynomial.polynomial
    v, dv = (lambda t: P.polyval(t, a)), (lambda t: P.polyval(t, P.polyder(a)))
    scale = d / TE
    assert abs(v(0.0)) < 1e-15 and abs(v(TE)) < 1e-12 * scale
    assert abs(dv(0.0)) < 1e-15 and abs(dv(TE)) < 1e-12 * scale / TE
    if rule == "sum":
        t = np.arange(1, S + 1) * DT
        assert np.sum(v(t)) * DT == pytest.approx(d, rel=1e-12)  # Eq. 39's displacement
        np.testing.assert_allclose(a[2:5], own_solve(d, TE, DT, a5), rtol=1e-9, atol=1e-16)
    else:
        assert P.polyval(TE, P.polyint(a)) == pytest.approx(d, rel=1e-12)
    assert p.travelled == pytest.approx(P.polyval(TE, P.polyint(a)), rel=1e-14)
    # Progress runs from 0 to 1, and its rate integrates to it.
    assert p.progress(0.0) == 0.0
    assert p.progress(TE) == pytest.approx(1.0, abs=1e-14)
    assert p.progress(-1.0) == 0.0 and p.progress(TE + 5) == pytest.approx(1.0, abs=1e-14)
    t = np.linspace(0, TE, 4001)
    np.testing.assert_allclose(np.trapezoid(p.progress_rate(t), t), 1.0, rtol=1e-6)
    mid = TE * 0.37
    h = 1e-5
    assert p.progress_rate(mid) == pytest.approx((p.progress(mid + h) - p.progress(mid - h)) / (2 * h), rel=1e-6)


def test_sum_and_integral_rules_differ_only_slightly():
    a = quintic(3.9296, TE, DT).coefficients
    b = quintic(3.9296, TE, DT, rule="integral").coefficients
    assert not np.array_equal(a, b)
    np.testing.assert_allclose(a, b, rtol=1e-4)


def test_a5_nonnegative_range():
    d = 3.9296
    lo, hi = a5_nonnegative_range(d, TE, DT)
    assert lo < 0 < hi
    t = np.linspace(0, TE, 20001)
    for a5 in (lo, hi, 0.5 * lo, 0.5 * hi):
        assert quintic(d, TE, DT, a5).velocity(t).min() >= -1e-9 * d
    for a5 in (lo * 1.05, hi * 1.05):
        assert quintic(d, TE, DT, a5).velocity(t).min() < 0


def test_progress_is_monotone_for_nonnegative_velocity():
    p = quintic(5.1478, TE, DT)
    t = np.linspace(0, TE, 2001)
    assert np.all(p.velocity(t) >= -1e-12)
    assert np.all(np.diff(p.progress(t)) >= -1e-12)


@pytest.mark.parametrize("kw", [dict(duration_s=0.0, interval_s=0.05), dict(duration_s=20.0, interval_s=0.03),
                                dict(duration_s=0.1, interval_s=0.05)])
def test_bad_timing_raises(kw):
    with pytest.raises(ValueError):
        quintic(1.0, kw["duration_s"], kw["interval_s"])


def test_unknown_rule():
    with pytest.raises(ValueError, match="rule"):
        quintic(1.0, TE, DT, rule="simpson")
