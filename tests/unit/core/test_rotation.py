"""rsplan.core.rotation against independent computation: MuJoCo's own quaternion functions, the
rotation-matrix algebra, and the axioms (hypothesis over random rotations)."""
from __future__ import annotations

import math

import mujoco
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rsplan.core import outcome
from rsplan.core import rotation as R

ANGLE = st.floats(-3.0, 3.0, allow_nan=False)
VEC = st.tuples(ANGLE, ANGLE, ANGLE)


def _mat(q) -> np.ndarray:
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, np.asarray(q, dtype=float))
    return out.reshape(3, 3)


@settings(max_examples=60, deadline=None)
@given(VEC, VEC, VEC)
def test_mul_rotate_exp_log_agree_with_mujoco(a, b, v):
    qa, qb = R.exp(np.array(a)), R.exp(np.array(b))
    ref = np.zeros(4)
    mujoco.mju_mulQuat(ref, qa, qb)
    assert np.allclose(R.mul(qa, qb), ref, atol=1e-12)
    assert np.allclose(R.rotate(qa, v), _mat(qa) @ np.array(v), atol=1e-12)
    assert np.allclose(_mat(R.mul(qa, qb)), _mat(qa) @ _mat(qb), atol=1e-12)
    rv = np.array(a)
    if np.linalg.norm(rv) < math.pi - 1e-6:  # log is exp's inverse on the open ball of radius pi
        assert np.allclose(R.log(qa), rv, atol=1e-9)
    assert np.allclose(R.mul(qa, R.conj(qa)), R.IDENTITY, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.floats(-179.0, 179.0), st.floats(-89.0, 89.0), st.floats(-179.0, 179.0))
def test_rpy_round_trips_and_is_z_y_x(roll, pitch, yaw):
    q = R.from_rpy_deg([roll, pitch, yaw])
    assert np.allclose(R.rpy_deg(q), [roll, pitch, yaw], atol=1e-9)
    Rz, Ry, Rx = (_mat(R.exp(np.radians(a) * np.eye(3)[i])) for i, a in ((2, yaw), (1, pitch), (0, roll)))
    assert np.allclose(_mat(q), Rz @ Ry @ Rx, atol=1e-12)


def test_yaw_tilt_and_conversions():
    q = R.from_yaw(0.7)
    assert math.isclose(float(R.yaw_of(q)), 0.7, abs_tol=1e-12) and float(R.tilt_of(q)) < 1e-12
    tilted = R.mul(R.exp([0.1, 0.0, 0.0]), q)
    assert math.isclose(float(R.tilt_of(tilted)), 0.1, abs_tol=1e-9)
    assert np.allclose(R.from_xyzw(R.to_xyzw(tilted)), tilted)


def test_every_reason_has_a_kind_and_the_verdicts_are_the_tasks():
    reasons = [v for k, v in vars(outcome).items() if k.startswith("REASON_")]
    kinds = {outcome.reason_kind(r) for r in reasons}
    assert outcome.reason_kind(outcome.REASON_OK) is None and kinds == {None, "proof", "search", "condition"}
    assert outcome.VERDICTS == (outcome.PASS, outcome.FAIL, outcome.UNREALIZABLE)
