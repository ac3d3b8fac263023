"""rsplan.core.splines against SciPy's CubicHermiteSpline and CubicSpline (not-a-knot), and
against what a cubic spline must reproduce exactly (a cubic polynomial)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from rsplan.core.splines import Hermite, not_a_knot


def _grid(seed, n):
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.uniform(0.05, 1.0, n)), rng


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 40), st.integers(1, 4))
def test_hermite_matches_scipy(seed, n, m):
    x, rng = _grid(seed, n)
    y, dy = rng.standard_normal((n, m)), rng.standard_normal((n, m))
    t = np.concatenate([rng.uniform(x[0] - 0.5, x[-1] + 0.5, 50), x])
    ref = CubicHermiteSpline(x, y, dy, axis=0)
    ours = Hermite(x, y, dy)
    np.testing.assert_allclose(ours(t), ref(t), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ours(t, 1), ref(t, 1), rtol=1e-12, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(4, 300), st.integers(1, 3))
def test_not_a_knot_matches_scipy(seed, n, m):
    x, rng = _grid(seed, n)
    y = rng.standard_normal((n, m))
    t = np.concatenate([rng.uniform(x[0], x[-1], 60), x])
    np.testing.assert_allclose(not_a_knot(x, y)(t), CubicSpline(x, y, axis=0)(t), rtol=1e-10, atol=1e-10)


def test_a_cubic_is_reproduced_exactly():
    x = np.linspace(0.0, 3.0, 9) ** 1.3
    p = lambda s: 2 * s ** 3 - s ** 2 + 0.5 * s - 4  # noqa: E731
    t = np.linspace(0, x[-1], 41)
    np.testing.assert_allclose(not_a_knot(x, p(x))(t), p(t), atol=1e-11)
    np.testing.assert_allclose(Hermite(x, p(x), 6 * x ** 2 - 2 * x + 0.5)(t, 1), 6 * t ** 2 - 2 * t + 0.5, atol=1e-11)


def test_bad_grids_are_refused():
    with pytest.raises(ValueError, match="increasing"):
        Hermite([0.0, 0.0, 1.0], np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="4 points"):
        not_a_knot([0.0, 1.0, 2.0], np.zeros(3))
