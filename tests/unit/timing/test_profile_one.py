"""The one-time Python-float rates (an integrator's right-hand side) are numpy's, bit for bit."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rsplan.planar.trajectory import Segment
from rsplan.timing.quintic import polyint, polyval, quintic


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 5.0), st.sampled_from([4.0, 20.0, 33.0]), st.floats(-1e-4, 1e-4), st.floats(-1.0, 40.0),
       st.floats(-3.0, 3.0), st.floats(-3.0, 3.0))
def test_progress_and_pose_rate_at_one_time_are_numpys(distance, duration, a5, t, dx, dpsi):
    prof = quintic(distance, duration, 0.01, a5)
    assert prof.progress_rate_one(t) == float(prof.progress_rate(t))
    seg = Segment(start=np.array([0.3, -0.2, 0.1]), end=np.array([0.3 + dx, -0.2, 0.1 + dpsi]), profile=prof, t0=1.5)
    assert seg.pose_rate_one(t) == seg.pose_rate(t).tolist()


def test_a_zero_profile_has_no_rate():
    prof = quintic(0.0, 20.0, 0.01)
    assert prof.progress_rate_one(3.0) == 0.0 == float(prof.progress_rate(3.0))


_COEF = st.lists(st.floats(-1e6, 1e6) | st.sampled_from([0.0, -0.0]), min_size=1, max_size=7)


@settings(max_examples=300, deadline=None)
@given(_COEF, st.floats(-50.0, 50.0) | st.sampled_from([0.0, -0.0]))
def test_polyval_and_polyint_are_numpys_bit_for_bit(coef, x):
    from numpy.polynomial import polynomial as P

    c = np.array(coef)
    xs = np.array([x, 2.0 * x, -x])
    assert np.array_equal(polyval(xs, c), P.polyval(xs, c)) and polyval(x, c) == P.polyval(x, c)
    assert np.signbit(polyval(x, c)) == np.signbit(P.polyval(x, c))
    ours, theirs = polyint(c), P.polyint(c)
    assert ours.tobytes() == theirs.tobytes()  # bit for bit, the sign of a zero included
