"""MuJoCo executes a spatial plan (rsplan.spatial.path) with the base left free.

The same plant and controller as a planar run (sim.physics.plant, sim.physics.control): the MJCF compiled with
the sim's unlimited hinge actuators and sensors in place of the file's own actuators, joint
torques only (feedforward of the free-base reduced dynamics on the plan, plus PD inside the
actuators), nothing applied to the base, stepped by ``mujoco.rollout``. The free-base dynamics
do not depend on how the base is turned, so the controller's reference base attitude stays the
identity (sim.physics.control) while the base turns in three axes.

What is measured, at every physics step: the base attitude as MuJoCo's quaternion (the free
joint's qpos), its rotation angle from the start attitude, and the angle of the rotation between
it and the plan's predicted attitude at the same time (measured minus predicted, the spatial
counterpart of the planar Psi0 difference); at every sample: the system's linear and angular
momentum (subtree sensors at the base) and the end-effector position against the plan's.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rsplan.core import rotation
from rsplan.core.mjwarnings import captured_warnings
from rsplan.model.robot import robot_spec
from rsplan.spatial.chain import SpatialChain
from rsplan.spatial.path import SpatialTrajectory, rotation_angle_deg, segment_of
from rsplan.tasks.planar import sim_setting_problems

from sim.physics.control import control_table, joint_passive, set_gains
from sim.errors import SimError
from sim.physics.clearance import ClearanceRun, ClearanceTracker, active, arm_contacts, clearance_sensors, contacts_off
from sim.physics.plant import INTEGRATOR_CODES, PREFIX, Plant, add_actuators_and_sensors, base_dofs, sensor_slices

SAMPLE_INTERVAL_S = 0.01


@dataclass(frozen=True)
class _PlantChain:
    """What sim.physics.plant and sim.physics.control read of a chain, for a spatial one."""

    joint_names: tuple
    body_names: tuple
    site_name: str
    base_kind: str = "free"

    @property
    def n(self) -> int:
        return len(self.joint_names)


def build_spatial_plant(path, chain: SpatialChain, *, integrator: str = "RK4", timestep_s: float = 1e-3,
                        robot=None, collision=None) -> Plant:
    """Compile the spatial model ``path`` (MJCF or URDF, with the task's ``[robot]`` names and
    locked joints: ``robot``, a rsplan.model.robot.RobotSpec) for executing a plan made on
    ``chain`` (its base a free joint): the sim's actuators and sensors, the integrator and step;
    with ``collision`` (the plan's CollisionSet), contacts and sensors for its pairs
    (sim.physics.clearance.arm_contacts)."""
    import mujoco

    for key, msg in sim_setting_problems(integrator=integrator, timestep_s=timestep_s):
        raise SimError(f"{key}: {msg}")
    path = Path(path)
    pc = _PlantChain(tuple(chain.joint_names), tuple(chain.body_names), chain.site_name)
    try:  # a model without the plan's bodies, joints or site: one line (rsplan.planners.spatial checks it first)
        with captured_warnings():
            spec = robot_spec(path, robot)[0]  # read as the planner read it (rsplan.model.robot)
        spec.option.integrator = getattr(mujoco.mjtIntegrator, INTEGRATOR_CODES[integrator])
        spec.option.timestep = float(timestep_s)
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        add_actuators_and_sensors(spec, pc)
        armed = arm_contacts(spec, collision, path) if active(collision) else contacts_off(spec)
        model = spec.compile()
        base = model.body(pc.body_names[0]).id
    except SimError:
        raise
    except Exception as exc:
        raise SimError(f"{path}: not the plan's spatial chain ({' '.join(str(exc).split())})") from None
    base_qpos, base_dof = base_dofs(model, base)
    if len(base_dof) != 6:
        raise SimError(f"{path}: the base {pc.body_names[0]!r} has no free joint")
    jids = [model.joint(j).id for j in pc.joint_names]
    return Plant(model=model, path=path, chain=pc, base_body=base,
                 bodies=np.array([model.body(b).id for b in pc.body_names]), site=model.site(pc.site_name).id,
                 joint_qpos=np.array([model.jnt_qposadr[j] for j in jids]),
                 joint_dof=np.array([model.jnt_dofadr[j] for j in jids]),
                 base_dof=np.array(base_dof), base_qpos=np.array(base_qpos),
                 actuators=np.array([model.actuator(f"{PREFIX}{j}").id for j in pc.joint_names]),
                 sensors=sensor_slices(model, pc), total_mass=float(model.body_subtreemass[base]),
                 clearance=None if armed is None else clearance_sensors(model, armed))


def start_state(plant: Plant, d, theta, quat) -> np.ndarray:
    """The full physics state at joints ``theta``, base attitude ``quat``, zero velocity, the
    system's centre of mass at the origin (the inertial frame of the plan)."""
    import mujoco

    m = plant.model
    mujoco.mj_resetData(m, d)
    q = np.array(m.qpos0, dtype=float)
    q[plant.joint_qpos] = theta
    bq = plant.base_qpos
    q[bq[0:3]] = 0.0
    q[bq[3:7]] = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    q[bq[0:3]] -= np.array(d.subtree_com[plant.base_body])
    d.qpos[:] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(m, full))
    mujoco.mj_getState(m, d, state, full)
    return state


@dataclass(frozen=True)
class SpatialRun:
    """What MuJoCo measured. Angles deg; ``t_s`` (k,) the sample times.

    Attributes:
      rotation_deg_max: the base's peak rotation angle from its start attitude, over every step;
        predicted_rotation_deg_max: the plan's, over the same steps.
      diff_deg_max: the peak angle between the measured and the predicted base attitude.
      base_rpy_deg: {"min": [r, p, y], "max": [...]} the base's roll, pitch, yaw over every
        step (rsplan.core.rotation.rpy_deg).
      linear_momentum_max, angular_momentum_max: peak |P| (kg m/s) and |L| (kg m^2/s) at the samples.
      ee_position_error_m_max: peak |p_e - p_e planned| at the samples, m.
      final_rotation_deg: the base's rotation at the end; steps, timestep_s, wall_s.
    """

    rotation_deg_max: float
    predicted_rotation_deg_max: float
    diff_deg_max: float
    base_rpy_deg: dict
    linear_momentum_max: float
    angular_momentum_max: float
    ee_position_error_m_max: float
    final_rotation_deg: float
    steps: int
    timestep_s: float
    wall_s: float
    t_s: np.ndarray
    rotation_deg: np.ndarray
    # at the samples (every SAMPLE_INTERVAL_S): times (k,), the bodies' world poses (k, nb, 3) and
    # (k, nb, 4) wxyz, base first; the end-effector measured and planned (k, 3); the base's
    # rotation measured and predicted (k,), roll, pitch, yaw (k, 3) and measured - predicted (k,),
    # deg. For the recordings.
    sample_t: np.ndarray | None = None
    body_pos: np.ndarray | None = None
    body_quat: np.ndarray | None = None
    ee_pos: np.ndarray | None = None
    planned_ee: np.ndarray | None = None
    sample_rotation_deg: np.ndarray | None = None
    sample_predicted_deg: np.ndarray | None = None
    sample_rpy_deg: np.ndarray | None = None
    sample_diff_deg: np.ndarray | None = None
    passive: dict | None = None  # sim.physics.control.joint_passive of the executed plant
    joint_rate_max: np.ndarray | None = None  # (n,) each joint's peak |theta_dot| over every step, rad/s
    joint_torque_max: np.ndarray | None = None  # (n,) each joint's peak |actuator torque| over every step, N m
    final_quat: np.ndarray | None = None  # (4,) the base attitude after the last step, wxyz
    clearance: ClearanceRun | None = None  # the plan's pairs, every step (sim.physics.clearance); None: none declared

    def report(self) -> dict:
        return {"base_rotation_deg_max": self.rotation_deg_max,
                "predicted_base_rotation_deg_max": self.predicted_rotation_deg_max,
                "base_rotation_diff_from_predicted_deg_max": self.diff_deg_max,
                "base_attitude_rpy_deg": self.base_rpy_deg,
                "linear_momentum_max": self.linear_momentum_max, "angular_momentum_max": self.angular_momentum_max,
                "ee_position_error_m_max": self.ee_position_error_m_max,
                "final_base_rotation_deg": self.final_rotation_deg, "steps": self.steps,
                "timestep_s": self.timestep_s, "wall_s": self.wall_s}


PROGRESS_CHUNKS = 50  # pieces of a rollout that reports its progress


def executed_start(traj: SpatialTrajectory, joint_offsets_deg=None) -> tuple[np.ndarray, np.ndarray]:
    """(theta, base quaternion) an execution starts from: the plan's start, the joints moved by
    ``joint_offsets_deg`` (a sweep sample's draws, or ``[sim] start_joints_offset_deg``)."""
    theta = np.array(traj.theta[0], dtype=float)
    if joint_offsets_deg is not None:
        theta = theta + np.radians(np.asarray(joint_offsets_deg, dtype=float))
    return theta, np.array(traj.quat[0], dtype=float)


def execute(path, traj: SpatialTrajectory, *, integrator: str = "RK4", timestep_s: float = 1e-3,
            kp: float = 100.0, kd: float = 20.0, controller_path=None, changes=(),
            joint_offsets_deg=None, robot=None, progress=None, collision=None) -> SpatialRun:
    """Run ``traj`` in MuJoCo on the model at ``path`` and measure it (the module docstring).

    ``controller_path``: the MJCF the controller (feedforward, gains) is computed on (default:
    ``path``); ``changes``: edits of the executed model, sim.physics.execute.perturbed_plant's (label,
    values) pairs; ``joint_offsets_deg``: added to the executed start's joints. With all three,
    the execution is a sweep sample's (sim.campaign.spatial), bit for bit. ``robot``: the task's
    ``[robot]`` (rsplan.model.robot.RobotSpec) both models are read with. ``progress(fraction,
    t_sim_s)``: called as the simulation advances (it then runs in :data:`PROGRESS_CHUNKS` pieces,
    each continuing from the state the last ended in: the same steps, the same states).
    ``collision``: the plan's CollisionSet; its pairs get contacts and are measured at every step
    (``SpatialRun.clearance``); None, empty or off: the run as without it."""
    import time

    import mujoco
    import mujoco.rollout

    from sim.physics.execute import perturbed_plant

    t_wall = time.perf_counter()
    same = controller_path is None or Path(controller_path).resolve() == Path(path).resolve()
    ctl = build_spatial_plant(controller_path or path, traj.chain, integrator=integrator, timestep_s=timestep_s,
                              robot=robot, collision=collision if same else None)
    dt = float(timestep_s)
    nsteps = max(1, int(math.ceil(traj.duration_s / dt - 1e-9)))
    table = control_table(ctl, traj, dt, nsteps, kp, kd)
    plant = ctl if same else build_spatial_plant(path, traj.chain, integrator=integrator, timestep_s=timestep_s,
                                                 robot=robot, collision=collision)
    set_gains(plant, table.Kp, table.Kd)
    if changes:
        plant = perturbed_plant(plant, tuple(changes))
    m = plant.model
    d = mujoco.MjData(m)
    state0 = start_state(plant, d, *executed_start(traj, joint_offsets_deg))
    spec = int(mujoco.mjtState.mjSTATE_CTRL)
    if progress is None:
        out, sens = mujoco.rollout.rollout(m, d, state0[None], table.ctrl[None], control_spec=spec, nstep=nsteps)
        out, sens = out[0], sens[0]
    else:
        outs, senss, state, done = [], [], state0, 0
        for k in np.array_split(np.arange(nsteps), min(PROGRESS_CHUNKS, nsteps)):
            o, sd = mujoco.rollout.rollout(m, d, state[None], table.ctrl[None, k], control_spec=spec, nstep=len(k))
            outs.append(o[0])
            senss.append(sd[0])
            state, done = o[0, -1], done + len(k)
            progress(done / nsteps, done * dt)
        out, sens = np.concatenate(outs), np.concatenate(senss)
    states = np.vstack([state0[None], out])  # (nsteps + 1, nstate): the start, then after each step
    if not np.all(np.isfinite(states)):
        raise SimError("the simulation diverged (NaN or infinite state)")
    import dataclasses

    return dataclasses.replace(measure_run(plant, traj, states, sens, dt, t_wall, last_ctrl=table.ctrl[-1]),
                               passive=joint_passive(plant))


def _clearance(plant: Plant, states, sens, dt: float, keep, last_ctrl) -> ClearanceRun | None:
    """The pairs' extremes over every step and the final state (sensed here: the rollout senses
    the state before each step), and their distances at the samples ``keep``; None without pairs."""
    import mujoco

    if plant.clearance is None:
        return None
    nsteps = len(states) - 1
    tracker = ClearanceTracker(plant.clearance, dt)
    tracker.add(sens, states[:-1], np.arange(nsteps))
    d = mujoco.MjData(plant.model)
    mujoco.mj_setState(plant.model, d, states[-1], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    if last_ctrl is not None:
        d.ctrl[:] = last_ctrl
    mujoco.mj_forward(plant.model, d)
    tracker.add(np.array(d.sensordata)[None], states[-1:], np.array([nsteps]))
    return tracker.result(plant.model, keep * dt, sens[keep])


def measure_run(plant: Plant, traj: SpatialTrajectory, states, sens, dt: float, t_wall: float | None = None,
                *, last_ctrl=None) -> SpatialRun:
    """What a run of ``traj`` shows: ``states`` (nsteps + 1, nstate) MuJoCo's full physics states
    from the start, ``sens`` (nsteps, nsensordata) the sensors of the state before each step;
    ``t_wall`` the run's start (perf_counter) for its wall time, or None (0); ``last_ctrl``: the
    controls of the last step (the final state's contact forces, for a plant with pairs)."""
    import time

    nsteps = len(states) - 1
    t = np.arange(nsteps + 1) * dt
    bq = 1 + plant.base_qpos[3:7]  # FULLPHYSICS state: time, then qpos
    quat = states[:, bq]
    quat = quat / np.linalg.norm(quat, axis=1)[:, None]
    _, q_pred = traj.state(np.minimum(t, traj.duration_s))
    rot = rotation_angle_deg(quat, quat[0])
    diff = rotation_angle_deg(quat, q_pred)
    rpy = rotation.rpy_deg(quat)
    every = max(1, int(round(SAMPLE_INTERVAL_S / dt)))
    keep = np.arange(0, nsteps, every)  # sensors of the state before each kept step
    s = sens[keep]
    sl = plant.sensors
    lin = np.linalg.norm(s[:, sl["linvel"]], axis=1) * plant.total_mass
    ang = np.linalg.norm(s[:, sl["angmom"]], axis=1)
    planned = _planned_ee(traj, t[keep])
    ee_err = np.linalg.norm(s[:, sl["ee_pos"]] - planned, axis=1)
    body_pos = np.stack([s[:, x] for x in sl["body_pos"]], axis=1)
    body_quat = np.stack([s[:, x] for x in sl["body_quat"]], axis=1)
    pred_rot = rotation_angle_deg(q_pred, q_pred[0])
    nq = plant.model.nq
    rate_max = np.abs(states[:, 1 + nq + plant.joint_dof]).max(axis=0)  # FULLPHYSICS: time, qpos, qvel, ...
    torque_max = np.abs(sens[:, sl["torque"]]).max(axis=0)
    return SpatialRun(joint_rate_max=rate_max, joint_torque_max=torque_max, final_quat=quat[-1], sample_t=t[keep], body_pos=body_pos, body_quat=body_quat, ee_pos=s[:, sl["ee_pos"]],
                      planned_ee=planned, sample_rotation_deg=rot[keep], sample_predicted_deg=pred_rot[keep],
                      sample_rpy_deg=rpy[keep], sample_diff_deg=diff[keep],
                      rotation_deg_max=float(rot.max()),
                      predicted_rotation_deg_max=float(pred_rot.max()),
                      diff_deg_max=float(diff.max()),
                      base_rpy_deg={"min": rpy.min(axis=0).tolist(), "max": rpy.max(axis=0).tolist()},
                      linear_momentum_max=float(lin.max()), angular_momentum_max=float(ang.max()),
                      ee_position_error_m_max=float(ee_err.max()), final_rotation_deg=float(rot[-1]),
                      steps=nsteps, timestep_s=dt, wall_s=0.0 if t_wall is None else time.perf_counter() - t_wall,
                      t_s=t, rotation_deg=rot, clearance=_clearance(plant, states, sens, dt, keep, last_ctrl))


def _planned_ee(traj: SpatialTrajectory, t) -> np.ndarray:
    out = np.empty((len(t), 3))
    which = segment_of(traj.segments, t)
    for i, seg in enumerate(traj.segments):
        sel = which == i
        if np.any(sel):
            out[sel] = seg.pose(np.clip(t[sel], seg.t0, seg.t0 + seg.profile.duration_s))[0]
    return out


def measured_of(r, task=None) -> dict:
    """The report's ``measured`` block of a sim.physics.spatial.SpatialRun (``rsplan run`` and each
    sample of ``rsplan sweep``); with ``task`` whose goal has a base attitude, also the final base
    attitude and its angle from the goal's (``final_base_attitude_error_deg``)."""
    out = _measured(r)
    if r.clearance is not None:  # the plan's pairs (sim.physics.clearance.ClearanceRun.measured)
        out.update(r.clearance.measured())
    goal = getattr(task, "goal_base_quat", None)
    if goal is not None and r.final_quat is not None:
        out["final_base_attitude_rpy_deg"] = [float(x) for x in rotation.rpy_deg(r.final_quat)]
        out["final_base_attitude_error_deg"] = float(rotation_angle_deg(r.final_quat, goal))
    return out


def _measured(r) -> dict:
    return {"base_rotation_deg_max": r.rotation_deg_max, "final_base_rotation_deg": r.final_rotation_deg,
            "base_attitude_rpy_deg": r.base_rpy_deg, "base_rotation_diff_from_predicted_deg_max": r.diff_deg_max,
            "linear_momentum_max": r.linear_momentum_max, "angular_momentum_max": r.angular_momentum_max,
            "ee_position_error_m_max": r.ee_position_error_m_max,
            "joint_rate_deg_s_max": None if r.joint_rate_max is None else [float(x) for x in np.degrees(r.joint_rate_max)],
            "joint_torque_nm_max": None if r.joint_torque_max is None else [float(x) for x in r.joint_torque_max]}


def judge(p, measured: dict, clearance: ClearanceRun | None = None) -> list[str]:
    """The failures of a measured run (empty: pass): the base limits, measured = predicted, momentum,
    the end-effector's error (the task's [sim] tolerances); with ``clearance`` (the run's
    ``SpatialRun.clearance``), any contact and a clearance below the margin."""
    from rsplan.planners.spatial import limit_problems

    t, sim = p.task, p.task.sim
    out = limit_problems(t, measured)
    checks = [("base rotation measured - predicted", measured["base_rotation_diff_from_predicted_deg_max"],
               sim.rotation_tol_deg, "deg"),
              ("linear momentum", measured["linear_momentum_max"], sim.linear_momentum_tol, "kg m/s"),
              ("angular momentum", measured["angular_momentum_max"], sim.angular_momentum_tol, "kg m^2/s"),
              ("end-effector position error", measured["ee_position_error_m_max"], sim.ee_position_tol_m, "m")]
    out += [f"{what} {value:.3g} {unit} > {limit:g} {unit}" for what, value, limit, unit in checks if value > limit]
    err = measured.get("final_base_attitude_error_deg")
    if err is not None and err > math.degrees(t.goal_base_tol):
        out.append(f"final base attitude {err:.3g} deg from the goal's > base_attitude_tol_deg "
                   f"{math.degrees(t.goal_base_tol):g} deg")
    lim = getattr(p, "timing_limits", None)
    if lim is not None and measured.get("joint_rate_deg_s_max") is not None:  # the joints' limits, as a planar run's
        from sim.physics.verdict import joint_limit_checks

        out += [c.failure for c in joint_limit_checks(p.chain.joint_names, lim,
                                                      np.radians(measured["joint_rate_deg_s_max"]),
                                                      np.asarray(measured["joint_torque_nm_max"])) if c.failure]
    if clearance is not None:
        out += clearance.failures()
    return out
