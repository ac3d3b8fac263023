"""Execute a plan in MuJoCo with the base floating freely, and measure what physics does.

:func:`simulate` takes a :class:`rsplan.planners.planar.Plan` and runs its joint trajectory on the MJCF
model (the planning model, or ``[sim] model`` when the task names another one, edited by
``[sim.perturb]`` when it has one, as ``rsplan sweep`` edits a sample's: :func:`perturbed_plant`):

1. The plant (:mod:`sim.physics.plant`): the MJCF plus joint actuators and sensors added with MjSpec, the
   task's integrator and timestep, and checks that nothing outside the system acts on it.
2. The start state (:func:`start_state`): the task's joint angles and base attitude (plus
   ``[sim] start_joints_offset_deg`` / ``start_base_attitude_offset_deg``: only the executed start
   moves, the plan keeps the task's), zero velocities (so zero momentum), and the base placed so
   that the system's centre of mass is at the origin.
3. The controller (:mod:`sim.physics.control`): inverse dynamics along the plan with the base rows of the
   equations of motion left free, plus PD feedback inside the actuators, computed on the executed
   model or on ``[sim] controller_model`` (what the robot knows, when physics differs). Only internal joint
   torques act. Nothing pushes, welds or moves the base; the state is never written during
   the run.
4. Stepping: ``mujoco.rollout`` in chunks, open loop on the precomputed actuator inputs. A chunk
   starts from the exact state the previous one ended in (MuJoCo's full physics state, copied
   bit for bit), so chunking changes nothing; it only lets progress be reported and a divergence
   be caught early. The rollout leaves Python's lock free, so a run given a lane
   (sim.physics.beside) hands it what the next chunk does not wait for: the control table's later
   segments, each chunk's measuring, the plan's reference at the kept times. The numbers are
   those computed in line, bit for bit (tests/unit/physics/test_beside.py).
5. Measuring: MuJoCo's own sensors at every step (subtree centre of mass, linear velocity and
   angular momentum of the whole system, body and end-effector frames, actuator forces), kept at
   every ``record_every``-th step (10 ms of simulated time by default) as a
   :class:`sim.physics.result.SimResult`, with maxima of momentum, tilt and CoM drift over every step,
   and, for limited joints (MJCF ``range``; MuJoCo enforces them as joint-limit constraints),
   the deepest intrusion into a joint's range end over every step
   (``step_max["joint_limit_intrusion_max"]``, rad: minus the margin the run kept). Where the plan
   declares geom pairs (``plan.collision``), the plant has contacts on for exactly those pairs and
   a distance and a contact sensor each (sim.physics.clearance), read from the same sensor rows:
   each pair's smallest distance over every step, the steps in contact and the contact force
   (``SimResult.clearance``). Without pairs the run is what it was, bit for bit.

Divergence: a MuJoCo warning (NaN, Inf or huge accelerations, ...) or a non-finite state stops
the run with a :class:`sim.errors.DivergenceError` that gives the time and the reason. MuJoCo's
warnings are captured for this and not printed.

``base_disturbance_nm`` applies an external torque about z to the base (through
``xfrc_applied``). It exists only so that tests can show that the momentum check catches a base
that is not free; the task file cannot set it.
"""
from __future__ import annotations

import dataclasses
import math
import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rsplan.core import budget
from rsplan.core.mjwarnings import captured_warnings
from rsplan.core.rotation import tilt_of, yaw_of
from rsplan.tasks.planar import sim_setting_problems

from sim.physics.clearance import ClearanceTracker
from sim.physics.control import control_table, control_table_in_parts, joint_passive, set_gains
from sim.errors import DivergenceError, SimError
from sim.physics.measure import unwrap_near
from sim.physics.plant import Plant, build_plant, initial_qpos
from sim.physics.result import SimResult

DEFAULT_SAMPLE_INTERVAL_S = 0.01  # recorded samples, s of simulated time
PROGRESS_CHUNKS = 10  # rollout chunks of a run (progress is reported after each) ...
MAX_CHUNK_STEPS = 5000  # ... of at most this many steps, or one recording interval (a Ctrl-C waits for the chunk)
# Few chunks: between two, the rollout takes Python's lock back from the work beside it (sim.physics.beside);
# at 40 chunks that cost the paper run more (70 ms) than the work moved beside it saved.
CONTROLLER = "feedforward free-base inverse dynamics (MuJoCo M, qfrc_bias) + joint PD in the actuators"


def _warning_count(data) -> int:
    return int(data.warning.number.sum())  # the list's fields as arrays: 40x cheaper than a loop over it


def _clear_warnings(data):
    data.warning.number[:] = 0
    data.warning.lastinfo[:] = 0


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

    def update_each(self, key: str, values: np.ndarray, times: np.ndarray):
        """Per-column maxima of ``values`` (k, n): stored as ((n,) values, (n,) times)."""
        i = np.argmax(values, axis=0)
        v, t = values[i, np.arange(values.shape[1])], times[i]
        if key in self.best:
            old_v, old_t = self.best[key]
            better = v > old_v
            v, t = np.where(better, v, old_v), np.where(better, t, old_t)
        self.best[key] = (np.asarray(v, float), np.asarray(t, float))


@dataclass(frozen=True)
class _Settings:
    """The run's settings: the task's [sim] table with the caller's overrides, validated."""

    path: Path
    integrator: str
    dt: float
    kp: float
    kd: float
    every: int  # physics steps between recorded samples
    nsteps: int


def _settings(plan, model_path, integrator, timestep_s, kp, kd, sample_interval_s) -> _Settings:
    spec = plan.task.sim
    given = dict(integrator=spec.integrator if integrator is None else integrator,
                 timestep_s=spec.timestep_s if timestep_s is None else timestep_s,
                 kp=spec.kp if kp is None else kp, kd=spec.kd if kd is None else kd,
                 sample_interval_s=sample_interval_s)
    for key, msg in sim_setting_problems(**given):
        raise SimError(f"{key}: {msg}")
    dt = float(given["timestep_s"])
    steps = budget.physics_steps(float(plan.trajectory.duration_s), dt)
    if steps > budget.MAX_PHYSICS_STEPS:
        raise SimError(f"{plan.task.source}: sim.timestep_s: "
                       + budget.over("physics steps of the path (duration / timestep_s)", steps, budget.MAX_PHYSICS_STEPS))
    return _Settings(path=Path(model_path) if model_path is not None else (spec.model or plan.task.model_path),
                     integrator=given["integrator"], dt=dt, kp=given["kp"], kd=given["kd"],
                     every=max(1, int(round(sample_interval_s / dt))),
                     nsteps=max(1, int(math.ceil(float(plan.trajectory.duration_s) / dt - 1e-9))))


class _Samples:
    """What a run keeps: extremes over every physics step (momentum, CoM drift, tilt, the base
    attitude, joint-limit intrusion, each joint's |rate| and |torque|; the clearance of a plant's
    geom pairs, sim.physics.clearance.ClearanceTracker) and the full state and sensors of every
    ``every``-th step and the last."""

    def __init__(self, plant: Plant, com0, every: int, nsteps: int, dt: float, psi_start: float = 0.0):
        self.plant, self.com0, self.every, self.nsteps, self.dt = plant, com0, every, nsteps, dt
        self.last_yaw = float(psi_start)  # the base attitude, continuous across chunks
        self.step_max = _StepMax()
        self.pre, self.sens, self.k = [], [], []
        self.ranges = None if plant.chain.joint_ranges is None else np.asarray(plant.chain.joint_ranges, float)
        self.clearance = None if plant.clearance is None else ClearanceTracker(plant.clearance, dt)

    def add(self, sens: np.ndarray, pre: np.ndarray, ks: np.ndarray):
        """Sensor rows ``sens`` of the states ``pre`` (full physics state, before steps ``ks``)."""
        sl, tt = self.plant.sensors, ks * self.dt
        sm = self.step_max
        sm.update("linear_momentum_max", np.linalg.norm(sens[:, sl["linvel"]], axis=1) * self.plant.total_mass, tt)
        sm.update("angular_momentum_max", np.linalg.norm(sens[:, sl["angmom"]], axis=1), tt)
        sm.update("com_drift_max", np.linalg.norm(sens[:, sl["com"]] - self.com0, axis=1), tt)
        sm.update("tilt_max", np.abs(tilt_of(sens[:, sl["body_quat"][0]])), tt)
        yaw = unwrap_near(yaw_of(sens[:, sl["body_quat"][0]]), self.last_yaw)
        self.last_yaw = float(yaw[-1])
        sm.update("base_attitude_max", yaw, tt)
        sm.update("base_attitude_min_neg", -yaw, tt)  # the minimum, as the maximum of its negative
        if self.ranges is not None:
            th = pre[:, 1 + self.plant.joint_qpos]  # full physics state: time, qpos, ...
            sm.update("joint_limit_intrusion_max",
                      np.max(np.maximum(self.ranges[:, 0] - th, th - self.ranges[:, 1]), axis=1), tt)
        nq = self.plant.model.nq
        sm.update_each("joint_rate_max", np.abs(pre[:, 1 + nq + self.plant.joint_dof]), tt)
        sm.update_each("joint_torque_max", np.abs(sens[:, sl["torque"]]), tt)
        if self.clearance is not None:
            self.clearance.add(sens, pre, ks)
        sel = (ks % self.every == 0) | (ks == self.nsteps)
        self.pre.append(pre[sel])
        self.sens.append(sens[sel])
        self.k.append(ks[sel])


def executed_start(joints, base_attitude: float, joints_offset_deg=None,
                   base_attitude_offset_deg: float | None = None) -> tuple[np.ndarray, float]:
    """(theta rad, psi rad) of the executed start: the task's start plus the offsets, deg (None:
    none). The plan keeps the task's start; ``rsplan sweep`` and ``[sim] start_*_offset_deg``
    move only what is executed."""
    theta, psi = np.array(joints, float), float(base_attitude)
    if joints_offset_deg is not None:
        theta = theta + np.radians(np.asarray(joints_offset_deg, float))
    if base_attitude_offset_deg is not None:
        psi += math.radians(float(base_attitude_offset_deg))
    return theta, psi


def start_state(plant: Plant, d, theta, psi: float) -> tuple[np.ndarray, np.ndarray]:
    """(full physics state, system CoM) of the start at joints ``theta`` and base attitude ``psi``:
    zero velocity (zero momentum), the system's centre of mass at the origin. One implementation
    for ``rsplan run`` and every sample of ``rsplan sweep``."""
    import mujoco

    m = plant.model
    mujoco.mj_resetData(m, d)
    d.qpos[:] = initial_qpos(plant, d, theta, psi)
    d.qvel[:] = 0.0
    d.time = 0.0
    mujoco.mj_forward(m, d)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(m, full))
    mujoco.mj_getState(m, d, state, full)
    return state, np.array(d.sensordata[plant.sensors["com"]])


def perturbed_plant(plant: Plant, changes) -> Plant:
    """``plant`` with a copy of its compiled model changed by ``changes``, (label, values) pairs
    (rsplan.tasks.planar.SimSpec.perturb; a sweep sample's draws): ``mass_rel.<body>`` m (1 + x),
    ``mass_kg`` m + x, ``inertia_rel`` / ``inertia_kgm2`` each principal moment, ``centroid_m`` x
    and y (and z, for a spatial chain) of the centroid, applied in the given order, then ``payload_kg`` merged into the
    end-effector's body as a point mass, then ``mj_setConst``. Edited compiled, not through MJCF,
    because MjSpec.to_xml keeps 6 significant digits. SimError for an unknown body or a mass or
    moment made <= 0."""
    import copy

    import mujoco

    m, payload = copy.copy(plant.model), 0.0
    for label, x in changes:
        key, _, body = label.partition(".")
        if key == "payload_kg":
            payload = float(x[0])
            continue
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body) if body else -1
        if bid <= 0:
            raise SimError(f"{plant.path}: sim.perturb.{label}: no body named {body!r} in the model")
        if key == "mass_rel":
            m.body_mass[bid] *= 1.0 + x[0]
        elif key == "mass_kg":
            m.body_mass[bid] += x[0]
        elif key == "inertia_rel":
            m.body_inertia[bid] *= 1.0 + x[0]
        elif key == "inertia_kgm2":
            m.body_inertia[bid] += x[0]
        elif key == "centroid_m":
            m.body_ipos[bid, :len(x)] += x  # x, y (a planar chain) or x, y, z (a spatial one)
        if not (m.body_mass[bid] > 0 and np.all(m.body_inertia[bid] > 0)):
            raise SimError(f"{plant.path}: sim.perturb.{label}: makes the mass or a principal moment of {body!r} <= 0")
    if payload > 0:
        _merge_point_mass(m, int(m.site_bodyid[plant.site]), np.array(m.site_pos[plant.site]), payload)
    mujoco.mj_setConst(m, mujoco.MjData(m))
    return dataclasses.replace(plant, model=m, total_mass=float(m.body_subtreemass[plant.base_body]))


def _merge_point_mass(m, b: int, pos: np.ndarray, mass: float):
    """Body ``b``'s inertial with a point ``mass`` at ``pos`` (body frame) added to it."""
    import mujoco

    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, m.body_iquat[b])
    R = R.reshape(3, 3)
    m0, c0 = float(m.body_mass[b]), np.array(m.body_ipos[b])
    total = m0 + mass
    c = (m0 * c0 + mass * pos) / total

    def shift(mk, r):  # parallel-axis term of a mass mk at r from the new centroid
        return mk * (float(r @ r) * np.eye(3) - np.outer(r, r))

    inertia = R @ np.diag(m.body_inertia[b]) @ R.T + shift(m0, c0 - c) + shift(mass, pos - c)
    w, V = np.linalg.eigh(0.5 * (inertia + inertia.T))
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, V.reshape(-1))
    m.body_mass[b], m.body_ipos[b], m.body_inertia[b], m.body_iquat[b] = total, c, w, q


class _Work:
    """Where a run's work beside the rollout goes: a sim.physics.beside.Lane, or (None) done at once."""

    def __init__(self, lane=None):
        self.lane, self.tickets = lane, []

    def submit(self, fn):
        """``fn`` given to the lane (None: run here); its ticket, or None."""
        if self.lane is None:
            fn()
            return None
        ticket = self.lane.submit(fn)
        self.tickets.append(ticket)
        return ticket

    def wait(self):
        """Every piece of work given so far done (what one raised, raised here)."""
        for t in self.tickets:
            t.result()
        self.tickets.clear()

    def drain(self):
        """Every piece of work given so far done, whatever it did (a run that stops for another reason)."""
        for t in self.tickets:
            t.wait()
        self.tickets.clear()


class _Outputs:
    """The rollout's output arrays, reused: a set is written again once the measuring of the chunk
    it held is done, and a new set is made while every set is still being measured (the lane runs
    its work in order, so a chunk's measuring can wait behind the plan's checks), up to
    :data:`MAX_OUTPUT_SETS` sets, then the oldest one is waited for."""

    def __init__(self, nstate: int, nsensor: int):
        self.nstate, self.nsensor, self.sets = nstate, nsensor, []  # [{length: (out, sens)}, ticket, chunk]

    def take(self, n: int) -> list:
        free = next((x for x in self.sets if x[1] is None or x[1].done.is_set()), None)
        if free is None and len(self.sets) < MAX_OUTPUT_SETS:
            free = [{}, None, -1]
            self.sets.append(free)
        elif free is None:
            free = min(self.sets, key=lambda x: x[2])
            free[1].wait()
        if n not in free[0]:
            free[0][n] = (np.empty((1, n, self.nstate)), np.empty((1, n, self.nsensor)))
        return free


MAX_OUTPUT_SETS = 8  # of the rollout's outputs a run keeps while their chunks are measured


def _step(plant: Plant, d, state, controls, bits: int, st: _Settings, samples: _Samples, chunk: int, progress,
          messages: list[str], work: _Work, rows_ready=None):
    """Step the whole run with mujoco.rollout in chunks (each from the exact state the last one
    ended in); return the final state. A MuJoCo warning (collected in ``messages``) or a
    non-finite state raises DivergenceError with the step where it happened. Each chunk's
    measuring goes to ``work`` (beside the next chunks, with a lane); ``rows_ready``: the control
    rows computed so far and a function that waits for the rest (sim.physics.control.control_table_in_parts),
    called before the first chunk that needs them, and at the end in any case."""
    import mujoco.rollout

    m, s, nsteps = plant.model, 0, st.nsteps
    outputs, turn = _Outputs(len(state), m.nsensordata), 0
    while s < nsteps:
        e = min(nsteps, s + chunk)
        if rows_ready is not None and e > rows_ready[0]:
            rows_ready[1]()
            rows_ready = None
        ctrl_c = controls[s:e]
        _clear_warnings(d)
        messages.clear()
        slot = outputs.take(e - s)
        out, sens = slot[0][e - s]
        mujoco.rollout.rollout(m, d, state, ctrl_c[None], control_spec=int(bits), nstep=e - s, state=out,
                               sensordata=sens)
        out, sens = out[0], sens[0]
        if _warning_count(d) or messages or not (np.all(np.isfinite(out)) and np.all(np.isfinite(sens))):
            work.drain()  # the measuring of the chunks before: no longer of use, and not to be reported
            k, why = _locate(plant, d, state, ctrl_c, int(bits), s, st.dt, messages)
            raise DivergenceError(
                f"{st.path}: the simulation diverged at t = {k * st.dt:.4f} s (step {k + 1} of {nsteps}): "
                f"{why}; check [sim] timestep_s ({st.dt:g} s), integrator ({st.integrator}), kp ({st.kp:g}) "
                f"and kd ({st.kd:g})", k * st.dt, why)
        # sensordata row i belongs to the state before step s + i (MuJoCo evaluates the
        # sensors in mj_forward, before integrating).
        slot[1:] = [work.submit(_measuring(samples, sens, state, out, s, e)), turn]
        state = out[-1].copy()
        s, turn = e, turn + 1
        if progress is not None:
            progress(s / nsteps, s * st.dt)
    if rows_ready is not None:  # every row was the first segment's: the rest is the feedforward's
        rows_ready[1]()
    work.wait()
    return state


def _measuring(samples: _Samples, sens, state, out, s: int, e: int):
    """The measuring of one chunk, as a function of nothing (to run beside the next chunk)."""
    return lambda: samples.add(sens, np.vstack([state[None, :], out[:-1]]), np.arange(s, e))


def _final(plant: Plant, d, state, last_ctrl, disturbance: float, st: _Settings, samples: _Samples, messages):
    """The final state with its sensors (the sample after the last step)."""
    import mujoco

    mujoco.mj_setState(plant.model, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    d.ctrl[:] = last_ctrl
    if disturbance:
        d.xfrc_applied[plant.base_body, 5] = float(disturbance)
    mujoco.mj_forward(plant.model, d)
    if _warning_count(d) or not np.all(np.isfinite(d.sensordata)):
        raise DivergenceError(f"{st.path}: the simulation diverged at t = {st.nsteps * st.dt:.4f} s: "
                              f"{_explain(plant, messages, d)}", st.nsteps * st.dt, "final state")
    samples.add(np.array(d.sensordata)[None, :], state[None, :], np.array([st.nsteps]))


def step_extremes(plant: Plant, com0, states, sens, dt: float, psi_start: float) -> dict:
    """The extremes over every physics step that a run keeps (:class:`_Samples`), of a run held
    whole: ``states`` and ``sens`` (nsteps + 1, .), the full physics state and the sensors before
    each step and at the end (rsplan sweep's batches)."""
    ks = np.arange(len(states))
    samples = _Samples(plant, com0, len(states), len(states) - 1, dt, psi_start)
    samples.add(np.asarray(sens), np.asarray(states), ks)
    return dict(samples.step_max.best)


def plan_reference(traj, t) -> tuple:
    """(theta, theta_dot, psi0, ee pose) the plan holds at the sample times ``t`` (clamped to it)."""
    tref = np.minimum(t, float(traj.duration_s))
    return (*traj.evaluate(tref), traj.desired_pose(tref))


def sampled_result(plan, plant: Plant, pre, sens, t, *, reference=None, **run) -> SimResult:
    """A SimResult of the kept samples ``pre`` (full physics states) and ``sens`` at times ``t``,
    with the plan's reference at the same times (``reference``: :func:`plan_reference`'s, when
    computed already); ``run``: the SimResult fields of the run itself (integrator, timestep_s,
    steps, model_path, record_every, step_max, ...)."""
    m, task, traj, sl = plant.model, plan.task, plan.trajectory, plant.sensors
    qpos, qvel = pre[:, 1:1 + m.nq], pre[:, 1 + m.nq:1 + m.nq + m.nv]
    theta_ref, theta_dot_ref, psi0_pred, ee_ref = plan_reference(traj, t) if reference is None else reference
    com, base_q, site = sens[:, sl["com"]], sens[:, sl["body_quat"][0]], sens[:, sl["ee_pos"]]
    ee = np.column_stack([site[:, :2] - com[:, :2], unwrap_near(yaw_of(sens[:, sl["ee_quat"]]), float(ee_ref[0, 2]))])
    return SimResult(
        t=t, base_attitude=unwrap_near(yaw_of(base_q), float(task.start_base_attitude)), base_tilt=tilt_of(base_q),
        linear_momentum=sens[:, sl["linvel"]] * plant.total_mass, angular_momentum=sens[:, sl["angmom"]].copy(),
        com=com.copy(), theta=qpos[:, plant.joint_qpos].copy(), theta_dot=qvel[:, plant.joint_dof].copy(),
        theta_ref=theta_ref, theta_dot_ref=theta_dot_ref, torque=sens[:, sl["torque"]].copy(), ee_pose=ee,
        ee_ref=ee_ref, psi0_pred=psi0_pred,
        body_pos=np.stack([sens[:, s_] for s_ in sl["body_pos"]], axis=1),
        body_quat=np.stack([sens[:, s_] for s_ in sl["body_quat"]], axis=1),
        site_pos=site.copy(), body_names=plant.chain.body_names, wall_s=0.0, **run)


def kept_steps(every: int, nsteps: int) -> np.ndarray:
    """The steps whose state a run keeps (:class:`_Samples`): every ``every``-th and the last."""
    return np.append(np.arange(0, nsteps, every), nsteps)


def _result(plan, plant: Plant, st: _Settings, samples: _Samples, table, timings, reference=None) -> SimResult:
    """The SimResult of the kept samples (:func:`sampled_result`) and the run's own fields."""
    k = np.concatenate(samples.k)
    pre, sens, t = np.concatenate(samples.pre), np.concatenate(samples.sens), k * st.dt
    extra = {} if samples.clearance is None else {"clearance": samples.clearance.result(plant.model, t, sens)}
    if reference is not None:  # computed beside the rollout for kept_steps: those it kept, or computed here
        reference = reference.result() if np.array_equal(k, kept_steps(st.every, st.nsteps)) else None
    return sampled_result(
        plan, plant, pre, sens, t, reference=reference, integrator=st.integrator, timestep_s=st.dt,
        steps=st.nsteps, model_path=str(st.path), record_every=st.every, step_max=dict(samples.step_max.best),
        timings_s=timings, **extra,
        controller={"kind": CONTROLLER, "kp_per_s2": float(st.kp), "kd_per_s": float(st.kd),
                    "Kp_nm_per_rad": [float(x) for x in table.Kp], "Kd_nms_per_rad": [float(x) for x in table.Kd],
                    "feedforward_grid_s": float(np.diff(table.grid).max()),
                    **({"joint_passive": passive} if (passive := joint_passive(plant)) else {})})


def simulate(plan, *, model_path: str | Path | None = None, integrator: str | None = None,
             timestep_s: float | None = None, kp: float | None = None, kd: float | None = None,
             sample_interval_s: float = DEFAULT_SAMPLE_INTERVAL_S, chunk_steps: int | None = None,
             progress=None, base_disturbance_nm: float = 0.0, lane=None, on_stepping=None) -> SimResult:
    """Run ``plan`` in MuJoCo with a free-floating base and measure it.

    Args:
      plan: a realizable plan (``plan.trajectory`` set).
      model_path: MJCF to execute; default ``[sim] model`` of the task, else the planning model.
      integrator, timestep_s, kp, kd: default to the task's ``[sim]`` settings.
      sample_interval_s: spacing of the recorded samples (rounded to whole steps).
      chunk_steps: physics steps per rollout chunk (default: PROGRESS_CHUNKS chunks of whole
        recording intervals, of at most MAX_CHUNK_STEPS steps unless one interval is more).
      progress: called as ``progress(0.0, 0.0)`` when the simulation starts (the zero of its
        ``wall_s``) and as ``progress(fraction_done, t_sim_s)`` after each chunk.
      base_disturbance_nm: test hook, an external torque about z on the base (see module doc).
      lane: a sim.physics.beside.Lane, open: the control table's later segments and the measuring of
        each chunk run on it, beside the rollout (None: all in this thread). The result is the same.
      on_stepping: called with no argument just before the first rollout chunk, once the
        simulation's own work is on the lane (a run adds its own then).
    Raises:
      SimError: invalid settings or model, or (DivergenceError) a diverging simulation.
      ModelError: a model that is missing, broken or not a planar free-floating chain.
    """
    wall0 = time.perf_counter()
    if plan.trajectory is None:
        raise SimError(f"{plan.task.name}: the plan has no trajectory ({plan.reason}); nothing to simulate")
    st = _settings(plan, model_path, integrator, timestep_s, kp, kd, sample_interval_s)
    if progress is not None:
        progress(0.0, 0.0)
    with captured_warnings() as messages:
        return _simulate(plan, st, chunk_steps, progress, base_disturbance_nm, messages, wall0, on_stepping, lane)


def _plants(plan, st: _Settings) -> tuple[Plant, Plant]:
    """(executed plant, controller's plant): ``[sim] model`` (or the planning model) with
    ``[sim.perturb]`` applied, and contacts and sensors for the plan's geom pairs
    (``plan.collision``, sim.physics.clearance), and ``[sim] controller_model`` (default: the
    executed plant)."""
    spec = plan.task.sim

    def build(path, collision=None):
        return build_plant(path, plan.kin.chain, integrator=st.integrator, timestep_s=st.dt, robot=plan.task.robot,
                           collision=collision)

    plant = build(st.path, getattr(plan, "collision", None))
    if spec.perturb:
        plant = perturbed_plant(plant, spec.perturb)
    return plant, plant if spec.controller_model is None else build(spec.controller_model)


def _simulate(plan, st: _Settings, chunk_steps, progress, base_disturbance_nm, messages, wall0,
              on_stepping=None, lane=None) -> SimResult:
    """:func:`simulate` once its settings are checked, with MuJoCo's warnings in ``messages``."""
    import mujoco

    plant, ctrl_plant = _plants(plan, st)
    d = mujoco.MjData(plant.model)
    timings = {"build": time.perf_counter() - wall0}

    t1 = time.perf_counter()
    # With a lane, "control" times the first segment's rows; the rest are computed beside the
    # rollout, on the controller's plant (set_gains below writes only the actuators' gains, which
    # its free-base dynamics do not read).
    work, rows_ready = _Work(lane), None
    if lane is not None and not base_disturbance_nm:
        table, rows, rest = control_table_in_parts(ctrl_plant, plan.trajectory, st.dt, st.nsteps, st.kp, st.kd)
        if rest is not None:
            ticket = lane.submit(rest)
            rows_ready = (rows, ticket.result)
    else:
        table = control_table(ctrl_plant, plan.trajectory, st.dt, st.nsteps, st.kp, st.kd)
    set_gains(plant, table.Kp, table.Kd)
    controls, bits = table.ctrl, mujoco.mjtState.mjSTATE_CTRL
    if base_disturbance_nm:
        bits |= mujoco.mjtState.mjSTATE_XFRC_APPLIED
        xfrc = np.zeros((st.nsteps, plant.model.nbody * 6))
        xfrc[:, plant.base_body * 6 + 5] = float(base_disturbance_nm)
        controls = np.hstack([controls, xfrc])
    timings["control"] = time.perf_counter() - t1

    t2 = time.perf_counter()
    sim = plan.task.sim
    state, com0 = start_state(plant, d, *executed_start(plan.task.start_joints, plan.task.start_base_attitude,
                                                          sim.start_joints_offset_deg, sim.start_base_attitude_offset_deg))
    chunk = (int(chunk_steps) if chunk_steps else  # whole recording intervals, one at least
             st.every * max(1, min(math.ceil(st.nsteps / PROGRESS_CHUNKS), MAX_CHUNK_STEPS) // st.every))
    if chunk < 1:
        raise SimError(f"chunk_steps must be positive, got {chunk_steps}")
    samples = _Samples(plant, com0, st.every, st.nsteps, st.dt, float(plan.task.start_base_attitude))
    messages.clear()
    reference = None
    if lane is not None:  # the plan at the times the run keeps: known before a step is taken
        reference = lane.submit(lambda: plan_reference(plan.trajectory, kept_steps(st.every, st.nsteps) * st.dt))
    if on_stepping is not None:
        on_stepping()
    state = _step(plant, d, state, controls, bits, st, samples, chunk, progress, messages, work, rows_ready)
    _final(plant, d, state, table.ctrl[-1], base_disturbance_nm, st, samples, messages)
    timings["step"] = time.perf_counter() - t2

    t3 = time.perf_counter()
    result = _result(plan, plant, st, samples, table, timings, reference)
    if ctrl_plant is not plant:
        result.controller["model"] = str(ctrl_plant.path)
    timings["measure"] = time.perf_counter() - t3
    return dataclasses.replace(result, wall_s=time.perf_counter() - wall0, timings_s=dict(timings))
