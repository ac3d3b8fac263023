"""The executed plant: the MJCF as physical truth, plus the sim's joint actuators and sensors.

The MJCF file is never edited. :func:`build_plant` loads it with ``mujoco.MjSpec`` and adds,
programmatically:

- one actuator per hinge of the chain, with a joint transmission: force = ctrl - Kp q - Kd q_dot
  (gain 1, affine bias; the gains are written by :mod:`sim.physics.control`). A hinge actuator applies
  equal and opposite torques to the two bodies the hinge joins: an internal torque, so the
  system's momentum (Eq. 50-51) is untouched by it;
- sensors, all evaluated by MuJoCo: the centre of mass, linear velocity and angular momentum
  (about the centre of mass) of the base's subtree, which is the whole system (Eq. 50-51); the
  pose of every body of the chain and of the end-effector site; the actuator forces.

The integrator and timestep come from the task (``[sim]``). MuJoCo's automatic reset on bad
accelerations is switched off, so that a divergence stays visible instead of being hidden by a
silent reset to the initial state.

With a plan's collision set (``collision``, rsplan.model.collision.CollisionSet), contacts are
turned on for exactly its geom pairs and each pair gets a distance and a contact sensor
(sim.physics.clearance.arm_contacts); without one (or with none declared) contacts are off.

Refused, with a :class:`~sim.errors.SimError` that says why: a model whose chain's joints are not
the plan's; and (rsplan.model.checks, with a ModelError, as the planner does) anything that can push
the base from outside, which would make the check of momentum conservation meaningless. Any
actuators the file defines are removed: the joints are driven by the sim's own actuators only.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rsplan.core import rotation
from rsplan.model.checks import check_free_floating
from rsplan.core.mjwarnings import captured_warnings
from rsplan.planar.chain import Chain, chain_from_mjmodel
from rsplan.model.robot import RobotSpec, load_robot, robot_spec
from rsplan.tasks.planar import INTEGRATORS, sim_setting_problems

from sim.errors import SimError
from sim.physics.clearance import PREFIX, ClearanceSensors, active, arm_contacts, clearance_sensors, contacts_off

# Integrator names of the task file (rsplan.tasks.planar.INTEGRATORS) -> mjtIntegrator member names.
INTEGRATOR_CODES = {"RK4": "mjINT_RK4", "implicitfast": "mjINT_IMPLICITFAST",
                    "implicit": "mjINT_IMPLICIT", "Euler": "mjINT_EULER"}
assert tuple(INTEGRATOR_CODES) == INTEGRATORS



@dataclass(frozen=True)
class Plant:
    """A compiled model ready to execute a plan, with the addresses the sim reads.

    Attributes:
      model: the compiled MjModel (MJCF + the sim's actuators and sensors). Its actuator gains
        are set by :func:`sim.physics.control.set_gains`.
      path: the MJCF file executed.
      chain: the chain read from the (unmodified) MJCF.
      base_body: body id of ``base``; bodies: (n+1,) body ids of the chain, base first.
      site: site id of ``end_effector``.
      joint_qpos, joint_dof: (n,) qpos and dof addresses of the chain's hinges.
      base_dof: dof addresses of the base joints (6 for a free joint, 3 for a planar base).
      base_qpos: qpos addresses of the base joints.
      actuators: (n,) actuator ids of the sim's joint actuators, in joint order.
      sensors: name -> slice into ``sensordata``: "com", "linvel", "angmom", "ee_pos", "ee_quat",
        "torque", "body_pos", "body_quat" (the last two hold n+1 frames each, base first).
      total_mass: kg.
      clearance: the pairs' sensors (sim.physics.clearance.ClearanceSensors) when contacts are armed
        for a plan's collision set, else None.
    """

    model: object
    path: Path
    chain: Chain
    base_body: int
    bodies: np.ndarray
    site: int
    joint_qpos: np.ndarray
    joint_dof: np.ndarray
    base_dof: np.ndarray
    base_qpos: np.ndarray
    actuators: np.ndarray
    sensors: dict
    total_mass: float
    clearance: ClearanceSensors | None = None

    @property
    def n(self) -> int:
        return len(self.joint_qpos)


def _base_dofs(model, base: int) -> tuple[list[int], list[int]]:
    """(qpos addresses, dof addresses) of the base body's joints."""
    joints = range(model.body_jntadr[base], model.body_jntadr[base] + model.body_jntnum[base])
    qpos = [q for j in joints for q in range(model.jnt_qposadr[j], model.jnt_qposadr[j] + _nq(model, j))]
    dofs = [d for j in joints for d in range(model.jnt_dofadr[j], model.jnt_dofadr[j] + _ndof(model, j))]
    return qpos, dofs


def _add_actuators_and_sensors(spec, chain: Chain):
    """The sim's joint actuators (force = ctrl - Kp q - Kd q_dot, gains set later) and sensors."""
    import mujoco

    for act in list(spec.actuators):
        spec.delete(act)
    for jname in chain.joint_names:
        a = spec.add_actuator(name=f"{PREFIX}{jname}", target=jname, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        a.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        a.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
    S, O = mujoco.mjtSensor, mujoco.mjtObj
    base, site = chain.body_names[0], chain.site_name
    sensors = [("com", S.mjSENS_SUBTREECOM, O.mjOBJ_BODY, base),
               ("linvel", S.mjSENS_SUBTREELINVEL, O.mjOBJ_BODY, base),
               ("angmom", S.mjSENS_SUBTREEANGMOM, O.mjOBJ_BODY, base),
               ("ee_pos", S.mjSENS_FRAMEPOS, O.mjOBJ_SITE, site),
               ("ee_quat", S.mjSENS_FRAMEQUAT, O.mjOBJ_SITE, site)]
    for bname in chain.body_names:
        sensors.append((f"pos_{bname}", S.mjSENS_FRAMEPOS, O.mjOBJ_XBODY, bname))
        sensors.append((f"quat_{bname}", S.mjSENS_FRAMEQUAT, O.mjOBJ_XBODY, bname))
    for jname in chain.joint_names:
        sensors.append((f"tau_{jname}", S.mjSENS_ACTUATORFRC, O.mjOBJ_ACTUATOR, f"{PREFIX}{jname}"))
    for name, stype, otype, obj in sensors:
        spec.add_sensor(name=f"{PREFIX}{name}", type=stype, objtype=otype, objname=obj)


def _sensor_slices(model, chain: Chain) -> dict:
    def one(name) -> slice:
        sen = model.sensor(f"{PREFIX}{name}")
        return slice(int(sen.adr[0]), int(sen.adr[0] + sen.dim[0]))

    sl = {key: one(key) for key in ("com", "linvel", "angmom", "ee_pos", "ee_quat")}
    sl["body_pos"] = [one(f"pos_{b}") for b in chain.body_names]
    sl["body_quat"] = [one(f"quat_{b}") for b in chain.body_names]
    taus = [one(f"tau_{j}") for j in chain.joint_names]
    sl["torque"] = slice(taus[0].start, taus[-1].stop)  # added one after another, so contiguous
    return sl


def build_plant(path: str | Path, plan_chain: Chain, *, integrator: str, timestep_s: float,
                robot: RobotSpec | None = None, collision=None) -> Plant:
    """Compile ``path`` for execution of a plan made on ``plan_chain``; ``collision``: the plan's
    CollisionSet, whose pairs get contacts and sensors (None, empty or off: none).

    Raises:
      ModelError: the file is missing, does not compile or is not a planar free-floating chain.
      SimError: its joints are not the plan's, something external acts on the base, or the
        settings are invalid.
    """
    import mujoco

    path = Path(path)
    for key, msg in sim_setting_problems(integrator=integrator, timestep_s=timestep_s):
        raise SimError(f"{key}: {msg}")

    raw = load_robot(path, robot)  # MJCF or URDF with the task's names: ModelError with one line
    chain = chain_from_mjmodel(raw.model, raw.base, raw.site)  # ModelError when not a planar chain
    if chain.joint_names != plan_chain.joint_names:
        raise SimError(f"{path}: its joints [{', '.join(chain.joint_names)}] do not match the plan's "
                       f"[{', '.join(plan_chain.joint_names)}]")
    check_free_floating(raw.model, path, raw.base)

    try:
        with captured_warnings():
            spec = robot_spec(path, robot)[0]  # the same conversions, before the sim's additions
            spec.option.integrator = getattr(mujoco.mjtIntegrator, INTEGRATOR_CODES[integrator])
            spec.option.timestep = float(timestep_s)
            spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
            _add_actuators_and_sensors(spec, chain)
            armed = arm_contacts(spec, collision, path) if active(collision) else contacts_off(spec)
            model = spec.compile()
    except SimError:
        raise
    except Exception as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise SimError(f"{path}: cannot add the sim's actuators and sensors: {first}") from None

    jids = [model.joint(j).id for j in chain.joint_names]
    base = model.body(chain.body_names[0]).id
    base_qpos, base_dof = _base_dofs(model, base)
    return Plant(
        model=model, path=path, chain=chain, base_body=base,
        bodies=np.array([model.body(b).id for b in chain.body_names]),
        site=model.site(chain.site_name).id,
        joint_qpos=np.array([model.jnt_qposadr[j] for j in jids]),
        joint_dof=np.array([model.jnt_dofadr[j] for j in jids]),
        base_dof=np.array(base_dof), base_qpos=np.array(base_qpos),
        actuators=np.array([model.actuator(f"{PREFIX}{j}").id for j in chain.joint_names]),
        sensors=_sensor_slices(model, chain), total_mass=float(model.body_subtreemass[base]),
        clearance=None if armed is None else clearance_sensors(model, armed),
    )


def _nq(model, j) -> int:
    return {0: 7, 1: 4, 2: 1, 3: 1}[int(model.jnt_type[j])]


def _ndof(model, j) -> int:
    return {0: 6, 1: 3, 2: 1, 3: 1}[int(model.jnt_type[j])]


def initial_qpos(plant: Plant, data, theta0, psi0: float) -> np.ndarray:
    """qpos of the start state: joints ``theta0``, base attitude ``psi0``, system CoM at the origin.

    The base is placed, not the CoM: its position is shifted by minus the CoM that MuJoCo
    computes for the configuration (mj_kinematics, mj_comPos).
    """
    import mujoco

    m = plant.model
    q = np.array(m.qpos0, dtype=float)
    q[plant.joint_qpos] = theta0
    bq = plant.base_qpos
    if plant.chain.base_kind == "free":
        q[bq[0:3]] = 0.0
        q[bq[3:7]] = rotation.from_yaw(psi0)
    else:  # slide x, slide y, hinge z; Psi0 is the base frame's yaw
        q[bq[0:2]] = 0.0
        q[bq[2]] = psi0 - plant.chain.base_frame_offset
    data.qpos[:] = q
    data.qvel[:] = 0.0
    mujoco.mj_kinematics(m, data)
    mujoco.mj_comPos(m, data)
    com = np.array(data.subtree_com[plant.base_body])
    if plant.chain.base_kind == "free":
        q[bq[0:3]] -= com
    else:
        q[bq[0:2]] -= com[:2]
    return q


# What sim.physics.spatial builds a spatial plant with (the same actuators, sensors and base dofs).
add_actuators_and_sensors = _add_actuators_and_sensors
base_dofs = _base_dofs
sensor_slices = _sensor_slices
