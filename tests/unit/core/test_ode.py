"""rsplan.core.ode against SciPy's solve_ivp(method="DOP853"): the same steps, the same numbers,
the same event times, on systems with closed-form solutions, and the closed forms themselves."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp as scipy_solve_ivp

from rsplan.core.ode import brentq, solve_ivp


def _pendulum(t, y):
    return np.array([y[1], -np.sin(y[0]) + 0.1 * np.cos(t)])


def _rotation(t, y):  # y' = W(t) y, a 3-D rotation with a time-varying rate
    w = np.array([np.sin(t), 0.5, np.cos(2 * t)])
    W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    return W @ y


def _both(fun, span, y0, **kw):
    ours = solve_ivp(fun, span, y0, method="DOP853", dense_output=True, **kw)
    ref = scipy_solve_ivp(fun, span, y0, method="DOP853", dense_output=True, **kw)
    return ours, ref


@pytest.mark.parametrize("fun, y0, span", [
    (_pendulum, [1.0, 0.0], (0.0, 20.0)),
    (_rotation, [1.0, 0.0, 0.0], (0.0, 10.0)),
    (_pendulum, [0.3, -0.2], (5.0, -3.0)),  # backwards
    (lambda t, y: -y, [2.0], (0.0, 0.0)),  # an empty interval
])
@pytest.mark.parametrize("tol", [(1e-10, 1e-12), (1e-6, 1e-9)])
def test_same_steps_and_numbers_as_scipy(fun, y0, span, tol):
    ours, ref = _both(fun, span, y0, rtol=tol[0], atol=tol[1])
    assert ours.status == ref.status == 0 and ours.success
    np.testing.assert_array_equal(ours.t, ref.t)
    np.testing.assert_allclose(ours.y, ref.y, rtol=0, atol=1e-15)
    tt = np.linspace(min(span), max(span), 97)
    np.testing.assert_allclose(ours.sol(tt), ref.sol(tt), rtol=0, atol=1e-15)
    np.testing.assert_allclose(ours.sol(tt[5]), ref.sol(tt[5]), rtol=0, atol=1e-15)
    assert ours.nfev == ref.nfev


def test_the_closed_form_of_a_linear_system():
    """y' = A y with A skew (a rotation at 1 rad/s): y(t) = R(t) y0, to the tolerance asked."""
    A = np.array([[0.0, -1.0], [1.0, 0.0]])
    r = solve_ivp(lambda t, y: A @ y, (0.0, 7.0), [1.0, 0.0], rtol=1e-12, atol=1e-14)
    t = np.linspace(0, 7, 50)
    np.testing.assert_allclose(r.sol(t), np.vstack([np.cos(t), np.sin(t)]), atol=1e-11)


def _limit(bound, sign):
    def ev(t, y):
        return sign * (y[0] - bound)
    ev.terminal, ev.direction = True, -1.0
    return ev


@settings(max_examples=25, deadline=None)
@given(st.floats(0.2, 0.95), st.floats(-0.95, -0.2))
def test_terminal_events_where_scipy_finds_them(upper, lower):
    """A joint-limit event (a terminal event crossing downward) stops both at the same time."""
    events = [_limit(upper, -1.0), _limit(lower, 1.0)]
    ours, ref = _both(_pendulum, (0.0, 30.0), [0.0, 1.0], rtol=1e-10, atol=1e-12, events=events)
    assert ours.status == ref.status == 1
    for a, b in zip(ours.t_events, ref.t_events):
        assert len(a) == len(b) <= 1
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-13)
    hit = next(e for e in ours.t_events if len(e))
    assert abs(ours.sol(float(hit[0]))[0] - (upper if ours.t_events[0].size else lower)) < 1e-9
    np.testing.assert_array_equal(ours.t, ref.t)


def test_brentq_matches_scipy():
    from scipy.optimize import brentq as scipy_brentq

    for f, a, b in [(np.cos, 0.0, 3.0), (lambda x: x ** 3 - 2 * x - 5, 2.0, 3.0), (lambda x: np.exp(x) - 7, -1.0, 9.0)]:
        assert abs(brentq(f, a, b, 4 * np.finfo(float).eps, 4 * np.finfo(float).eps)
                   - scipy_brentq(f, a, b, xtol=4 * np.finfo(float).eps, rtol=4 * np.finfo(float).eps)) < 1e-15


def test_only_dop853_and_only_terminal_events():
    with pytest.raises(ValueError, match="DOP853"):
        solve_ivp(lambda t, y: y, (0, 1), [1.0], method="RK45")

    def ev(t, y):
        return y[0]
    with pytest.raises(ValueError, match="terminal"):
        solve_ivp(lambda t, y: y, (0, 1), [1.0], events=[ev])


def test_complex_states_integrate_like_scipy():
    ours, ref = _both(lambda t, y: 1j * y, (0.0, 3.0), np.array([1.0 + 0j]), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(ours.y, ref.y, atol=1e-15)
