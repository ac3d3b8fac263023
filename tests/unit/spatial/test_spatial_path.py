"""Spatial Cartesian paths (rsplan.spatial.path) and their execution in MuJoCo (sim.physics.spatial):
the end-effector follows the planned line and attitude, the base turns as the generalized
Jacobian predicts, and MuJoCo, with joint torques only, measures the same base quaternion."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rsplan.core import rotation
from rsplan.spatial import chain as sp
from rsplan.spatial import path as P
from rsplan.model.robot import load_mjmodel
from rsplan.core.errors import SingularityError

ROOT = Path(__file__).resolve().parents[3]
STEP = np.array([0.15, -0.1, 0.1])  # m, the end-effector's move from the keyframe
TURN = np.array([0.0, 0.0, 0.2])  # rad, its attitude's turn (inertial frame)


def _arm(name):
    model = load_mjmodel(ROOT / "mjcf" / f"{name}.xml")
    chain = sp.spatial_chain_from_mjmodel(model)
    qpos = np.array(model.key("start").qpos)
    quat, theta = qpos[3:7], qpos[7:]
    f = sp.frames(chain, theta, quat)
    qe = rotation.from_xyzw(Rotation.from_matrix(f.ee_rot).as_quat())
    return chain, theta, quat, f.ee_pos, qe


def _path(name, *, held=True, mode="pinv", duration=2.0, step=STEP):
    chain, theta, quat, p0, qe = _arm(name)
    quats = [qe, rotation.mul(rotation.exp(TURN), qe)] if held else None
    segs = P.segments_through([p0, p0 + step], quats, duration, 0.05)
    return chain, P.integrate(chain, segs, theta, quat, 0.05, mode=mode), segs


def _ee_quat(chain, theta, quat):
    return rotation.from_xyzw(Rotation.from_matrix(sp.frames(chain, theta, quat).ee_rot).as_quat())


@pytest.mark.parametrize("name, mode", [("spatial_6dof", "pinv"), ("spatial_7dof", "pinv"),
                                        ("spatial_7dof", "min_base_rotation")])
def test_the_end_effector_follows_the_line_and_the_slerp(name, mode):
    chain, tr, segs = _path(name, mode=mode)
    p, q = segs[0].pose(tr.t)
    assert np.abs(tr.ee_pos - p).max() < 1e-9
    got = _ee_quat(chain, tr.theta, tr.quat)
    assert P.rotation_angle_deg(got, q).max() < 1e-7
    # Independently of the integrator: the end-effector's velocity by central differences of the
    # integrated (theta, base attitude) is the planned one, so the base attitude is the one that
    # zero momentum gives (p_e depends on it).
    t = np.linspace(0.3, 1.7, 8)
    h = 1e-4
    (tp, qp), (tm, qm) = tr.state(t + h), tr.state(t - h)
    v = (sp.frames(chain, tp, qp).ee_pos - sp.frames(chain, tm, qm).ee_pos) / (2 * h)
    assert np.abs(v - segs[0].rates(t)[0]).max() < 1e-6


def test_the_null_space_term_turns_the_base_less_on_the_same_path():
    _, plain, _ = _path("spatial_7dof")
    _, quiet, _ = _path("spatial_7dof", mode="min_base_rotation")
    assert np.abs(plain.ee_pos - quiet.ee_pos).max() < 1e-9
    assert quiet.rotation_deg.max() < 0.5 * plain.rotation_deg.max()


def test_free_orientation_uses_the_position_rows_only():
    chain, tr, segs = _path("spatial_6dof", held=False)
    assert np.abs(tr.ee_pos - segs[0].pose(tr.t)[0]).max() < 1e-9
    assert tr.theta_dot.shape == (len(tr.t), 6)


def test_a_line_out_of_reach_stops_at_a_dynamic_singularity():
    with pytest.raises(SingularityError):
        _path("spatial_6dof", held=False, step=np.array([3.0, 0.0, 0.0]))


@pytest.mark.parametrize("name, mode", [("spatial_6dof", "pinv"), ("spatial_7dof", "min_base_rotation")])
def test_mujoco_measures_the_predicted_base_rotation(name, mode):
    from sim.physics.spatial import execute

    _, tr, _ = _path(name, mode=mode)
    r = execute(ROOT / "mjcf" / f"{name}.xml", tr)
    assert r.rotation_deg_max > 0.05  # the base does turn
    assert r.diff_deg_max < 1e-3  # measured = predicted base attitude
    assert abs(r.rotation_deg_max - r.predicted_rotation_deg_max) < 1e-3
    assert r.linear_momentum_max < 1e-6 and r.angular_momentum_max < 1e-6
    assert r.ee_position_error_m_max < 1e-4
    assert r.steps == 2000


# --- the joint-rate rules at random states (hypothesis) ----------------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), name=st.sampled_from(["spatial_6dof", "spatial_7dof"]),
       held=st.booleans())
def test_joint_rates_give_the_task_rates_and_the_null_space_turns_the_base_less(seed, name, held):
    chain, theta0, quat0, _, _ = _arm(name)
    rng = np.random.default_rng(seed)
    theta = theta0 + rng.uniform(-0.5, 0.5, chain.n)
    quat = rotation.mul(rotation.exp(rng.uniform(-0.3, 0.3, 3)), quat0)
    v, w = rng.normal(size=3) * 0.05, rng.normal(size=3) * 0.05
    jac = sp.spatial_jacobians(chain, theta, quat)
    J = jac.Jg if held else jac.Jg[:3]
    if np.linalg.svd(J, compute_uv=False)[-1] < 1e-3:
        return  # near a singularity the rule is not asked to hold
    target = np.concatenate([v, w]) if held else v
    plain, w0, _ = P.joint_rates(chain, theta, quat, v, w, held=held)
    assert np.allclose(J @ plain, target, atol=1e-10)  # J_g theta_dot = [v; omega] (or v)
    assert np.allclose(w0, jac.Jb @ plain)
    batch = P.joint_rates_batch(chain, theta[None], quat[None], v[None], w[None], held=held)[0]
    assert np.allclose(batch, plain, rtol=1e-12, atol=1e-14)
    if chain.n > J.shape[0]:  # joints to spare: the null-space step keeps J theta_dot, turns the base less
        quiet, wq, _ = P.joint_rates(chain, theta, quat, v, w, held=held, mode="min_base_rotation")
        assert np.allclose(J @ quiet, target, atol=1e-9)
        assert np.linalg.norm(wq) <= np.linalg.norm(w0) + 1e-12
        qb = P.joint_rates_batch(chain, theta[None], quat[None], v[None], w[None], held=held,
                                 mode="min_base_rotation")[0]
        assert np.allclose(qb, quiet, rtol=1e-9, atol=1e-12)


def test_the_batched_pseudo_inverse_by_qr_is_pinvs_also_where_j_loses_rank():
    from rsplan.spatial.path import right_inverse

    rng = np.random.default_rng(11)
    J = rng.normal(size=(6, 6, 7))
    J[1, 2] = 0.0  # rank 5
    J[3, 4] = 2.0 * J[3, 0]  # rank 5, no zero row
    J[5] *= 1e-7  # tiny but regular
    Jp, N = right_inverse(J)
    ref = np.linalg.pinv(J)
    assert np.allclose(Jp, ref, rtol=1e-7, atol=1e-9 * np.abs(ref).max())
    assert np.allclose(N, np.eye(7) - ref @ J, atol=1e-9)
    assert np.allclose(J @ N, 0.0, atol=1e-9)
