"""Execute a plan in MuJoCo with the base floating freely, and measure what physics does.

:func:`simulate` takes a :class:`rsplan.planner.Plan` and runs its joint trajectory on the MJCF
model (the planning model, or ``[sim] model`` when the task names another one):

1. The plant (:mod:`sim.plant`): the MJCF plus joint actuators and sensors added with MjSpec, the
   task's integrator and timestep, and checks that nothing outside the system acts on it.
2. The start state: the task's joint angles and base attitude, zero velocities (so zero momentum),
   and the base placed so that the system's centre of mass is at the origin.
3. The controller (:mod:`sim.control`): inverse dynamics along the plan with the base rows of the
   equations of motion left free, plus PD feedback inside the actuators. Only internal joint
   torques act. Nothing pushes, welds or moves the base; the state is never written during
   the run.
4. Stepping: ``mujoco.rollout`` in chunks, open loop on the precomputed actuator inputs. A chunk
   starts from the exact state the previous one ended in (MuJoCo's full physics state, copied
   bit for bit), so chunking changes nothing; it only lets progress be reported and a divergence
   be caught early.
5. Measuring: MuJoCo's own sensors at every step (subtree centre of mass, linear velocity and
   angular momentum of the whole system, body and end-effector frames, actuator forces), kept at
   every ``record_every``-th step (10 ms of simulated time by default) as a
   :class:`sim.result.SimResult`, with maxima of momentum, tilt and CoM drift over every step,
   and, for limited joints (MJCF ``range``; MuJoCo enforces them as joint-limit constraints),
   the deepest intrusion into a joint's range end over every step
   (``step_max["joint_limit_intrusion_max"]``, rad: minus the margin the run kept).

Divergence: a MuJoCo warning (NaN, Inf or huge accelerations, ...) or a non-finite state stops
the run with a :class:`sim.errors.DivergenceError` that gives the time and the reason. MuJoCo's
warnings are captured for this and not printed.

``base_disturbance_nm`` applies an external torque about z to the base (through
``xfrc_applied``). It exists only so that tests can show that the momentum check catches a base
that is not free; the task file cannot set it.
"""
from __future__ import annotations

import contextlib
import math
import re
import time
from pathlib import Path

import numpy as np

from rsplan.rotation import tilt_of, yaw_of

from .control import control_table, set_gains
from .errors import DivergenceError, SimError
from .measure import unwrap_near
from .plant import Plant, build_plant, initial_qpos
from .result import SimResult

DEFAULT_SAMPLE_INTERVAL_S = 0.01  # recorded samples, s of simulated time
PROGRESS_CHUNKS = 40  # rollout chunks of a run (progress is reported after each)
CONTROLLER = "feedforward free-base inverse dynamics (MuJoCo M, qfrc_bias) + joint PD in the actuators"


@contextlib.contextmanager
def _captured_warnings():
    """Collect MuJoCo's warning texts instead of printing them (restores the old handler)."""
    import mujoco

    messages: list[str] = []
    old = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(old)


def _warning_count(data) -> int:
    return int(sum(w.number for w in data.warning))


def _clear_warnings(data):
    for w in data.warning:
        w.number = 0
        w.lastinfo = 0


def _explain(plant: Plant, messages: list[str], data) -> str:
    """A readable reason from MuJoCo's warning text (the joint named where MuJoCo gives a DOF)."""
    import mujoco

    if messages:
        text = re.sub(r"\s*Time = [-0-9.eE+]+\.?\s*$", "", messages[-1].strip())
        mdof = re.search(r"DOF (\d+)", text)
        if mdof:
            dof = int(mdof.group(1))
            if 0 <= dof < plant.model.nv:
                jid = int(plant.model.dof_jntid[dof])
                name = mujoco.mj_id2name(plant.model, mujoco.mjtObj.mjOBJ_JOINT, jid) or f"#{jid}"
                text += f" (joint '{name}')"
        return f"MuJoCo: {text}"
    for i, w in enumerate(data.warning):
        if w.number:
            return f"MuJoCo warning {mujoco.mjtWarning(i).name}"
    return "the state became NaN or infinite"


def _locate(plant: Plant, data, state0, controls, spec_bits, first_step: int, dt: float,
            messages: list[str]) -> tuple[int, str]:
    """Replay a chunk one step at a time; return the step at which it first went wrong, and why."""
    import mujoco

    m = plant.model
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    mujoco.mj_setState(m, data, state0, full)
    _clear_warnings(data)
    messages.clear()
    for i, row in enumerate(controls):
        mujoco.mj_setState(m, data, row, spec_bits)
        mujoco.mj_step(m, data)
        if _warning_count(data) or not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            return first_step + i, _explain(plant, messages, data)
    return first_step + len(controls), _explain(plant, messages, data)


class _StepMax:
    """Running maxima, with their times, of figures that are checked at every step."""

    def __init__(self):
        self.best: dict[str, tuple[float, float]] = {}

    def update(self, key: str, values: np.ndarray, times: np.ndarray):
        i = int(np.argmax(values))
        v = float(values[i])
        if key not in self.best or v > self.best[key][0]:
            self.best[key] = (v, float(times[i]))


def _check_settings(integrator, timestep_s, kp, kd, sample_interval_s):
    from rsplan.task import INTEGRATORS

    if integrator not in INTEGRATORS:
        raise SimError(f"unknown integrator {integrator!r}; expected one of {', '.join(INTEGRATORS)}")
    for name, v, positive in (("timestep_s", timestep_s, True), ("kp", kp, False), ("kd", kd, False),
                              ("sample_interval_s", sample_interval_s, True)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise SimError(f"{name} must be a finite number, got {v!r}")
        if positive and not v > 0:
            raise SimError(f"{name} must be positive, got {v}")
        if not positive and v < 0:
            raise SimError(f"{name} must be non-negative, got {v}")


def simulate(plan, *, model_path: str | Path | None = None, integrator: str | None = None,
             timestep_s: float | None = None, kp: float | None = None, kd: float | None = None,
             sample_interval_s: float = DEFAULT_SAMPLE_INTERVAL_S, chunk_steps: int | None = None,
             progress=None, base_disturbance_nm: float = 0.0) -> SimResult:
    """Run ``plan`` in MuJoCo with a free-floating base and measure it.

    Args:
      plan: a realizable plan (``plan.trajectory`` set).
      model_path: MJCF to execute; default ``[sim] model`` of the task, else the planning model.
      integrator, timestep_s, kp, kd: default to the task's ``[sim]`` settings.
      sample_interval_s: spacing of the recorded samples (rounded to whole steps).
      chunk_steps: physics steps per rollout chunk (default: about PROGRESS_CHUNKS chunks).
      progress: called as ``progress(fraction_done, t_sim_s)`` after each chunk.
      base_disturbance_nm: test hook, an external torque about z on the base (see module doc).
    Raises:
      SimError: invalid settings or model, or (DivergenceError) a diverging simulation.
      ModelError: a model that is missing, broken or not a planar free-floating chain.
    """
    import mujoco
    import mujoco.rollout

    wall0 = time.perf_counter()
    task = plan.task
    if plan.trajectory is None:
        raise SimError(f"{task.name}: the plan has no trajectory ({plan.reason}); nothing to simulate")
    spec = task.sim
    integrator = spec.integrator if integrator is None else integrator
    dt = spec.timestep_s if timestep_s is None else timestep_s
    kp = spec.kp if kp is None else kp
    kd = spec.kd if kd is None else kd
    _check_settings(integrator, dt, kp, kd, sample_interval_s)
    dt = float(dt)
    path = Path(model_path) if model_path is not None else (spec.model or task.model_path)
    traj = plan.trajectory

    plant = build_plant(path, plan.kin.chain, integrator=integrator, timestep_s=dt)
    m = plant.model
    d = mujoco.MjData(m)
    timings = {"build": time.perf_counter() - wall0}

    T = float(traj.duration_s)
    nsteps = max(1, int(math.ceil(T / dt - 1e-9)))
    every = max(1, int(round(sample_interval_s / dt)))
    t1 = time.perf_counter()
    table = control_table(plant, traj, dt, nsteps, kp, kd)
    set_gains(plant, table.Kp, table.Kd)
    controls = table.ctrl
    bits = mujoco.mjtState.mjSTATE_CTRL
    if base_disturbance_nm:
        bits |= mujoco.mjtState.mjSTATE_XFRC_APPLIED
        xfrc = np.zeros((nsteps, m.nbody * 6))
        xfrc[:, plant.base_body * 6 + 5] = float(base_disturbance_nm)
        controls = np.hstack([controls, xfrc])
    timings["control"] = time.perf_counter() - t1

    # Start state.
    t2 = time.perf_counter()
    d.qpos[:] = initial_qpos(plant, d, task.start_joints, task.start_base_attitude)
    d.qvel[:] = 0.0
    d.time = 0.0
    mujoco.mj_forward(m, d)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    nstate = mujoco.mj_stateSize(m, full)
    state = np.empty(nstate)
    mujoco.mj_getState(m, d, state, full)
    iq = 1  # full physics state: time, qpos, qvel, act, ...
    iv = 1 + m.nq
    sl = plant.sensors
    com0 = np.array(d.sensordata[sl["com"]])

    chunk = int(chunk_steps) if chunk_steps else every * max(1, math.ceil(nsteps / (PROGRESS_CHUNKS * every)))
    if chunk < 1:
        raise SimError(f"chunk_steps must be positive, got {chunk_steps}")
    step_max = _StepMax()
    keep_pre, keep_sens, keep_k = [], [], []
    limited = plant.chain.joint_ranges is not None
    if limited:
        jr = np.asarray(plant.chain.joint_ranges, dtype=float)
        jq = iq + plant.joint_qpos

    def account(sens: np.ndarray, pre: np.ndarray, ks: np.ndarray):
        tt = ks * dt
        step_max.update("linear_momentum_max", np.linalg.norm(sens[:, sl["linvel"]], axis=1) * plant.total_mass, tt)
        step_max.update("angular_momentum_max", np.linalg.norm(sens[:, sl["angmom"]], axis=1), tt)
        step_max.update("com_drift_max", np.linalg.norm(sens[:, sl["com"]] - com0, axis=1), tt)
        step_max.update("tilt_max", np.abs(tilt_of(sens[:, sl["body_quat"][0]])), tt)
        if limited:
            th = pre[:, jq]
            intrusion = np.max(np.maximum(jr[:, 0] - th, th - jr[:, 1]), axis=1)
            step_max.update("joint_limit_intrusion_max", intrusion, tt)
        sel = (ks % every == 0) | (ks == nsteps)
        keep_pre.append(pre[sel])
        keep_sens.append(sens[sel])
        keep_k.append(ks[sel])

    with _captured_warnings() as messages:
        s = 0
        while s < nsteps:
            e = min(nsteps, s + chunk)
            ctrl_c = controls[s:e]
            _clear_warnings(d)
            messages.clear()
            st, se = mujoco.rollout.rollout(m, d, state, ctrl_c[None], control_spec=int(bits), nstep=e - s)
            st, se = st[0], se[0]
            if _warning_count(d) or messages or not (np.all(np.isfinite(st)) and np.all(np.isfinite(se))):
                k, why = _locate(plant, d, state, ctrl_c, int(bits), s, dt, messages)
                t_bad = k * dt
                raise DivergenceError(
                    f"{path}: the simulation diverged at t = {t_bad:.4f} s (step {k + 1} of {nsteps}): "
                    f"{why}; check [sim] timestep_s ({dt:g} s), integrator ({integrator}), kp ({kp:g}) "
                    f"and kd ({kd:g})", t_bad, why)
            # sensordata row i belongs to the state before step s + i (MuJoCo evaluates the
            # sensors in mj_forward, before integrating).
            pre = np.vstack([state[None, :], st[:-1]])
            account(se, pre, np.arange(s, e))
            state = st[-1].copy()
            s = e
            if progress is not None:
                progress(s / nsteps, s * dt)
        # The final state, with its sensors.
        mujoco.mj_setState(m, d, state, full)
        d.ctrl[:] = table.ctrl[-1]
        if base_disturbance_nm:
            d.xfrc_applied[plant.base_body, 5] = float(base_disturbance_nm)
        mujoco.mj_forward(m, d)
        if _warning_count(d) or not np.all(np.isfinite(d.sensordata)):
            raise DivergenceError(f"{path}: the simulation diverged at t = {nsteps * dt:.4f} s: "
                                  f"{_explain(plant, messages, d)}", nsteps * dt, "final state")
        account(np.array(d.sensordata)[None, :], state[None, :], np.array([nsteps]))
    timings["step"] = time.perf_counter() - t2

    t3 = time.perf_counter()
    pre = np.concatenate(keep_pre)
    sens = np.concatenate(keep_sens)
    ks = np.concatenate(keep_k)
    t = ks * dt
    qpos = pre[:, iq:iq + m.nq]
    qvel = pre[:, iv:iv + m.nv]
    tref = np.minimum(t, T)
    theta_ref, theta_dot_ref, psi0_pred = traj.evaluate(tref)
    ee_ref = traj.desired_pose(tref)
    com = sens[:, sl["com"]]
    base_q = sens[:, sl["body_quat"][0]]
    ee_quat = sens[:, sl["ee_quat"]]
    site = sens[:, sl["ee_pos"]]
    ee = np.column_stack([site[:, :2] - com[:, :2], unwrap_near(yaw_of(ee_quat), float(ee_ref[0, 2]))])
    body_pos = np.stack([sens[:, s_] for s_ in sl["body_pos"]], axis=1)
    body_quat = np.stack([sens[:, s_] for s_ in sl["body_quat"]], axis=1)
    result = SimResult(
        t=t,
        base_attitude=unwrap_near(yaw_of(base_q), float(task.start_base_attitude)),
        base_tilt=tilt_of(base_q),
        linear_momentum=sens[:, sl["linvel"]] * plant.total_mass,
        angular_momentum=sens[:, sl["angmom"]].copy(),
        com=com.copy(),
        theta=qpos[:, plant.joint_qpos].copy(),
        theta_dot=qvel[:, plant.joint_dof].copy(),
        theta_ref=theta_ref,
        theta_dot_ref=theta_dot_ref,
        torque=sens[:, sl["torque"]].copy(),
        ee_pose=ee,
        ee_ref=ee_ref,
        psi0_pred=psi0_pred,
        body_pos=body_pos,
        body_quat=body_quat,
        site_pos=site.copy(),
        integrator=integrator,
        timestep_s=dt,
        steps=nsteps,
        wall_s=0.0,
        model_path=str(path),
        body_names=plant.chain.body_names,
        record_every=every,
        step_max=dict(step_max.best),
        timings_s=timings,
        controller={"kind": CONTROLLER, "kp_per_s2": float(kp), "kd_per_s": float(kd),
                    "Kp_nm_per_rad": [float(x) for x in table.Kp],
                    "Kd_nms_per_rad": [float(x) for x in table.Kd],
                    "feedforward_grid_s": float(np.diff(table.grid).max())},
    )
    timings["measure"] = time.perf_counter() - t3
    import dataclasses

    return dataclasses.replace(result, wall_s=time.perf_counter() - wall0, timings_s=dict(timings))
