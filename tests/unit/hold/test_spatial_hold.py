"""The spatial hold planner (rsplan.hold.spatial_paths, rsplan.hold.spatial_stage): the Magnus
attitude against an independent integration, its exact gradients against central differences,
the proofs and search results it returns, and the bad input the task parser refuses.

The planning and MuJoCo runs of published arms are in tests/e2e/test_arms.py."""
from __future__ import annotations

import dataclasses
import functools
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rsplan
from rsplan.core import rotation
from rsplan.core.errors import TaskError
from rsplan.core.outcome import REASON_FINAL_ATTITUDE, REASON_FINAL_REACH, reason_kind
from rsplan.hold import spatial_paths as sp
from rsplan.planners.spatial import load_task_model
from rsplan.spatial.chain import quat_to_mat

ROOT = Path(__file__).resolve().parents[3]
ARMS = ROOT / "tasks" / "arms"


@functools.lru_cache(maxsize=None)
def arm(name: str = "ur5e_bus60_reach30_held_5deg"):
    task = rsplan.load_task(ARMS / f"{name}.toml")
    return task, load_task_model(task)[0]


def _path(chain, seed=1, scale=0.1):
    rng = np.random.default_rng(seed)
    th = np.radians([-90.0, -90.0, 90.0, -90.0, -90.0, 0.0])[: chain.n]
    tg = th + rng.uniform(-0.4, 0.4, chain.n)
    return th, tg, scale * rng.standard_normal((sp.HARMONICS, chain.n))


def _angle(Ra, Rb) -> float:
    return float(np.linalg.norm(sp._log(Ra @ Rb.T)))


def test_the_magnus_attitude_matches_an_independent_integration_at_fourth_order():
    _, chain = arm()
    th, tg, b = _path(chain)
    q = sp.quat_along(chain, th, tg, b, rotation.IDENTITY)  # DOP853, rtol 1e-12
    errs = {}
    for panels in (32, 64):
        att = sp.attitudes(chain, th, tg, b, np.eye(3), sp.rule(panels=panels), gradient=False)
        ref = quat_to_mat(q(np.linspace(0.0, 1.0, panels + 1)))
        errs[panels] = max(_angle(att.R[i], ref[i]) for i in range(panels + 1))
    final = float(np.linalg.norm(rotation.log(q(np.array([1.0]))[0])))
    assert final > math.radians(2.0)  # the path turns the base by degrees ...
    assert errs[64] < 1e-6  # ... and the rule at the planner's panels follows it to a micro-radian
    assert errs[32] / errs[64] > 10  # fourth order: 16 when halving the panel


def test_the_attitude_gradient_matches_central_differences():
    _, chain = arm()
    th, tg, b = _path(chain, seed=2)
    r = sp.rule()
    att = sp.attitudes(chain, th, tg, b, np.eye(3), r)
    flat = b.reshape(-1)
    eps = 1e-5
    for m in (0, 7, 20, flat.size - 1):
        d = np.zeros_like(flat)
        d[m] = eps
        Rp = sp.attitudes(chain, th, tg, (flat + d).reshape(b.shape), np.eye(3), r, gradient=False).R
        Rm = sp.attitudes(chain, th, tg, (flat - d).reshape(b.shape), np.eye(3), r, gradient=False).R
        fd = np.stack([sp._log(Rp[i] @ Rm[i].T) for i in range(len(Rp))]) / (2 * eps)
        assert np.abs(fd - att.dphi[:, :, m]).max() < 1e-5 * np.abs(att.dphi[:, :, m]).max()


def test_the_constraint_gradients_match_central_differences():
    task, chain = arm()
    th, tg, b = _path(chain, seed=3)
    q_f = rotation.exp(np.radians([1.0, -2.0, 3.0]))
    band = sp.band_of(task.start_quat, q_f, math.radians(5.0), {"yaw": (-0.05, 0.05), "roll": (-0.1, 0.1)})
    prob = sp._Problem(chain, th, tg, band, chain.joint_ranges, sp.HARMONICS)
    flat = b.reshape(-1)
    eps = 1e-6
    assert prob.ranges.rows  # the UR5e's joints are limited: two soft-minimum rows each
    for fun in (prob.final, prob.ball, prob.axes, prob.ranges):
        _, jac = fun(flat)
        for m in (1, 13, flat.size - 2):
            d = np.zeros_like(flat)
            d[m] = eps
            fd = (fun(flat + d)[0] - fun(flat - d)[0]) / (2 * eps)
            assert np.abs(fd - jac[:, m]).max() < 1e-5 * max(1.0, np.abs(jac[:, m]).max()), fun


def test_the_range_rows_are_below_the_true_minimum_and_close_to_it():
    task, chain = arm()
    th, tg, b = _path(chain, seed=4, scale=0.3)
    rows = sp._Ranges(th, tg, chain.joint_ranges, sp.HARMONICS)
    vals, _ = rows(b.reshape(-1))
    sig = np.linspace(0.0, 1.0, 20001)
    theta = sp.joint_path(th, tg, b, sig)[0]
    for v, (j, side, bound) in zip(vals, rows.rows):
        true = float(np.min(side * (theta[:, j] - bound)))
        assert v <= true + 1e-4  # conservative, up to what 256 points miss of a smooth path
        assert v >= true - np.log(sp.RANGE_POINTS) / sp.RANGE_SHARPNESS - 1e-9


def test_the_so3_jacobians_are_the_first_order_terms_they_claim():
    rng = np.random.default_rng(0)
    for _ in range(5):
        v, dv = rng.normal(size=3), 1e-7 * rng.normal(size=3)
        lhs = sp._log(sp._exp(v).T @ sp._exp(v + dv))  # exp(v)^-1 exp(v + dv) = exp(J_r dv)
        assert np.allclose(lhs, sp.right_jacobian(v) @ dv, rtol=1e-5, atol=1e-15)
        dphi = 1e-7 * rng.normal(size=3)
        v = v / np.linalg.norm(v) * 2.0  # an angle below pi, where log is unique
        lhs = sp._log(sp._exp(dphi) @ sp._exp(v)) - v
        assert np.allclose(lhs, sp.left_jacobian_inv(v) @ dphi, rtol=1e-5, atol=1e-15)


def test_a_hold_path_keeps_the_ball_and_ends_at_the_goal():
    """One optimisation on the UR5e (60 kg bus): the straight path turns the base 5.7 deg; the
    hold path stays inside 2 deg (checked by the independent integration) and ends at the goal."""
    task, chain = arm()
    from rsplan.hold import spatial_stage as hs

    goals = hs.goal_configurations(chain, task, task.start_quat)
    band = sp.band_of(task.start_quat, task.start_quat, math.radians(2.0), {})
    b, res, ok = sp.optimise(chain, task.start_joints, goals[0], band, chain.joint_ranges, 0)
    assert ok, res.message
    p = sp.check_path(chain, task.start_joints, goals[0], b, 0, task.start_quat, task.start_quat, True,
                      task.goal_position)
    assert p.peak <= math.radians(2.0) and p.peak > math.radians(1.5)  # the ball binds
    assert p.final_turn < 1e-6 and p.ee_final_error_m < 1e-6
    straight = sp.check_path(chain, task.start_joints, goals[0], np.zeros_like(b), 0, task.start_quat,
                             task.start_quat, True, task.goal_position)
    assert straight.peak > math.radians(4.0)  # without the sine terms the base turns past the ball


def _plan(name, **changes):
    task = rsplan.load_task(ARMS / f"{name}.toml")
    return rsplan.plan(dataclasses.replace(task, **changes))


def test_a_goal_attitude_beyond_the_limit_is_a_proof():
    p = _plan("ur5e_bus60_turn10deg", rotation_limit=math.radians(8.0))
    assert not p.realizable and p.reason == REASON_FINAL_ATTITUDE and reason_kind(p.reason) == "proof"
    assert "10.0000 deg from the start's, beyond the limit 8.0000 deg" in p.detail
    assert p.report()["hold"]["attempts"] == []


def test_a_goal_beyond_the_virtual_manipulator_is_a_proof():
    p = _plan("ur5e_bus60_turn10deg", goal_position=np.array([3.0, 0.0, 0.0]))
    assert not p.realizable and p.reason == REASON_FINAL_REACH and reason_kind(p.reason) == "proof"
    assert "Virtual Manipulator" in p.detail


def _write(tmp_path, goal_extra: str, planner: str = "hold", limit: str = "12") -> Path:
    text = (ARMS / "ur5e_bus60_turn10deg.toml").read_text().replace('model = "../../mjcf/', f'model = "{ROOT}/mjcf/')
    text = text.replace('base_attitude_rpy_deg = [0.0, 0.0, 10.0]\n', goal_extra)
    text = text.replace("base_rotation_deg = 12", f"base_rotation_deg = {limit}")
    path = tmp_path / "t.toml"
    path.write_text(f'planner = "{planner}"\n' + text)
    return path


@pytest.mark.parametrize("extra, planner, limit, words", [
    ("base_attitude_tol_deg = 0.1\n", "hold", "12", "goal.base_attitude_tol_deg: a tolerance without"),
    ("base_attitude_quat = [1.0, 0.1, 0.0, 0.0]\n", "hold", "12", "goal.base_attitude_quat: expected a unit quaternion"),
    ("base_attitude_rpy_deg = [0.0, 0.0, 10.0]\n", "paper", "12", "goal.base_attitude_rpy_deg: the paper planner cannot aim"),
    ("", "hold", "1e-8", "limits.base_rotation_deg: a limit of 1e-08 deg is narrower than RK4"),
    ("base_attitude_rpy_deg = [0.0, 0.0, 10.0]\nbase_attitude_quat = [1.0, 0.0, 0.0, 0.0]\n", "hold", "12",
     "give base_attitude_rpy_deg or base_attitude_quat, not both"),
])
def test_bad_hold_input_is_one_line_and_exit_2(tmp_path, extra, planner, limit, words):
    path = _write(tmp_path, extra, planner, limit)
    with pytest.raises(TaskError, match=words.replace("(", r"\(")):
        rsplan.load_task(path)
    r = subprocess.run([sys.executable, "-m", "sim", "plan", str(path), "--json", str(tmp_path / "p.json")],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2
    err = [line for line in r.stderr.splitlines() if line.strip() and "loading" not in line]
    assert len(err) == 1 and words in err[0], r.stderr
    assert not (tmp_path / "p.json").exists()


def test_a_flat_connection_refuses_a_goal_attitude_as_a_proof():
    """Coaxial rotors (tests/unit/hold/test_spatial_brackets.py): the base attitude is a function of the
    joint angles, so a turn of the base by arm motion is refused as a proof, before any optimisation."""
    import types

    import mujoco

    from rsplan.core.outcome import REASON_NOT_REORIENTABLE
    from rsplan.hold import spatial_stage as hs
    from rsplan.hold.spatial_brackets import spatial_bracket_map
    from rsplan.spatial.chain import frames, spatial_chain_from_mjmodel
    from test_spatial_brackets import _rotors_xml

    chain = spatial_chain_from_mjmodel(mujoco.MjModel.from_xml_string(_rotors_xml(3)))
    th = np.zeros(3)
    task = types.SimpleNamespace(start_joints=th, start_quat=rotation.IDENTITY.copy(),
                                 goal_base_quat=rotation.exp([0.0, 0.0, math.radians(5.0)]),
                                 goal_base_tol=math.radians(0.01), rotation_limit=math.radians(10.0), axis_limits={},
                                 goal_position=frames(chain, th, rotation.IDENTITY).ee_pos, goal_quat=None)
    found = hs.hold_search(task, chain, bracket_map=lambda c: spatial_bracket_map(c, samples=64))
    assert found.path is None and found.reason == REASON_NOT_REORIENTABLE and reason_kind(found.reason) == "proof"
    assert found.search.attempts == () and found.search.distribution.flat
