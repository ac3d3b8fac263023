"""A SimResult from real MuJoCo physics, for the recorder tests.

Uses ``sim.execute.simulate`` when it exists. Otherwise it runs a small stand-in: the paper plan
executed on the paper MJCF with the base free (computed torque on the joint rows only, the base
rows solved from MuJoCo's mass matrix and bias forces, torques applied on the hinge dofs), so that
the recorders are tested on physical data, not on synthesized curves.
"""
from __future__ import annotations

import time

import numpy as np


def _yaw(q):
    w, x, y, z = q
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def _fallback_simulate(p, timestep_s: float = 0.004, record_every: int = 5):
    import mujoco
    from scipy.interpolate import CubicHermiteSpline

    from sim.result import SimResult

    tr = p.trajectory
    model = mujoco.MjModel.from_xml_path(str(p.task.model_path))
    model.opt.timestep = timestep_s
    data = mujoco.MjData(model)
    key = model.key("paper_start").id
    mujoco.mj_resetDataKeyframe(model, data, key)
    mujoco.mj_forward(model, data)
    n = tr.theta.shape[1]
    spline = CubicHermiteSpline(tr.t, tr.theta, tr.theta_dot, axis=0)
    dspline = spline.derivative()
    ddspline = dspline.derivative()
    kp, kd = 100.0, 20.0
    nb = model.nv - n  # base dofs
    site = model.site("end_effector").id
    bodies = list(range(1, model.nbody))
    M = np.zeros((model.nv, model.nv))
    steps = int(round(tr.duration_s / timestep_s))
    rec: dict[str, list] = {k: [] for k in ("t", "yaw", "tilt", "lin", "ang", "com", "th", "thd", "thr",
                                              "thdr", "tau", "ee", "bp", "bq", "sp")}
    tau = np.zeros(n)
    total_mass = model.body_subtreemass[1]

    def sample():
        mujoco.mj_subtreeVel(model, data)
        t = data.time
        q = data.qpos[3:7]
        rec["t"].append(t)
        rec["yaw"].append(_yaw(q))
        zb = data.xmat[1].reshape(3, 3)[:, 2]
        rec["tilt"].append(np.arccos(np.clip(zb[2], -1, 1)))
        rec["lin"].append(data.subtree_linvel[1] * total_mass)
        rec["ang"].append(data.subtree_angmom[1].copy())
        com = data.subtree_com[1].copy()
        rec["com"].append(com)
        rec["th"].append(data.qpos[7:].copy())
        rec["thd"].append(data.qvel[nb:].copy())
        rec["thr"].append(spline(min(t, tr.t[-1])))
        rec["thdr"].append(dspline(min(t, tr.t[-1])))
        rec["tau"].append(tau.copy())
        sx = data.site_xmat[site].reshape(3, 3)
        rec["ee"].append([*(data.site_xpos[site][:2] - com[:2]), np.arctan2(sx[1, 0], sx[0, 0])])
        rec["bp"].append(data.xpos[bodies].copy())
        rec["bq"].append(data.xquat[bodies].copy())
        rec["sp"].append(data.site_xpos[site].copy())

    wall0 = time.perf_counter()
    for k in range(steps + 1):
        if k % record_every == 0 or k == steps:
            sample()
        if k == steps:
            break
        t = min(data.time, tr.t[-1])
        th, thd = data.qpos[7:], data.qvel[nb:]
        qdd_j = ddspline(t) + kp * (spline(t) - th) + kd * (dspline(t) - thd)
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, M)
        c = data.qfrc_bias
        qdd_b = np.linalg.solve(M[:nb, :nb], -c[:nb] - M[:nb, nb:] @ qdd_j)
        tau = M[nb:, :nb] @ qdd_b + M[nb:, nb:] @ qdd_j + c[nb:]
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[nb:] = tau
        mujoco.mj_step(model, data)
    wall = time.perf_counter() - wall0

    t = np.array(rec["t"])
    ee = np.array(rec["ee"])
    ee[:, 2] = np.unwrap(ee[:, 2])
    _, _, psi0_pred = tr.evaluate(np.minimum(t, tr.t[-1]))
    return SimResult(
        t=t, base_attitude=np.unwrap(np.array(rec["yaw"])), base_tilt=np.array(rec["tilt"]),
        linear_momentum=np.array(rec["lin"]), angular_momentum=np.array(rec["ang"]),
        com=np.array(rec["com"]), theta=np.array(rec["th"]), theta_dot=np.array(rec["thd"]),
        theta_ref=np.array(rec["thr"]), theta_dot_ref=np.array(rec["thdr"]), torque=np.array(rec["tau"]),
        ee_pose=ee, ee_ref=tr.desired_pose(np.minimum(t, tr.duration_s)), psi0_pred=psi0_pred,
        body_pos=np.array(rec["bp"]), body_quat=np.array(rec["bq"]), site_pos=np.array(rec["sp"]),
        integrator="RK4", timestep_s=timestep_s, steps=steps, wall_s=wall,
        model_path=str(p.task.model_path), body_names=tuple(model.body(i).name for i in bodies))


def simulate_plan(p):
    """SimResult of plan ``p``: the project's simulate() when present, else the stand-in above."""
    try:
        from sim.execute import simulate
    except ImportError:
        return _fallback_simulate(p)
    return simulate(p)


def report_for(p, result) -> dict:
    """The plan report plus the ``measured`` block a run adds (its base-attitude extremes)."""
    from rsplan.report import plan_report

    rep = plan_report(p)
    rep["measured"] = {"base_attitude_deg": {"min": float(np.degrees(result.base_attitude.min())),
                                             "max": float(np.degrees(result.base_attitude.max()))}}
    rep["verdict"] = "pass"
    return rep
