"""The hold planner (rsplan.hold.paths, rsplan.hold.stage): base-holding joint paths, a final base
attitude as a goal, what is a proof and what a search result, and the bad input it refuses.

The predicted base attitude is checked against an independent integration (DOP853 over the
timed trajectory, not the planner's quadrature), and one reorientation in MuJoCo."""
from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rsplan.hold.brackets import jbm
from rsplan.core.errors import TaskError
from rsplan.planar.kinematics import forward
from rsplan.core.outcome import REASON_FINAL_ATTITUDE, REASON_OK
from rsplan.planners.planar import plan
from rsplan.reports.planar import PATH_HELD, plan_report
from rsplan.tasks.planar import load_task, parse_task

ROOT = Path(__file__).resolve().parents[3]
TASKS = ROOT / "tasks"
DEG = math.pi / 180


@functools.lru_cache(maxsize=None)
def planned(name: str, planner: str = "attitude"):
    return plan(dataclasses.replace(load_task(TASKS / f"{name}.toml"), planner=planner), with_cross_check=False)


def _independent_psi0(p) -> np.ndarray:
    """Psi0(t) by DOP853 of J_bm(theta(t)) . theta_dot(t) over the timed trajectory."""
    tr = p.trajectory

    def rhs(t, y):
        th, td, _ = tr.evaluate(np.array([t]))
        return [float(jbm(p.kin, th[0]) @ td[0])]

    sol = solve_ivp(rhs, (0.0, tr.duration_s), [tr.psi0[0]], method="DOP853", rtol=1e-11, atol=1e-13,
                    t_eval=tr.t[::20], max_step=tr.duration_s / 200)
    return sol.y[0]


def test_paper_task_under_0p2_deg_is_held():
    p = planned("paper_3dof_hold")
    assert p.realizable and p.reason == REASON_OK and p.hold is not None
    tr = p.trajectory
    assert -0.2 * DEG <= tr.psi0.min() and tr.psi0.max() <= 0.2 * DEG
    assert np.abs(_independent_psi0(p) - tr.psi0[::20]).max() < 1e-9
    end = forward(p.kin, tr.theta[-1], tr.psi0[-1], wrap=False)
    assert np.hypot(*(end[:2] - p.goal_pose[:2])) < 1e-9
    r = plan_report(p)
    assert r["planner_choice"]["path"] == PATH_HELD and r["reason_kind"] is None
    h = r["hold"]
    straight = float(np.hypot(*(p.goal_pose[:2] - p.start_pose[:2])))
    assert h["ee_path_length_m"] > straight  # the end-effector leaves the straight line
    assert r["distribution"]["bracket_generating"] is True
    assert "no grid path keeps the base" in p.detail  # the default planner tried the grid first


def test_exact_hold_with_a_tolerance():
    p = planned("paper_3dof_hold_exact")
    assert p.realizable
    assert np.abs(p.trajectory.psi0).max() <= 0.01 * DEG


def test_reorientation_ends_at_the_goal_base_attitude():
    p = planned("paper_3dof_reorient")
    assert p.realizable and p.hold is not None
    tr = p.trajectory
    assert abs(tr.psi0[-1] - 5 * DEG) < 1e-9
    assert np.abs(_independent_psi0(p) - tr.psi0[::20]).max() < 1e-9
    assert -20 * DEG <= tr.psi0.min() and tr.psi0.max() <= 20 * DEG
    r = plan_report(p)
    assert r["hold"]["final_base_attitude_error_deg"] < 1e-7


def test_reorientation_in_mujoco():
    from sim.physics.execute import simulate
    from sim.physics.measure import measure
    from sim.physics.verdict import judge

    p = planned("paper_3dof_reorient")
    m = measure(simulate(p))
    assert abs(m.base_attitude_final - 5 * DEG) < 1e-4 * DEG
    assert m.linear_momentum_max < 1e-6 and m.angular_momentum_max < 1e-6
    assert m.ee_position_error_final < 1e-6
    v = judge(p, m)
    assert v.passed and any(c.figure == "final base attitude error" for c in v.checks)


def test_a_final_attitude_outside_the_limit_is_a_proof():
    p = planned("reorient_outside_limit")
    assert not p.realizable and p.reason == REASON_FINAL_ATTITUDE
    assert plan_report(p)["reason_kind"] == "proof"


def test_outside_mrs_stays_a_proof():
    r = plan_report(plan(load_task(TASKS / "goal_outside_mrs.toml"), with_cross_check=False))
    assert r["reason"] == "goal outside MRS" and r["reason_kind"] == "proof"


PAPER = (TASKS / "paper_3dof.toml").read_text(encoding="utf-8").replace(
    'model = "../mjcf/ffsm_3dof.xml"', f'model = "{(ROOT / "mjcf" / "ffsm_3dof.xml").as_posix()}"')


def _parse(text):
    return parse_task(text, "t.toml", ROOT)


@pytest.mark.parametrize("edit, key, words", [
    (("base_attitude_deg = [-20.0, 20.0]", "base_attitude_deg = [0.0, 0.0]"), "limits.base_attitude_deg",
     "lo = hi with [limits] base_attitude_tol_deg > 0"),
    (("base_attitude_deg = [-20.0, 20.0]", "base_attitude_deg = [0.0, 0.0]\nbase_attitude_tol_deg = 0.005\n[sim]\n"
                                           "integrator = \"implicitfast\""), "limits.base_attitude_deg",
     "narrower than implicitfast at 0.001 s holds the base"),
    (("pose = [0.0, -4.0, -90.0]", "pose = [0.0, -4.0, -90.0]\nbase_attitude_tol_deg = 0.01"),
     "goal.base_attitude_tol_deg", "without [goal] base_attitude_deg"),
    (("pose = [0.0, -4.0, -90.0]", "pose = [0.0, -4.0, -90.0]\nbase_attitude_deg = 5.0\n"), "goal.base_attitude_deg",
     "the paper planner cannot aim the base"),
    (("pose = [0.0, -4.0, -90.0]", "pose = [0.0, -4.0, -90.0]\nbase_attitude_deg = nan\n"), "goal.base_attitude_deg", ""),
])
def test_bad_bands_and_final_attitudes_are_one_line_errors(edit, key, words):
    text = PAPER.replace(*edit)
    if "paper planner" in words:
        text = 'planner = "paper"\n' + text
    assert text != PAPER
    with pytest.raises(TaskError) as exc:
        _parse(text)
    msg = str(exc.value)
    assert f"t.toml: {key}:" in msg and words in msg and "\n" not in msg


def test_hold_planner_by_name_and_band_tolerance_in_the_report():
    text = 'planner = "hold"\n' + PAPER.replace("base_attitude_deg = [-20.0, 20.0]",
                                                "base_attitude_deg = [-0.05, 0.05]\nbase_attitude_tol_deg = 0.01")
    t = _parse(text)
    assert t.planner == "hold" and abs(t.base_attitude_tol - 0.01 * DEG) < 1e-15


def test_a_model_whose_base_cannot_be_turned_refuses_a_goal_attitude(monkeypatch):
    # If J_bm . d theta were exact (curl 0 on every sample), the final base attitude would be a
    # function of the joint angles: the planner says so instead of searching.
    import rsplan.hold.stage as hp
    from rsplan.hold.brackets import bracket_map

    def flat(kin):
        m = bracket_map(kin)
        return dataclasses.replace(m, curl=np.zeros_like(m.curl))

    monkeypatch.setattr(hp, "bracket_map", flat)
    task = load_task(TASKS / "paper_3dof_reorient.toml")
    p = plan(task, compute_spaces=False, with_cross_check=False)
    assert not p.realizable and p.reason == "the base cannot be turned to the goal attitude"
    assert plan_report(p)["reason_kind"] == "proof" and p.hold.attempts == ()


def test_the_hold_planner_refuses_via_poses():
    text = 'planner = "hold"\n' + (TASKS / "paper_3dof.toml").read_text(encoding="utf-8").replace(
        'model = "../mjcf/ffsm_3dof.xml"', f'model = "{(ROOT / "mjcf" / "ffsm_3dof.xml").as_posix()}"')
    assert "via = " in text
    with pytest.raises(TaskError, match="path.via: the hold planner joins the start to the goal"):
        plan(parse_task(text, "t.toml", ROOT), compute_spaces=False, with_cross_check=False)
