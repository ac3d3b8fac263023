"""The one-time Python-float rates (an integrator's right-hand side) are numpy's, bit for bit."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rsplan.planar.trajectory import Segment
from rsplan.timing.quintic import quintic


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
