"""The joint controller: inverse dynamics along the plan with the base left free, plus PD.

The joints are driven by internal torques only (hinge actuators, see :mod:`sim.physics.plant`)::

    tau = M~(theta_r) theta_dd_r + c~(theta_r, theta_dot_r)          feedforward, precomputed
        + Kp (theta_r - theta) + Kd (theta_dot_r - theta_dot)        feedback, in the actuators

with the free-base (reduced) joint-space dynamics taken from MuJoCo's own mass matrix M
(``mj_fullM``, the joints' armature included) and bias forces less the passive ones,
c = qfrc_bias - qfrc_passive (the joints' damping and springs, which act inside the arm and so
leave the momentum and the plan unchanged), of the executed model:

    M~ = Mmm - Mmb Mbb^-1 Mbm,    c~ = cm - Mmb Mbb^-1 cb.

These come from M qdd + c = [0; tau]: the base rows carry no force (nothing acts on the base
from outside), so the base acceleration is whatever the joints' reaction makes it,
qdd_b = -Mbb^-1 (Mbm qdd_m + cb). The controller never commands the base, never writes the
state, and uses no weld, mocap or applied force: the base floats freely and its attitude drift is
MuJoCo's, not the planner's (Eq. 53).

The reference state at which M and c are evaluated has the joints' planned theta and theta_dot
and the base velocity of zero momentum, Mbb v_b + Mbm theta_dot = 0: the base rows of M qvel are
the system's linear momentum and its angular momentum about the base origin (Eq. 50-52). The
base pose of the reference state is the origin with zero yaw; the dynamics of a free-floating
system do not depend on where it is or how it is turned, so tau does not either.

Why this design, by measurement on the paper task (``benchmarks/controllers.py``; RK4, 1 ms,
2-core machine): computed torque evaluated in Python at every step from the measured state,
held over the step, runs at ~20x real time with a joint tracking error of 2e-7 rad; the
precomputed feedforward with the PD inside MuJoCo's actuators (evaluated at every RK4 stage),
stepped by ``mujoco.rollout``, runs at ~70-90x real time with 3e-9 rad. The feedforward is
evaluated on a coarse grid (:data:`FF_STEP_S`) and
interpolated with cubic splines per segment (the trajectory's jerk jumps at segment joins); each
step's control uses the reference at the step's midpoint, the average time of the RK4 stages.

Gains: the task's kp (1/s^2) and kd (1/s) are scaled to torque gains by each joint's effective
inertia at the start configuration, Kp = kp / diag(M~(theta_0)^-1), Kd = kd / diag(M~(theta_0)^-1).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.core.grid import sorted_unique
from rsplan.core.splines import Hermite, not_a_knot
from rsplan.model import dynamics as model_dynamics
from rsplan.model.dynamics import FreeBase
from rsplan.planar.trajectory import Trajectory

from sim.physics.plant import Plant

FF_STEP_S = 0.01  # grid of the feedforward inverse dynamics, s
FD_STEP_S = 1e-4  # central-difference step for theta_dd from theta_dot, s


@dataclass(frozen=True)
class Reference:
    """Planned joint motion at times t (k,): theta, theta_dot, theta_dd (k, n), rad; psi0 (k,)."""

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_dd: np.ndarray
    psi0: np.ndarray


def reference(traj: Trajectory, t) -> Reference:
    """The plan at times ``t`` (clamped to the trajectory), theta_dd by central differences of
    the planned theta_dot (Eq. 55), one-sided at the ends."""
    T = traj.duration_s
    t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, T)
    theta, theta_dot, psi0 = traj.evaluate(t)
    tp = np.minimum(t + FD_STEP_S, T)
    tm = np.maximum(t - FD_STEP_S, 0.0)
    _, dp, _ = traj.evaluate(tp)
    _, dm, _ = traj.evaluate(tm)
    theta_dd = (dp - dm) / (tp - tm)[:, None]
    return Reference(t=t, theta=theta, theta_dot=theta_dot, theta_dd=theta_dd, psi0=psi0)


def _free_base(plant: Plant) -> FreeBase:
    return FreeBase(model=plant.model, base_qpos=plant.base_qpos, base_dof=plant.base_dof,
                    joint_qpos=plant.joint_qpos, joint_dof=plant.joint_dof, base_free=plant.chain.base_kind == "free")


def reduced_dynamics(plant: Plant, theta, theta_dot) -> tuple[np.ndarray, np.ndarray]:
    """Free-base joint-space dynamics at joint states (k, n): M~ (k, n, n) and c~ (k, n), the
    passive forces taken off c~ (rsplan.model.dynamics.reduced_dynamics; the module docstring)."""
    return model_dynamics.reduced_dynamics(_free_base(plant), theta, theta_dot, passive=True)


FRICTION_V_RAD_S = 1e-3  # joint speed over which the friction-loss feedforward turns from -f to +f


def feedforward(plant: Plant, ref: Reference) -> np.ndarray:
    """(k, n) joint torques, N m, that make the free-floating plant follow ``ref`` exactly: the
    reduced dynamics (their passive part included: damping, springs) and, for joints with a
    friction loss f, the torque f tanh(theta_dot / FRICTION_V_RAD_S) that MuJoCo's friction
    constraint takes away while the joint moves."""
    M_red, c_red = reduced_dynamics(plant, ref.theta, ref.theta_dot)
    tau = (M_red @ ref.theta_dd[:, :, None])[:, :, 0] + c_red
    f = np.asarray(plant.model.dof_frictionloss, dtype=float)[plant.joint_dof]
    if np.any(f > 0):
        tau = tau + f * np.tanh(ref.theta_dot / FRICTION_V_RAD_S)
    return tau


def joint_passive(plant: Plant) -> dict:
    """What acts inside the arm's joints and the feedforward compensates, per joint that has it:
    damping (N m s/rad), stiffness (N m/rad), armature (kg m^2, part of MuJoCo's mass matrix) and
    friction loss (N m); {} for a model without any."""
    m = plant.model
    names = plant.chain.joint_names
    jid = [int(m.dof_jntid[d]) for d in plant.joint_dof]
    figures = {"damping_nms_per_rad": m.dof_damping[plant.joint_dof], "stiffness_nm_per_rad": m.jnt_stiffness[jid],
               "armature_kgm2": m.dof_armature[plant.joint_dof], "frictionloss_nm": m.dof_frictionloss[plant.joint_dof]}
    out = {k: {n: float(v) for n, v in zip(names, vals) if v != 0} for k, vals in figures.items()}
    return {k: v for k, v in out.items() if v}


def reduced_inertia(plant: Plant, theta) -> np.ndarray:
    """(n, n) M~ at joint angles ``theta``, kg m^2."""
    theta = np.asarray(theta, dtype=float)
    return reduced_dynamics(plant, theta[None], np.zeros((1, plant.n)))[0][0]


def torque_gains(plant: Plant, theta0, kp: float, kd: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-joint torque gains (N m/rad, N m s/rad) for the task's kp (1/s^2), kd (1/s).

    Each joint's gain is scaled by the inertia it sees with the other joints free,
    1 / (M~^-1)_ii, not by M~_ii: on long chains M~_ii overstates the outer joints' inertia and
    a diagonal PD on it made the closed loop stiff (eigenvalue ratio 89 on the 6-DOF model, 723
    on an 8-link chain, which diverged at any gain)."""
    eff = 1.0 / np.diag(np.linalg.inv(reduced_inertia(plant, theta0)))
    return kp * eff, kd * eff


def set_gains(plant: Plant, Kp: np.ndarray, Kd: np.ndarray):
    """Write the PD gains into the sim's actuators: force = ctrl - Kp q - Kd q_dot."""
    m = plant.model
    for i, a in enumerate(plant.actuators):
        m.actuator_gainprm[a, :] = 0.0
        m.actuator_gainprm[a, 0] = 1.0
        m.actuator_biasprm[a, :] = 0.0
        m.actuator_biasprm[a, 1] = -Kp[i]
        m.actuator_biasprm[a, 2] = -Kd[i]


@dataclass(frozen=True)
class ControlTable:
    """Open-loop actuator inputs of a run.

    Attributes:
      ctrl: (nsteps, n) actuator input of each step: tau_ff + Kp theta_r + Kd theta_dot_r at the
        step's midpoint.
      Kp, Kd: (n,) torque gains.
      grid: (k,) times of the feedforward samples; tau_ff: (k, n) the feedforward there.
    """

    ctrl: np.ndarray
    Kp: np.ndarray
    Kd: np.ndarray
    grid: np.ndarray
    tau_ff: np.ndarray


def _step(seg) -> float:
    """The feedforward grid step of a segment: FF_STEP_S, or for the ``limits`` law (whose path
    acceleration has a kink at each of TOPP-RA's grid times, rsplan.planar.toppra) an eighth of
    its smallest grid interval when that is finer (at 10 ms the spline of the feedforward smoothed the
    kinks, and the light-base arm's joints fell 0.014 deg behind; at an eighth, 1.2e-4 deg)."""
    knots = getattr(seg.profile, "knots", None)
    if knots is None:
        return FF_STEP_S
    return min(FF_STEP_S, float(np.min(np.diff(knots)[np.diff(knots) > 0])) * seg.profile.stretch / 8)


def _grid(traj: Trajectory) -> tuple[np.ndarray, list[np.ndarray]]:
    """A time grid about FF_STEP_S apart that contains every segment boundary."""
    pieces = []
    for seg in traj.segments:
        a, b = seg.t0, seg.t0 + seg.profile.duration_s
        k = max(4, int(np.ceil((b - a) / _step(seg) - 1e-9)))
        pieces.append(np.linspace(a, b, k + 1))
    grid = sorted_unique(np.concatenate(pieces))
    return grid, pieces


def control_table(plant: Plant, traj: Trajectory, timestep_s: float, nsteps: int,
                  kp: float, kd: float) -> ControlTable:
    """The control input of every step (see the module docstring)."""
    grid, pieces = _grid(traj)
    ref = reference(traj, grid)
    tau = feedforward(plant, ref)
    Kp, Kd = torque_gains(plant, traj.theta[0], kp, kd)

    tq, which = _step_times(traj, timestep_s, nsteps, pieces)
    herm = Hermite(grid, ref.theta, ref.theta_dot)
    theta_r = herm(tq)
    theta_dot_r = herm(tq, 1)
    tau_q = np.empty((nsteps, plant.n))
    for i, piece in enumerate(pieces):
        sel = which == i
        if not np.any(sel):
            continue
        idx = np.searchsorted(grid, piece)
        tau_q[sel] = not_a_knot(piece, tau[idx])(tq[sel])
    ctrl = tau_q + Kp * theta_r + Kd * theta_dot_r
    return ControlTable(ctrl=ctrl, Kp=Kp, Kd=Kd, grid=grid, tau_ff=tau)


def _step_times(traj: Trajectory, timestep_s: float, nsteps: int, pieces) -> tuple[np.ndarray, np.ndarray]:
    """(nsteps,) the midpoint of each step (clamped to the trajectory), and the piece it is in."""
    tq = np.minimum((np.arange(nsteps) + 0.5) * timestep_s, traj.duration_s)
    starts = np.array([p[0] for p in pieces])
    return tq, np.clip(np.searchsorted(starts, tq, side="right") - 1, 0, len(pieces) - 1)


def control_table_in_parts(plant: Plant, traj: Trajectory, timestep_s: float, nsteps: int,
                           kp: float, kd: float) -> tuple[ControlTable, int, object]:
    """(table, rows, rest): :func:`control_table`'s table with the rows of its first segment's
    steps (``ctrl[:rows]``) computed, and ``rest()``, which fills in the other rows and the
    feedforward of the other segments' grid in place (None when none is left). Each segment's
    feedforward and splines are its own (they join at the segment boundaries, the grid's shared
    knots), so piece by piece the table is :func:`control_table`'s bit for bit; a trajectory whose
    segments do not meet on a shared knot is computed whole. A run steps its first segment while
    ``rest`` runs beside it (sim.physics.beside)."""
    grid, pieces = _grid(traj)
    if len(pieces) < 2 or any(a[-1] != b[0] for a, b in zip(pieces, pieces[1:])):
        return control_table(plant, traj, timestep_s, nsteps, kp, kd), nsteps, None
    Kp, Kd = torque_gains(plant, traj.theta[0], kp, kd)
    tq, which = _step_times(traj, timestep_s, nsteps, pieces)
    ctrl, tau = np.empty((nsteps, plant.n)), np.empty((len(grid), plant.n))

    def fill(i: int):
        idx = np.searchsorted(grid, pieces[i])  # a run of the grid: the piece's own knots
        ref = reference(traj, grid[idx])
        tau[idx] = feedforward(plant, ref)
        sel = which == i
        if np.any(sel):
            t = tq[sel]
            herm = Hermite(grid[idx], ref.theta, ref.theta_dot)
            ctrl[sel] = not_a_knot(pieces[i], tau[idx])(t) + Kp * herm(t) + Kd * herm(t, 1)

    def rest():
        for i in range(1, len(pieces)):
            fill(i)

    fill(0)
    return ControlTable(ctrl=ctrl, Kp=Kp, Kd=Kd, grid=grid, tau_ff=tau), int(np.count_nonzero(which == 0)), rest
