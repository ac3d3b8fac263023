"""Redundancy resolution for n > 3 joints: J_g's pseudo-inverse and the
null-space term that cancels the base rotation, against an independent KKT solve of the
stated optimisation, and measured in MuJoCo on the 4- and 6-DOF models.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import rsplan.planar.redundancy as red
from rs_helpers import ROOT, compile_xml, random_chain
from rsplan.core.errors import TaskError
from rsplan.planar.kinds import make_kinematics
from rsplan.planar.kinematics import forward, jacobians
from rsplan.planar.chain import chain_from_mjmodel, load_chain
from rsplan.planar.redundancy import joint_rates
from rsplan.tasks.planar import load_task, parse_task

MJCF = ROOT / "mjcf"
TASKS = ROOT / "tasks"


def _kin(n, seed, mode="pinv"):
    rng = np.random.default_rng(6100 + 13 * n + seed)
    chain = chain_from_mjmodel(compile_xml(random_chain(rng, n=n).xml))
    return rng, chain, make_kinematics(chain, redundancy=mode)


def _kkt(Jg, c, xi_dot, mu):
    """argmin (c . q)^2 + mu^2 |q - q_p|^2 subject to Jg q = xi_dot, q_p = pinv(Jg) xi_dot,
    from the KKT system of the Lagrangian (no projector, no closed form)."""
    n = Jg.shape[1]
    qp = np.linalg.lstsq(Jg, xi_dot, rcond=None)[0]
    K = np.zeros((n + 3, n + 3))
    K[:n, :n] = 2.0 * (np.outer(c, c) + mu * mu * np.eye(n))
    K[:n, n:] = Jg.T
    K[n:, :n] = Jg
    rhs = np.concatenate([2.0 * mu * mu * qp, xi_dot])
    return np.linalg.solve(K, rhs)[:n]


@pytest.mark.parametrize("n", range(4, 9))
def test_min_base_rotation_solves_its_optimisation(n):
    rng, _, kin = _kin(n, 0)
    for _ in range(20):
        th, ps = rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi)
        xi_dot = rng.normal(size=3)
        J = jacobians(kin, th, ps)
        qp, pp, _ = joint_rates(kin, th, ps, xi_dot, "pinv")
        q, p, sigma = joint_rates(kin, th, ps, xi_dot, "min_base_rotation")
        # Both move the end-effector exactly as asked (Eq. 55).
        np.testing.assert_allclose(J.Jg @ qp, xi_dot, atol=1e-10)
        np.testing.assert_allclose(J.Jg @ q, xi_dot, atol=1e-10)
        np.testing.assert_allclose(qp, np.linalg.lstsq(J.Jg, xi_dot, rcond=None)[0], atol=1e-10)
        # The null-space term is the minimiser of the damped objective.
        mu = red.NULL_DAMPING * np.linalg.norm(J.Jbm_psi)
        np.testing.assert_allclose(q, _kkt(J.Jg, J.Jbm_psi, xi_dot, mu), atol=1e-9)
        assert abs(p) <= abs(pp) + 1e-15
        assert p == pytest.approx(J.Jbm_psi @ q, rel=1e-12, abs=1e-15)  # J_bm by another formula
        assert sigma == pytest.approx(np.linalg.svd(J.Jg, compute_uv=False)[-1], abs=1e-12)  # closed form, one state


def test_undamped_limit_is_the_reaction_null_space(monkeypatch):
    """With (almost) no damping the base does not turn at all where the null space can turn it."""
    monkeypatch.setattr(red, "NULL_DAMPING", 1e-7)
    rng, _, kin = _kin(5, 1)
    for _ in range(10):
        th, ps = rng.uniform(-np.pi, np.pi, 5), rng.uniform(-np.pi, np.pi)
        _, pp, _ = joint_rates(kin, th, ps, rng.normal(size=3), "pinv")
        _, p, _ = joint_rates(kin, th, ps, rng.normal(size=3), "min_base_rotation")
        assert abs(p) < 1e-9


def test_rates_are_linear_in_the_task_rate_and_equal_for_three_joints():
    """Linear in xi_dot (so the system stays driftless: the timing law cannot steer the base),
    batched, and Eq. 55 itself for 3 joints."""
    rng, _, kin = _kin(6, 2)
    th = rng.uniform(-np.pi, np.pi, (7, 6))
    ps = rng.uniform(-np.pi, np.pi, 7)
    xd = rng.normal(size=(7, 3))
    q1, p1, _ = joint_rates(kin, th, ps, xd, "min_base_rotation")
    q2, p2, _ = joint_rates(kin, th, ps, -2.5 * xd, "min_base_rotation")
    np.testing.assert_allclose(q2, -2.5 * q1, atol=1e-12)
    np.testing.assert_allclose(p2, -2.5 * p1, atol=1e-14)
    for i in range(7):
        qi, _, _ = joint_rates(kin, th[i], ps[i], xd[i], "min_base_rotation")
        np.testing.assert_allclose(qi, q1[i], atol=1e-12)
    rng, _, k3 = _kin(3, 0)
    th, ps, xd = rng.uniform(-np.pi, np.pi, 3), 0.3, rng.normal(size=3)
    a = joint_rates(k3, th, ps, xd, "pinv")[0]
    b = joint_rates(k3, th, ps, xd, "min_base_rotation")[0]
    np.testing.assert_allclose(a, b, atol=0)
    np.testing.assert_allclose(jacobians(k3, th, ps).Jg @ a, xd, atol=1e-10)
    with pytest.raises(ValueError, match="unknown redundancy"):
        joint_rates(k3, th, ps, xd, "fastest")
    with pytest.raises(ValueError, match="unknown redundancy"):
        make_kinematics(k3.chain, redundancy="fastest")


def test_task_key(tmp_path):
    text = (TASKS / "ffsm_4dof_reach.toml").read_text().replace("../mjcf", (MJCF).as_posix())
    assert parse_task(text, "<t>", tmp_path).timing.redundancy == "pinv"
    t = load_task(TASKS / "ffsm_4dof_min_base_rotation.toml")
    assert t.timing.redundancy == "min_base_rotation"
    assert 'redundancy = "pinv"' in text
    default = parse_task(text.replace('redundancy = "pinv"', ""), "<t>", tmp_path)
    assert default.timing.redundancy == "auto"
    assert make_kinematics(load_chain(MJCF / "ffsm_4dof.xml"), redundancy="auto").redundancy == "min_base_rotation"
    assert make_kinematics(load_chain(MJCF / "ffsm_3dof.xml"), redundancy="auto").redundancy == "pinv"
    bad = text.replace('redundancy = "pinv"', 'redundancy = "rns"')
    with pytest.raises(TaskError, match=r"timing.redundancy: expected one of pinv, min_base_rotation, auto"):
        parse_task(bad, "<t>", tmp_path)


def test_trajectory_uses_the_tasks_resolution_everywhere():
    """The integrated theta(t), its dense output, theta_dot (the sim's reference) and the
    predicted Psi0(t) all follow the chosen resolution: theta_dot is the time derivative of
    theta, Psi0_dot is J_bm theta_dot, and the end-effector follows the path."""
    import dataclasses

    from rsplan.planners.planar import plan

    t = load_task(TASKS / "ffsm_4dof_min_base_rotation.toml")
    t = dataclasses.replace(t, timing=dataclasses.replace(t.timing, segment_duration_s=4.0))
    p = plan(t, compute_spaces=False, with_cross_check=False)
    tr = p.trajectory
    assert p.kin.redundancy == "min_base_rotation"
    tt = np.linspace(0.2, 3.8, 13)
    theta, theta_dot, psi0 = tr.evaluate(tt)
    h = 1e-4
    fd = (tr.evaluate(tt + h)[0] - tr.evaluate(tt - h)[0]) / (2 * h)
    np.testing.assert_allclose(theta_dot, fd, atol=1e-7)
    fdp = (tr.evaluate(tt + h)[2] - tr.evaluate(tt - h)[2]) / (2 * h)
    np.testing.assert_allclose(fdp, np.sum(jacobians(p.kin, theta, psi0).Jbm_psi * theta_dot, axis=1), atol=1e-9)
    np.testing.assert_allclose(forward(p.kin, theta, psi0)[:, :2], tr.desired_pose(tt)[:, :2], atol=1e-8)
    # Differs from the pseudo-inverse's joint motion (the null space is used).
    p2 = plan(dataclasses.replace(t, planner="paper", timing=dataclasses.replace(t.timing, redundancy="pinv")),
              compute_spaces=False, with_cross_check=False)
    assert np.abs(p2.trajectory.theta[-1] - tr.theta[-1]).max() > 0.05


@pytest.mark.parametrize("name,theta0,sim", [
    ("ffsm_4dof.xml", [30, 60, -60, -30], ""),
    ("ffsm_6dof.xml", [20, 40, 30, -40, -40, -30], "[sim]\nkp = 25.0\nkd = 10.0\n"),
])
def test_mujoco_measures_the_base_rotation_saved(name, theta0, sim, tmp_path):
    """Peak base deflection measured in MuJoCo (free base): the null-space term cuts it by more
    than 90 % against the pseudo-inverse on the same straight path, and MuJoCo agrees with
    each prediction."""
    from rsplan.planners.planar import plan
    from sim.physics.execute import simulate

    kin = make_kinematics(load_chain(MJCF / name))
    start = forward(kin, np.radians(theta0), 0.0)
    goal = start + np.array([-1.2, -1.0, -0.5])
    peaks = {}
    for mode in ("pinv", "min_base_rotation"):
        text = (f'name = "r"\nmodel = "{(MJCF / name).as_posix()}"\nplanner = "paper"\n'
                f"[start]\njoints_deg = {[float(x) for x in theta0]}\nbase_attitude_deg = 0.0\n"
                f"[goal]\npose = [{float(goal[0])!r}, {float(goal[1])!r}, {math.degrees(goal[2])!r}]\n"
                "[limits]\nbase_attitude_deg = [-10.0, 10.0]\n"
                f'[timing]\nsegment_duration_s = 4.0\ninterval_s = 0.05\nredundancy = "{mode}"\n' + sim)
        p = plan(parse_task(text, "<t>", tmp_path), with_cross_check=False)
        assert p.realizable and len(p.waypoints) == 2, p.reason
        r = simulate(p)
        assert np.abs(r.base_attitude - r.psi0_pred).max() < 1e-6 * math.pi / 180
        np.testing.assert_allclose(r.theta[-1], p.trajectory.theta[-1], atol=1e-6)
        peaks[mode] = float(np.abs(r.base_attitude - r.base_attitude[0]).max())
    assert peaks["pinv"] > 0.3 * math.pi / 180
    assert peaks["min_base_rotation"] < 0.1 * peaks["pinv"]
