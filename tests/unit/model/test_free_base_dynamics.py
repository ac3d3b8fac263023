"""The free-floating reduced dynamics (rsplan.model.dynamics) against MuJoCo's own forward
dynamics: at a zero-momentum state, the joint torques tau = M~ theta_dd + c~ applied to the hinges,
nothing to the base, make mj_forward's joint accelerations theta_dd; and M~ is symmetric positive
definite. On the published UR5e (damping and armature) and on the 7-joint model."""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

import rsplan
from rsplan.model.dynamics import free_base, reduced_dynamics, reference_qpos
from rsplan.planners.spatial import load_task_model

ROOT = Path(__file__).resolve().parents[3]
TASKS = [ROOT / "tasks" / "arms" / "ur5e_bus60_reach30_free_5deg.toml", ROOT / "tasks" / "arms" / "panda_bus60_reach30_free_5deg.toml",
         ROOT / "tasks" / "spatial" / "spatial_7dof_reach.toml"]


@pytest.mark.parametrize("task_path", TASKS, ids=lambda p: p.stem)
@pytest.mark.parametrize("passive", [True, False])
def test_the_reduced_torques_give_mujocos_joint_accelerations(task_path, passive):
    chain, robot = load_task_model(rsplan.load_task(task_path))
    m = robot.model
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)  # the file's own servos (sim replaces them)
    fb = free_base(m, robot.base, chain.joint_names)
    rng = np.random.default_rng(7)
    theta = chain.joint_ranges.mean(axis=1) + rng.uniform(-0.5, 0.5, chain.n)
    theta = np.where(np.isfinite(theta), theta, rng.uniform(-1, 1, chain.n))
    theta_dot, theta_dd = rng.normal(size=chain.n), rng.normal(size=chain.n)
    M, c = reduced_dynamics(fb, theta[None], theta_dot[None], passive=passive)
    tau = M[0] @ theta_dd + c[0]
    assert np.allclose(M[0], M[0].T, atol=1e-12) and np.linalg.eigvalsh(M[0]).min() > 0
    assert np.abs(reduced_dynamics(fb, theta[None], None)[0] - M).max() < 1e-12  # M~ alone: the same
    d = mujoco.MjData(m)
    d.qpos[:] = reference_qpos(fb)
    d.qpos[fb.joint_qpos] = theta
    mujoco.mj_forward(m, d)
    Mfull = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, Mfull)
    b, j = fb.base_dof, fb.joint_dof
    d.qvel[j] = theta_dot
    d.qvel[b] = -np.linalg.solve(Mfull[np.ix_(b, b)], Mfull[np.ix_(b, j)] @ theta_dot)  # zero momentum
    d.qfrc_applied[:] = 0.0
    d.qfrc_applied[j] = tau
    if not passive:  # c~ leaves the passive forces out: cancel MuJoCo's damping
        mujoco.mj_forward(m, d)
        d.qfrc_applied[j] -= d.qfrc_passive[j]
    mujoco.mj_forward(m, d)
    assert np.abs(d.qacc[j] - theta_dd).max() < 1e-8 * (1 + np.abs(theta_dd).max())
