"""The free-floating joint-space dynamics of a compiled MuJoCo model, for any chain.

With nothing acting on the base from outside, M qdd + c = [0; tau] has base rows that carry no
force, so the base acceleration is whatever the joints' reaction makes it,
qdd_b = -Mbb^-1 (Mbm qdd_m + cb), and the joints see the reduced dynamics

    M~ = Mmm - Mmb Mbb^-1 Mbm,    c~ = cm - Mmb Mbb^-1 cb,

with M MuJoCo's mass matrix (``mj_fullM``, the joints' armature included) and c its bias forces
(``qfrc_bias``), less the passive ones (``qfrc_passive``: the joints' damping and springs) when
asked. The base velocity of each state is that of zero momentum, Mbb v_b + Mbm theta_dot = 0 (the
base rows of M qvel are the system's linear momentum and its angular momentum about the base
origin, Eq. 50-52); the base pose is the origin with zero yaw, since the dynamics of a
free-floating system do not depend on where it is or how it is turned.

sim's controller (sim.physics.control) computes its feedforward with these; the spatial
``limits`` law (rsplan.spatial.timing) bounds the joint torques with them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FreeBase:
    """A compiled model's addresses for the reduced dynamics: the base joints' qpos and dofs (a free
    joint: 7 and 6; a planar base: 3 and 3), the chain's hinges' qpos and dofs (n,)."""

    model: object
    base_qpos: np.ndarray
    base_dof: np.ndarray
    joint_qpos: np.ndarray
    joint_dof: np.ndarray
    base_free: bool = True


def free_base(model, base_body: str, joint_names) -> FreeBase:
    """The :class:`FreeBase` of ``model`` with the base body ``base_body`` (a free joint) and the
    chain's hinges ``joint_names``."""
    b = model.body(base_body).id
    j0 = int(model.body_jntadr[b])
    if model.body_jntnum[b] != 1 or j0 < 0:
        raise ValueError(f"base body {base_body!r} needs one free joint")
    qa, da = int(model.jnt_qposadr[j0]), int(model.jnt_dofadr[j0])
    jids = [model.joint(name).id for name in joint_names]
    return FreeBase(model=model, base_qpos=np.arange(qa, qa + 7), base_dof=np.arange(da, da + 6),
                    joint_qpos=np.array([model.jnt_qposadr[j] for j in jids]),
                    joint_dof=np.array([model.jnt_dofadr[j] for j in jids]))


def reference_qpos(fb: FreeBase) -> np.ndarray:
    """qpos0 with the base at the origin and zero yaw (the joints are set per state)."""
    q0 = np.array(fb.model.qpos0, dtype=float)
    bq = fb.base_qpos
    if fb.base_free:
        q0[bq[0:3]] = 0.0
        q0[bq[3:7]] = [1.0, 0.0, 0.0, 0.0]
    else:
        q0[bq] = 0.0
    return q0


def reduced_dynamics(fb: FreeBase, theta, theta_dot, *, passive: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """M~ (k, n, n) and c~ (k, n) at the joint states (k, n) (the module docstring); with
    ``passive``, c~ has the joints' damping and springs taken off (what the actuators must add).
    ``theta_dot`` None: M~ only (c~ None), without the velocity stage."""
    import mujoco

    m = fb.model
    d = mujoco.MjData(m)
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    k, nv = len(theta), m.nv
    b, j, jq = fb.base_dof, fb.joint_dof, fb.joint_qpos
    q0 = reference_qpos(fb)
    M = np.zeros((k, nv, nv))
    Q = np.tile(q0, (k, 1))
    Q[:, jq] = theta
    qpos = d.qpos  # views into d, fetched once (each attribute access makes a new array)
    for i in range(k):  # position stage: the mass matrix
        qpos[:] = Q[i]
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_fullM(m, d, M[i])
    Mbb = M[:, b][:, :, b]
    Mbm = M[:, b][:, :, j]
    Mmm = M[:, j][:, :, j]
    n = len(j)
    if theta_dot is None:
        return Mmm - np.swapaxes(Mbm, 1, 2) @ np.linalg.solve(Mbb, Mbm), None
    theta_dot = np.atleast_2d(np.asarray(theta_dot, dtype=float))
    vb = -np.linalg.solve(Mbb, (Mbm @ theta_dot[:, :, None]))[:, :, 0]
    c = np.zeros((k, nv))
    V = np.zeros((k, nv))
    V[:, j] = theta_dot
    V[:, b] = vb
    qvel, bias, pas = d.qvel, d.qfrc_bias, d.qfrc_passive
    for i in range(k):  # velocity stage: the bias forces at the zero-momentum velocity
        qpos[:] = Q[i]
        qvel[:] = V[i]
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_fwdVelocity(m, d)
        np.subtract(bias, pas, out=c[i]) if passive else np.copyto(c[i], bias)
    X = np.linalg.solve(Mbb, np.concatenate([Mbm, c[:, b, None]], axis=2))
    MbmT = np.swapaxes(Mbm, 1, 2)
    return Mmm - MbmT @ X[:, :, :n], c[:, j] - (MbmT @ X[:, :, n:])[:, :, 0]
