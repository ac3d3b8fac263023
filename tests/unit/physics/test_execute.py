"""sim.physics.execute: the paper plan executed in MuJoCo with a free base (what the paper
example must show), the base provably free, and refusals of bad settings and models.

Expected values come from physics (MuJoCo's sensors, momentum recomputed from the bodies'
motion, dL/dt = external torque) or from the plan, never from the code under test.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from rsplan.core.errors import ModelError
from sim.errors import DivergenceError, SimError
from sim.physics.execute import simulate
from rsplan.core.rotation import yaw_of
from sim.physics.measure import measure
from sim_helpers import PAPER_MJCF, model_variant, paper_plan, paper_run

DEG = math.pi / 180.0


def test_start_state_is_the_tasks_with_the_com_at_the_origin():
    r, p = paper_run(), paper_plan()
    assert r.t[0] == 0.0
    np.testing.assert_allclose(r.theta[0], p.task.start_joints, atol=1e-12)
    np.testing.assert_allclose(r.theta_dot[0], 0.0, atol=0.0)
    assert abs(r.base_attitude[0] - p.task.start_base_attitude) < 1e-12
    assert np.linalg.norm(r.com[0]) < 1e-12
    assert np.linalg.norm(r.linear_momentum[0]) == 0.0 and np.linalg.norm(r.angular_momentum[0]) == 0.0
    # The start end-effector pose is the planner's start pose (CoM frame, Eq. 27-28).
    np.testing.assert_allclose(r.ee_pose[0], p.start_pose, atol=1e-9)


def test_run_covers_the_plan_at_the_tasks_settings():
    r, p = paper_run(), paper_plan()
    assert r.integrator == "RK4" and r.timestep_s == 0.001
    assert r.steps == round(p.trajectory.duration_s / r.timestep_s) == 40000
    assert r.t[-1] == pytest.approx(p.trajectory.duration_s, abs=1e-12)
    assert np.all(np.diff(r.t) > 0)
    # The joints arrive where the plan ends.
    np.testing.assert_allclose(r.theta[-1], p.trajectory.theta[-1], atol=1e-8)


def test_measured_base_attitude_agrees_with_the_prediction():
    r = paper_run()
    diff = np.abs(r.base_attitude - r.psi0_pred)
    assert diff.max() < 1e-3 * DEG
    # The base really turns (the agreement is not that of two constants).
    assert r.base_attitude.min() < -2.0 * DEG


def test_paper_fig45_deflection_within_3_degrees():
    """Fig. 45: 'maximum base attitude deflection doesn't exceed 3 deg', against the measurement."""
    r = paper_run()
    assert np.abs(r.base_attitude).max() <= 3.0 * DEG


def test_momentum_is_conserved_at_every_step():
    r = paper_run()
    assert r.step_max["linear_momentum_max"][0] < 1e-6
    assert r.step_max["angular_momentum_max"][0] < 1e-6
    assert np.linalg.norm(r.linear_momentum, axis=1).max() < 1e-6
    assert np.linalg.norm(r.angular_momentum, axis=1).max() < 1e-6
    assert r.step_max["com_drift_max"][0] < 1e-6


def test_angular_momentum_recomputed_from_the_bodies_motion_cancels():
    """Independent of the subtree sensors: L = sum I w + m r x v from the bodies' recorded frames
    (central differences), about the measured CoM. The links carry several kg m^2/s; the base
    carries the opposite, so the sum vanishes (to the differencing error)."""
    r = paper_run()
    raw = mujoco.MjModel.from_xml_path(str(PAPER_MJCF))
    ids = [raw.body(n).id for n in r.body_names]
    m, I, ipos = raw.body_mass[ids], raw.body_inertia[ids][:, 2], raw.body_ipos[ids]
    yaw = np.unwrap(yaw_of(r.body_quat), axis=0)
    c, s = np.cos(yaw), np.sin(yaw)
    cx = r.body_pos[..., 0] + c * ipos[:, 0] - s * ipos[:, 1]
    cy = r.body_pos[..., 1] + s * ipos[:, 0] + c * ipos[:, 1]
    h = r.t[1] - r.t[0]

    def rate(x):
        return (x[2:] - x[:-2]) / (2 * h)

    vx, vy, w = rate(cx[:-1]), rate(cy[:-1]), rate(yaw[:-1])  # the last sample is not evenly spaced
    rx, ry = cx[1:-2] - r.com[1:-2, :1], cy[1:-2] - r.com[1:-2, 1:2]
    terms = I * w + m * (rx * vy - ry * vx)
    assert np.abs(terms[:, 1:].sum(axis=1)).max() > 1.0  # the links' share
    assert np.abs(terms.sum(axis=1)).max() < 1e-5
    assert np.abs((m * vx).sum(axis=1)).max() < 1e-6 and np.abs((m * vy).sum(axis=1)).max() < 1e-6


def test_tilt_and_end_effector_error():
    r = paper_run()
    assert np.abs(r.base_tilt).max() < 1e-6 * DEG
    assert r.step_max["tilt_max"][0] < 1e-6 * DEG
    err = np.hypot(*(r.ee_pose[:, :2] - r.ee_ref[:, :2]).T)
    assert err.max() < 1e-4
    # The end-effector really travels the path (about 9 m).
    assert np.hypot(*np.diff(r.ee_pose[:, :2], axis=0).T).sum() > 9.0


def test_site_frame_agrees_with_the_ee_pose():
    r = paper_run()
    np.testing.assert_allclose(r.site_pos[:, :2] - r.com[:, :2], r.ee_pose[:, :2], atol=1e-12)
    # The base body's frame is the first body; its yaw is the base attitude.
    np.testing.assert_allclose(np.unwrap(yaw_of(r.body_quat[:, 0])), r.base_attitude, atol=1e-12)


def test_chunking_changes_nothing():
    """Rollout chunks restart from the exact state the previous one left: same numbers bit for bit."""
    r1 = paper_run()
    r2 = simulate(paper_plan(), chunk_steps=40000)
    for name in ("base_attitude", "theta", "theta_dot", "angular_momentum", "linear_momentum", "ee_pose", "torque"):
        assert np.array_equal(getattr(r1, name), getattr(r2, name)), name


def test_an_external_base_torque_breaks_momentum_conservation():
    """The base is free: a small torque on it from outside (test hook) changes L as dL/dt = tau."""
    tau = 1e-3  # N m about z
    p = paper_plan()
    r = simulate(p, base_disturbance_nm=tau)
    L = r.angular_momentum[:, 2]
    np.testing.assert_allclose(L, tau * r.t, rtol=1e-6, atol=1e-7)
    m = measure(r)
    assert m.angular_momentum_max > 1000 * p.task.sim.angular_momentum_tol
    assert m.linear_momentum_max < 1e-6  # a pure torque leaves P alone


def test_warnings_are_not_printed(capfd):
    with pytest.raises(DivergenceError):
        simulate(paper_plan(), kp=1e9)
    out, err = capfd.readouterr()
    assert "WARNING" not in out + err


@pytest.mark.parametrize("kw, when", [(dict(kp=1e9), 0.0), (dict(timestep_s=2.0), None)])
def test_divergence_is_caught_with_its_time(kw, when):
    with pytest.raises(DivergenceError) as exc:
        simulate(paper_plan(), **kw)
    msg = str(exc.value)
    assert "diverged at t =" in msg and "\n" not in msg
    assert 0.0 <= exc.value.t <= 40.0
    if when is not None:
        assert exc.value.t == pytest.approx(when, abs=0.01)


@pytest.mark.parametrize("kw, text", [
    (dict(integrator="Verlet"), "integrator"),
    (dict(timestep_s=0.0), "timestep_s"),
    (dict(timestep_s=-1e-3), "timestep_s"),
    (dict(timestep_s=float("nan")), "timestep_s"),
    (dict(kp=-1.0), "kp"),
])
def test_bad_settings_are_refused(kw, text):
    with pytest.raises(SimError, match=text):
        simulate(paper_plan(), **kw)


def test_model_with_other_joints_is_refused(tmp_path):
    path = model_variant(tmp_path, "renamed.xml", 'name="joint3"', 'name="wrist"')
    with pytest.raises(SimError, match=r"do not match the plan's \[joint1, joint2, joint3\]"):
        simulate(paper_plan(), model_path=path)


def test_model_with_more_joints_is_refused(tmp_path):
    spec = mujoco.MjSpec.from_file(str(PAPER_MJCF))
    link3 = spec.body("link3")
    spec.delete(spec.site("end_effector"))
    link4 = link3.add_body(name="link4", pos=[2.0, 0, 0])
    link4.add_joint(name="joint4", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    link4.mass, link4.ipos, link4.inertia, link4.explicitinertial = 1.0, [0.5, 0, 0], [0.01, 0.1, 0.1], True
    link4.add_site(name="end_effector", pos=[1.0, 0, 0])
    for k in list(spec.keys):
        spec.delete(k)
    path = tmp_path / "four.xml"
    path.write_text(spec.to_xml())
    with pytest.raises(SimError, match="joint4"):
        simulate(paper_plan(), model_path=path)


@pytest.mark.parametrize("old, new, text", [
    ('gravity="0 0 0"', 'gravity="0 0 -9.81"', "gravity"),
    ('<option gravity="0 0 0"', '<option density="1.2" gravity="0 0 0"', "fluid"),
    ('<freejoint name="base_free"/>', '<joint name="base_free" type="free" damping="0.1"/>', "damping"),
])
def test_models_with_external_forces_are_refused(tmp_path, old, new, text):
    path = model_variant(tmp_path, "external.xml", old, new)
    with pytest.raises(ModelError, match=text):
        simulate(paper_plan(), model_path=path)


BASE_HOOK = ('      <geom name="base_box"', '      <site name="base_hook" pos="0 1.2 0"/>\n      <geom name="base_box"')
WORLD_ANCHOR = ('    <body name="base" pos="0 0 0">', '    <site name="anchor" pos="0 8 0"/>\n    <body name="base" pos="0 0 0">')
TIP_HOOK = ('<site name="end_effector"', '<site name="tip_hook" pos="1.0 0 0"/>\n            <site name="end_effector"')


def _with_tendon(tmp_path, tendon: str, *edits) -> Path:
    """The paper MJCF with ``edits`` (old, new) applied and ``tendon`` (MJCF) added."""
    text = PAPER_MJCF.read_text(encoding="utf-8")
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / "tendon.xml"
    path.write_text(text.replace("  <keyframe>", f"  <tendon>\n    {tendon}\n  </tendon>\n  <keyframe>"),
                    encoding="utf-8")
    assert mujoco.MjModel.from_xml_path(str(path)).ntendon == 1  # the model itself is valid
    return path


def test_a_tendon_from_the_world_to_the_base_is_refused(tmp_path):
    """A stiff spatial tendon from a world site to the base is an external spring on the base."""
    path = _with_tendon(tmp_path, '<spatial name="leash" stiffness="1000" springlength="0.5">'
                        '<site site="anchor"/><site site="base_hook"/></spatial>', WORLD_ANCHOR, BASE_HOOK)
    with pytest.raises(ModelError, match="tendon 'leash' is attached to the world"):
        simulate(paper_plan(), model_path=path)


@pytest.mark.parametrize("tendon, edits", [
    ('<spatial name="strap" stiffness="1000" springlength="0.5"><site site="base_hook"/><site site="tip_hook"/>'
     '</spatial>', (BASE_HOOK, TIP_HOOK)),
    ('<fixed name="coupling" stiffness="10"><joint joint="joint1" coef="1"/><joint joint="joint2" coef="1"/></fixed>',
     ()),
])
def test_tendons_between_the_robots_own_parts_are_internal(tmp_path, tendon, edits):
    from sim.physics.plant import build_plant

    plant = build_plant(_with_tendon(tmp_path, tendon, *edits), paper_plan().kin.chain, integrator="RK4",
                        timestep_s=1e-3)
    assert plant.model.ntendon == 1


def test_the_mjcf_file_is_left_as_it_is():
    """The sim adds its actuators and sensors to a copy in memory (MjSpec), not to the file."""
    paper_run()
    raw = mujoco.MjModel.from_xml_path(str(PAPER_MJCF))
    assert raw.nu == 0 and raw.nsensor == 0


def test_planar_base_gives_the_same_physics(tmp_path):
    """A base on slide x, slide y and hinge z (the other base the planner accepts) is as free in
    the plane as the free joint: the same run, to integration precision."""
    import re

    path = model_variant(tmp_path, "planar.xml", '<freejoint name="base_free"/>',
                         '<joint name="bx" type="slide" axis="1 0 0"/><joint name="by" type="slide" axis="0 1 0"/>'
                         '<joint name="bz" type="hinge" axis="0 0 1"/>')
    path.write_text(re.sub(r"<keyframe>.*</keyframe>", "", path.read_text(), flags=re.S))
    r, ref = simulate(paper_plan(), model_path=path), paper_run()
    np.testing.assert_allclose(r.base_attitude, ref.base_attitude, atol=1e-9)
    np.testing.assert_allclose(r.ee_pose, ref.ee_pose, atol=1e-9)
    assert r.step_max["angular_momentum_max"][0] < 1e-6
