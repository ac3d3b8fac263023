"""The timing law "limits" (rsplan.planar.toppra): the joint path timed as fast as
the joint speed, acceleration and torque limits allow, on the light-base URDF.

- Driftless: the base attitude along the path does not depend on the law. Predicted Psi0 at the
  same path positions, quintic against limits, agrees to 1e-6 deg; measured in MuJoCo, the two
  runs agree to 1e-4 deg.
- The limits hold: predicted and measured joint rates and torques stay within them, and some
  limit binds on every segment (the profile is as fast as they allow, not merely within them).
- The report has path.duration_s, timing.law and measured.joint_rate_deg_s_max, and a run whose
  measured rate exceeds a limit fails.
"""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from rs_helpers import ROOT

URDF = ROOT / "mjcf" / "light_4dof.urdf"
SPEEDS = np.array([1.0, 1.2, 1.5, 2.0])  # rad/s, the URDF's <limit velocity>
EFFORTS = np.array([8.0, 6.0, 4.0, 2.0])  # N m, its <limit effort>


def task_text(law: str = "limits", extra: str = "") -> str:
    return f"""name = "light-short-{law}"
model = "{URDF.as_posix()}"
planner = "paper"
[robot]
end_effector = "link4"
end_effector_offset_m = [0.5, 0.0, 0.0]
[start]
joints_deg = [30.0, 60.0, -30.0, -30.0]
base_attitude_deg = 0.0
[goal]
pose = [1.1, 1.45, 45.0]
[limits]
base_attitude_deg = [-30.0, 30.0]
[grid]
size = [5.0, 5.0, 360.0]
cells = [64, 64, 64]
base_step_deg = 1.0
[timing]
law = "{law}"
segment_duration_s = 6.0
interval_s = 0.02
{extra}"""


@pytest.fixture(scope="module")
def plans(tmp_path_factory):
    from rsplan.planners.planar import plan
    from rsplan.tasks.planar import parse_task

    d = tmp_path_factory.mktemp("law")
    return {law: plan(parse_task(task_text(law), "<t>", d), with_cross_check=False) for law in ("quintic", "limits")}


@pytest.fixture(scope="module")
def runs(plans):
    from sim.physics.execute import simulate

    return {law: simulate(p) for law, p in plans.items()}


def _path_coordinate(traj, t):
    """Segment index + sigma(t): where on the path the trajectory is at time t."""
    t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, traj.duration_s)
    out = np.empty_like(t)
    for i, seg in enumerate(traj.segments):
        sel = (t >= seg.t0 - 1e-12) & (t <= seg.t0 + seg.profile.duration_s + 1e-12)
        out[sel] = i + seg.profile.progress(t[sel] - seg.t0)
    return out


def _time_at(traj, u: float) -> float:
    i = min(int(u), len(traj.segments) - 1)
    seg = traj.segments[i]
    s = u - i
    if s <= 0:
        return seg.t0
    if s >= 1:
        return seg.t0 + seg.profile.duration_s
    return brentq(lambda t: float(seg.profile.progress(t)) - s, 0.0, seg.profile.duration_s, xtol=1e-14) + seg.t0


def test_same_path_same_base_attitude_predicted(plans):
    q, lim = plans["quintic"], plans["limits"]
    assert q.realizable and lim.realizable
    assert np.array_equal(q.waypoints, lim.waypoints)
    assert lim.trajectory.duration_s < 0.5 * q.trajectory.duration_s  # 2 x 6 s of quintic
    u = np.linspace(0.0, len(q.waypoints) - 1, 81)
    tq = np.array([_time_at(q.trajectory, x) for x in u])
    tl = np.array([_time_at(lim.trajectory, x) for x in u])
    _, _, pq = q.trajectory.evaluate(tq)
    thl, _, pl = lim.trajectory.evaluate(tl)
    thq, _, _ = q.trajectory.evaluate(tq)
    assert np.degrees(np.max(np.abs(pq - pl))) < 1e-6
    assert np.degrees(np.max(np.abs(thq - thl))) < 1e-6
    assert np.max(np.abs(q.trajectory.psi0)) > math.radians(0.5)  # the base does turn


def test_same_base_attitude_measured(plans, runs):
    """MuJoCo, free base, both laws: Psi0 at the same path positions agrees to 1e-4 deg."""
    rq, rl = runs["quintic"], runs["limits"]
    uq = _path_coordinate(plans["quintic"].trajectory, rq.t)
    ul = _path_coordinate(plans["limits"].trajectory, rl.t)
    uq, keep = np.unique(uq, return_index=True)
    at_l = CubicSpline(uq, rq.base_attitude[keep])(ul)
    assert np.degrees(np.max(np.abs(at_l - rl.base_attitude))) < 1e-4
    assert np.degrees(abs(rq.base_attitude[-1] - rl.base_attitude[-1])) < 1e-4
    for r in (rq, rl):
        assert np.degrees(np.max(np.abs(r.base_attitude - r.psi0_pred))) < 1e-4


def test_limits_hold_and_bind(plans, runs):
    from sim.physics.measure import measure
    from sim.physics.verdict import judge

    p = plans["limits"]
    tl = p.timing_limits
    assert np.allclose(tl.speed, SPEEDS) and np.allclose(tl.torque, EFFORTS)
    assert "URDF" in tl.sources["speed"]
    tr = p.trajectory
    assert np.all(np.max(np.abs(tr.theta_dot), axis=0) <= SPEEDS * (1 + 1e-6))
    for seg in tr.segments:
        b = seg.profile.binding
        assert max(b["use_max"].values()) > 0.999  # pressed against a limit
        assert all(v <= 1.0 + 1e-9 for v in b["use_max"].values())
        # Within 15% of TOPP-RA's time-optimal duration, after the smoothing (5%) and its stretch.
        assert seg.profile.duration_s <= 1.15 * seg.profile.knots[-1] + 1e-3
    m = measure(runs["limits"])
    assert np.all(m.joint_rate_max <= SPEEDS * 1.01)
    assert np.any(m.joint_rate_max >= SPEEDS * 0.99)  # a joint runs at its limit
    assert np.all(m.joint_torque_max <= EFFORTS * 1.01)
    v = judge(p, m)
    assert v.passed, v.failures
    names = [c.figure for c in v.checks]
    assert "joint 'shoulder' rate max" in names and "joint 'wrist2' torque max" in names


def test_quintic_too_fast_for_a_limit_fails_the_run(plans, runs):
    """The quintic's 6 s segments against a 5 deg/s speed limit: the run fails, and says which joint."""
    from sim.physics.measure import measure
    from sim.physics.verdict import judge

    p = plans["quintic"]
    slow = dataclasses.replace(p.timing_limits, speed=np.full(4, math.radians(5.0)))
    v = judge(dataclasses.replace(p, timing_limits=slow), measure(runs["quintic"]))
    assert not v.passed
    assert any("rate max" in f and "exceeds its limit 5.0000 deg/s" in f for f in v.failures), v.failures


def test_report_keys(tmp_path):
    from sim.runs.planar import run as run_task
    from rsplan.tasks.planar import parse_task

    task = parse_task(task_text("limits"), "<t>", tmp_path)
    report = run_task(task, tmp_path / "out", record=False)
    assert report["verdict"] == "pass"
    assert report["timing"]["law"] == "limits"
    assert report["path"]["duration_s"] == pytest.approx(report["predicted"]["duration_s"])
    assert len(report["path"]["joint_travel_deg"]) == 4
    assert all(s["coefficients"] is None and s["binding"]["limit"] in ("speed", "accel", "torque")
               for s in report["path"]["segments"])
    rates = report["measured"]["joint_rate_deg_s_max"]
    assert len(rates) == 4 and max(r / math.degrees(s) for r, s in zip(rates, SPEEDS)) > 0.99
    assert report["timing"]["joint_limits"]["joint_speed_deg_s"] == pytest.approx(list(np.degrees(SPEEDS)))
    json.dumps(report, allow_nan=False)


def test_task_limits_override_the_model(tmp_path):
    from rsplan.planners.planar import plan
    from rsplan.tasks.planar import parse_task

    t = parse_task(task_text("limits", "joint_speed_deg_s = [10.0, 10.0, 20.0, 20.0]\n"), "<t>", tmp_path)
    p = plan(t, with_cross_check=False)
    assert np.allclose(np.degrees(p.timing_limits.speed), [10, 10, 20, 20])
    assert p.timing_limits.sources["speed"] == "[timing] joint_speed_deg_s"
    assert np.all(np.degrees(np.max(np.abs(p.trajectory.theta_dot), axis=0)) <= np.array([10, 10, 20, 20]) * (1 + 1e-6))


@pytest.mark.parametrize("extra, message", [
    ('joint_speed_deg_s = 0.0\n', "timing.joint_speed_deg_s: expected positive values"),
    ('joint_speed_deg_s = [10.0, -1.0, 1.0, 1.0]\n', "timing.joint_speed_deg_s: expected positive values"),
    ('joint_accel_deg_s2 = [10.0, 10.0]\n', "timing.joint_accel_deg_s2: expected one value or 4 (one per joint), got 2"),
])
def test_bad_limits(tmp_path, extra, message):
    from rsplan.core.errors import TaskError
    from rsplan.planners.planar import plan
    from rsplan.tasks.planar import parse_task

    with pytest.raises(TaskError, match=message.replace("(", r"\(").replace(")", r"\)")):
        plan(parse_task(task_text("limits", extra), "<t>", tmp_path), with_cross_check=False)


def test_unknown_law_and_missing_limits(tmp_path):
    from rsplan.core.errors import TaskError
    from rsplan.planners.planar import plan
    from rsplan.tasks.planar import load_task, parse_task

    with pytest.raises(TaskError, match="timing.law: expected one of quintic, limits, got 'fast'"):
        parse_task(task_text("fast"), "<t>", tmp_path)
    # The paper's MJCF gives no joint limits: the law needs them from the task.
    paper = load_task(ROOT / "tasks" / "paper_3dof.toml")
    t = dataclasses.replace(paper, timing=dataclasses.replace(paper.timing, law="limits"))
    with pytest.raises(TaskError, match=r"needs a speed limit for every joint, and joint 'joint1' has none"):
        plan(t, compute_spaces=False, with_cross_check=False)


def test_a_short_segment_is_timed(tmp_path):
    """A 0.1 mm and a pure 0.05 deg turn: TOPP-RA's path parameter is scaled by the joint travel
    (over sigma in [0, 1] alone its solver found no parametrization)."""
    from rsplan.planners.planar import load_task_model
    from rsplan.planar.kinds import make_kinematics
    from rsplan.planar.kinematics import forward
    from rsplan.tasks.planar import parse_task
    from rsplan.planar.toppra import joint_limits, limits_trajectory

    task = parse_task(task_text("limits"), "<t>", tmp_path)
    chain, robot = load_task_model(task)
    kin = make_kinematics(chain, redundancy="auto", avoid_limits=True)
    lim = joint_limits(robot, chain, task.timing, task.source)
    a = forward(kin, task.start_joints, 0.0)
    for step in ([1e-4, 0.0, 0.0], [0.0, 0.0, math.radians(0.05)]):
        b = a + np.array(step)
        tr = limits_trajectory(kin, np.array([a, b, a]), task.start_joints, 0.0, lim, 0.02)
        assert 0 < tr.duration_s < 0.5
        assert len(tr.t) >= 3  # every segment has samples, however short
        end = forward(kin, tr.theta[-1], tr.psi0[-1])
        assert np.allclose(end[:2], a[:2], atol=1e-9)
        assert np.all(np.max(np.abs(tr.theta_dot), axis=0) <= SPEEDS * (1 + 1e-6))


def test_torque_limits_from_actuators(tmp_path):
    """forcerange times gear; a motor's ctrlrange times gain and gear; a position servo's ctrlrange
    is not a torque; the smaller where both are limited; velocity="0" in a URDF is no limit."""
    import mujoco

    from rsplan.model.robot import urdf_speed_limits
    from rsplan.timing.toppra import _model_torques

    xml = """<mujoco><worldbody><body name="base"><freejoint/><inertial pos="0 0 0" mass="10" diaginertia="1 1 1"/>
      <body name="l1"><joint name="j1" type="hinge" axis="0 0 1"/><inertial pos="0.5 0 0" mass="1" diaginertia="1 1 1"/>
      <body name="l2"><joint name="j2" type="hinge" axis="0 0 1"/><inertial pos="0.5 0 0" mass="1" diaginertia="1 1 1"/>
      <body name="l3"><joint name="j3" type="hinge" axis="0 0 1"/><inertial pos="0.5 0 0" mass="1" diaginertia="1 1 1"/>
      <body name="l4"><joint name="j4" type="hinge" axis="0 0 1" actuatorfrcrange="-2 5"/>
      <inertial pos="0.5 0 0" mass="1" diaginertia="1 1 1"/></body></body></body></body></body></worldbody>
      <actuator><motor joint="j1" gear="6" forcerange="-1 1" forcelimited="true"/>
      <general joint="j2" gear="2" gainprm="10" ctrlrange="-1 1" ctrllimited="true"/>
      <position joint="j3" kp="10" ctrlrange="-3.14 3.14"/>
      <motor joint="j3" gear="3" ctrlrange="-0.5 0.5" forcerange="-1 1"/></actuator></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    tau, src = _model_torques(model, ["j1", "j2", "j3", "j4"])
    assert tau.tolist() == [6.0, 20.0, 1.5, 2.0]
    urdf = tmp_path / "a.urdf"
    urdf.write_text('<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/>'
                    '<child link="b"/><limit lower="-1" upper="1" effort="0" velocity="0"/></joint>'
                    '<joint name="k" type="revolute"><parent link="b"/><child link="a"/>'
                    '<limit lower="-1" upper="1" effort="1" velocity="2.5"/></joint></robot>')
    assert urdf_speed_limits(urdf) == {"k": 2.5}
