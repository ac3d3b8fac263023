"""Spatial task files: a 6- or 7-joint arm on a base that turns about three axes.

A task file is spatial when its ``[goal]`` has ``position_m`` (the planar ``pose`` is x, y, Psi_e).
Keys (angles in degrees at the edge, as everywhere; radians and unit quaternions inside)::

    name = "spatial-6dof-reach"
    model = "../mjcf/spatial_6dof.xml"
    planner = "attitude"               # or "paper": the plain path, no attitude-aware retry; or "hold":
                                       # a joint path that holds the base (rsplan.hold.spatial_stage)

    [start]
    joints_deg = [...]                 # n values
    base_attitude_rpy_deg = [r, p, y]  # or base_attitude_quat = [w, x, y, z] (unit)

    [goal]
    position_m = [x, y, z]             # end-effector, inertial frame at the system's CoM
    orientation_rpy_deg = [r, p, y]    # held along the path, slerp from the start's; or orientation = "free"
    base_attitude_rpy_deg = [r, p, y]  # optional: the base attitude to end in (or base_attitude_quat =
                                       # [w, x, y, z], unit), reached by arm motion alone (the hold planner)
    base_attitude_tol_deg = 0.01       # how far from it the base may end (with base_attitude_*)

    [limits]
    base_rotation_deg = 2.0            # angle of the base's rotation from its start attitude, > 0
    roll_deg = [lo, hi]                # optional per-axis bounds of the base's roll, pitch, yaw
    pitch_deg = [lo, hi]
    yaw_deg = [lo, hi]

    [grid]                             # the 3-D grid of end-effector positions
    cells = 32                         # per axis (a cube around the arm's reach)
    ball_axes = 96                     # samples of the rotation ball: axes x levels (rsplan.spatial.spaces)
    ball_levels = 4
    samples = 40000                    # configurations of a certified (sampled) reach

    [timing]
    segment_duration_s = 10.0
    interval_s = 0.05
    redundancy = "pinv"                # or "min_base_rotation" (the reaction null space), or "auto"
    avoid_joint_limits = true          # a null space also pushes the joints away from their range ends
    law = "quintic"                    # or "limits": each segment as fast as the joint limits allow (TOPP-RA)
    joint_speed_deg_s = 90.0           # the limits (one value, or one per joint), over the model's
    joint_accel_deg_s2 = [...]         # (a URDF's <limit velocity>; torques: actuatorfrcrange, motors)

    [sim]                              # as for a planar task
    integrator = "RK4"
    timestep_s = 0.001
    controller_model = "..."           # optional: the MJCF the controller is computed on (default: model)
    start_joints_offset_deg = [...]    # optional: added to the executed start (the plan keeps the task's)

    [sim.perturb]                      # optional: the executed model edited as a sweep sample's
    "mass_rel.link2" = 0.03            # (rsplan.tasks.planar's [sim.perturb]; a centroid takes x, y, z)

    [sweep]                            # optional: a Monte Carlo campaign (rsplan.tasks.sweep; a
    samples = 100                      # centroid draws x, y, z; start_base_attitude_offset_deg,
                                       # one planar angle, is refused)

    [expect]                           # for suites
    verdict = "pass"

roll, pitch and yaw are those of R = Rz(yaw) Ry(pitch) Rx(roll). Every problem is one line that
names the file and the key (TaskError), as for planar tasks.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rsplan.core import budget
from rsplan.core import rotation
from rsplan.core.errors import TaskError
from rsplan.tasks.collision import COLLISION_KEYS, CollisionSpec, collision_table
from rsplan.model.robot import RobotSpec
from rsplan.tasks.reader import PLANNERS as TASK_PLANNERS
from rsplan.tasks.reader import (INTEGRATORS, LAWS, ROBOT_KEYS, Reader, expect_table, file_problem, model_file,
    joint_angles, robot_table, sim_perturb, sim_setting_problems, start_offsets, step_problems, task_name, timing_limit)

PLANNERS = TASK_PLANNERS  # a planar and a spatial task name the same planners (rsplan.tasks.reader)
REDUNDANCY = ("pinv", "min_base_rotation", "auto")  # auto: min_base_rotation with joints to spare
UNIT_TOL = 1e-6  # how far from 1 a quaternion's norm may be
GOAL_ATTITUDE_TOL_DEG = 0.01  # [goal] base_attitude_tol_deg by default

_SCHEMA = {
    "": {"name", "model", "planner", "start", "goal", "limits", "grid", "timing", "sim", "expect", "sweep", "robot",
         "collision"},
    "collision": COLLISION_KEYS,
    "robot": ROBOT_KEYS,
    "start": {"joints_deg", "base_attitude_rpy_deg", "base_attitude_quat"},
    "goal": {"position_m", "orientation_rpy_deg", "orientation", "base_attitude_rpy_deg", "base_attitude_quat",
             "base_attitude_tol_deg"},
    "limits": {"base_rotation_deg", "roll_deg", "pitch_deg", "yaw_deg"},
    "grid": {"cells", "ball_axes", "ball_levels", "samples"},
    "timing": {"segment_duration_s", "interval_s", "redundancy", "avoid_joint_limits", "law", "joint_speed_deg_s",
               "joint_accel_deg_s2"},
    "sim": {"integrator", "timestep_s", "kp", "kd", "linear_momentum_tol", "angular_momentum_tol",
            "ee_position_tol_m", "rotation_tol_deg", "controller_model", "perturb", "start_joints_offset_deg"},
    "expect": {"verdict", "reason", "verdict_paper", "reason_paper", "failures", "failures_paper", "verdict_hold",
               "reason_hold", "failures_hold"},
}
_REQUIRED = {"": {"name", "model", "start", "goal", "limits"}, "start": {"joints_deg"},
             "goal": {"position_m"}, "limits": {"base_rotation_deg"}}


if TYPE_CHECKING:  # the [sweep] reader is imported for a file that has the table
    from rsplan.tasks.sweep import SweepSpec


@dataclass(frozen=True)
class SpatialSim:
    integrator: str = "RK4"
    timestep_s: float = 0.001
    kp: float = 100.0
    kd: float = 20.0
    linear_momentum_tol: float = 1e-6
    angular_momentum_tol: float = 1e-6
    ee_position_tol_m: float = 1e-4
    rotation_tol_deg: float = 1e-3  # measured - predicted base rotation
    controller_model: Path | None = None  # the MJCF the controller is computed on; None: the task's model
    perturb: tuple = ()  # the executed model's changes, (label, values) pairs (rsplan.tasks.planar.sim_perturb)
    start_joints_offset_deg: tuple | None = None  # added to the executed start's joints


@dataclass(frozen=True)
class SpatialTask:
    """A spatial task (the module docstring). Angles rad, quaternions wxyz.

    Attributes:
      start_quat: (4,) the base's start attitude; goal_position: (3,) m; goal_quat: (4,) the
        end-effector's goal attitude, or None for a free orientation.
      rotation_limit: rad; axis_limits: {"roll"|"pitch"|"yaw": (lo, hi)} rad, only those given.
      cells: grid cells per axis; ball_axes, ball_levels: the rotation ball's sampling; samples:
        configurations of a sampled reach.
    """

    name: str
    model_path: Path
    source: str
    text: str
    start_joints: np.ndarray
    start_quat: np.ndarray
    goal_position: np.ndarray
    goal_quat: np.ndarray | None
    rotation_limit: float
    axis_limits: dict = field(default_factory=dict)
    planner: str = "attitude"
    cells: int = 32
    ball_axes: int = 96
    ball_levels: int = 4
    samples: int = 40_000
    segment_duration_s: float = 10.0
    interval_s: float = 0.05
    redundancy: str = "pinv"
    avoid_joint_limits: bool = True
    law: str = "quintic"  # [timing] law (rsplan.tasks.reader.LAWS)
    joint_speed_deg_s: tuple | float | None = None
    joint_accel_deg_s2: tuple | float | None = None
    sim: SpatialSim = field(default_factory=SpatialSim)
    expect: dict = field(default_factory=dict)
    sweep: SweepSpec | None = None  # [sweep]: a Monte Carlo campaign (`rsplan sweep`, sim.campaign.spatial)
    robot: RobotSpec = field(default_factory=RobotSpec)  # [robot]: the model's names, the locked joints
    goal_base_quat: np.ndarray | None = None  # [goal] base_attitude_*: the base attitude to end in (wxyz), or None
    goal_base_tol: float = math.radians(GOAL_ATTITUDE_TOL_DEG)  # [goal] base_attitude_tol_deg, rad
    collision: CollisionSpec = field(default_factory=CollisionSpec)  # [collision] (rsplan.tasks.collision)


class _SpatialReader(Reader):
    schema, required = _SCHEMA, _REQUIRED


def _rpy(r: Reader, table: dict, section: str, key: str) -> np.ndarray:
    v = r.vector(table, section, key, 3)
    if not (-180.0 <= v[0] <= 180.0 and -90.0 <= v[1] <= 90.0 and -180.0 <= v[2] <= 180.0):
        r.fail(f"{section}.{key}", f"expected [roll, pitch, yaw] deg with roll and yaw in [-180, 180] and pitch "
                                   f"in [-90, 90], got {v}")
    return rotation.from_rpy_deg(v)


def _quat(r: Reader, table: dict, section: str, key: str) -> np.ndarray:
    q = np.array(r.vector(table, section, key, 4))
    norm = math.hypot(*q)  # without overflow (numpy's norm squares a 1e300 into a warning)
    if abs(norm - 1.0) > UNIT_TOL:
        r.fail(f"{section}.{key}", f"expected a unit quaternion [w, x, y, z], got one of norm {norm:.9g}")
    return q / norm


def _bounds(r: Reader, limits: dict, key: str):
    v = r.vector(limits, "limits", key, 2)
    if not -180.0 <= v[0] < v[1] <= 180.0:
        r.fail(f"limits.{key}", f"expected [lo, hi] with -180 <= lo < hi <= 180, got {v}")
    return (math.radians(v[0]), math.radians(v[1]))


def _count(r: Reader, table: dict, section: str, key: str, default: int, lo: int, hi: int) -> int:
    if key not in table:
        return default
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        r.fail(f"{section}.{key}", f"expected a whole number in [{lo}, {hi}], got {v!r}")
    return int(v)


def _flag(r: Reader, table: dict, section: str, key: str, default: bool) -> bool:
    v = table.get(key, default)
    if not isinstance(v, bool):
        r.fail(f"{section}.{key}", f"expected true or false, got {v!r}")
    return v


def _nonnegative(r: Reader, table: dict, key: str, default: float) -> float:
    v = r.number(table, "sim", key, default=default)
    if v < 0:
        r.fail(f"sim.{key}", f"expected a number >= 0, got {v}")
    return v


def _choice(r: Reader, table: dict, section: str, key: str, options, default: str) -> str:
    v = table.get(key, default)
    if v not in options:
        r.fail(f"{section}.{key}" if section else key, f"expected one of {', '.join(options)}, got {v!r}")
    return v


def _sim(r: Reader, st: dict, n: int, base_dir: Path) -> SpatialSim:
    """``[sim]``: settings, tolerances, and what a sweep sample's replay sets (the controller's
    model, the model's changes, the start joints' offsets)."""
    return SpatialSim(integrator=_choice(r, st, "sim", "integrator", INTEGRATORS, "RK4"),
                      timestep_s=r.number(st, "sim", "timestep_s", positive=True, default=0.001),
                      kp=_nonnegative(r, st, "kp", 100.0), kd=_nonnegative(r, st, "kd", 20.0),
                      linear_momentum_tol=r.number(st, "sim", "linear_momentum_tol", positive=True, default=1e-6),
                      angular_momentum_tol=r.number(st, "sim", "angular_momentum_tol", positive=True, default=1e-6),
                      ee_position_tol_m=r.number(st, "sim", "ee_position_tol_m", positive=True, default=1e-4),
                      rotation_tol_deg=r.number(st, "sim", "rotation_tol_deg", positive=True, default=1e-3),
                      controller_model=(model_file(r, "sim.controller_model", st["controller_model"], base_dir)
                                        if "controller_model" in st else None),
                      perturb=sim_perturb(r, st, centroid_axes=3),
                      start_joints_offset_deg=start_offsets(r, st, "start_joints_offset_deg", n))


def _sweep(r: Reader, data: dict, origin: str) -> SweepSpec | None:
    """``[sweep]`` (rsplan.tasks.sweep), without the planar base's one-angle start offset."""
    if data.get("sweep") is None:
        return None
    from rsplan.tasks.sweep import parse_sweep  # for a file that has the table only

    sweep = parse_sweep(data["sweep"], origin)
    for q in (sweep.perturb if sweep is not None else ()):
        if q.key == "start_base_attitude_offset_deg":
            r.fail("sweep.perturb.start_base_attitude_offset_deg", "one angle offsets a planar base; a spatial "
                   "task's sweep does not take it (the start joints' offsets and the model's do)")
    return sweep


def parse_spatial_task(text: str, origin: str, base_dir: Path, data: dict | None = None) -> SpatialTask:
    """Parse and validate a spatial task's TOML ``text`` (``data``: already parsed)."""
    r = _SpatialReader(origin)
    if data is None:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise TaskError(f"{origin}: not valid TOML: {exc}") from None
    r.check_keys(data, "")
    name = task_name(r, data["name"])
    model_path = model_file(r, "model", data["model"], base_dir)
    planner = _choice(r, data, "", "planner", PLANNERS, "attitude")
    start = r.table(data, "start", required=True)
    joints = np.radians(joint_angles(r, start, "start", "joints_deg"))
    if "base_attitude_rpy_deg" in start and "base_attitude_quat" in start:
        r.fail("start.base_attitude_quat", "give base_attitude_rpy_deg or base_attitude_quat, not both")
    if "base_attitude_quat" in start:
        q0 = _quat(r, start, "start", "base_attitude_quat")
    elif "base_attitude_rpy_deg" in start:
        q0 = _rpy(r, start, "start", "base_attitude_rpy_deg")
    else:
        q0 = np.array(rotation.IDENTITY, dtype=float)
    goal = r.table(data, "goal", required=True)
    position = np.array(r.vector(goal, "goal", "position_m", 3))
    if "orientation_rpy_deg" in goal and "orientation" in goal:
        r.fail("goal.orientation", "give orientation_rpy_deg or orientation = \"free\", not both")
    if "orientation" in goal:
        if goal["orientation"] != "free":
            r.fail("goal.orientation", f"expected \"free\" (or orientation_rpy_deg = [r, p, y]), "
                                       f"got {goal['orientation']!r}")
        goal_quat = None
    elif "orientation_rpy_deg" in goal:
        goal_quat = _rpy(r, goal, "goal", "orientation_rpy_deg")
    else:
        r.fail("goal.orientation_rpy_deg", "missing (or orientation = \"free\")")
    limits = r.table(data, "limits", required=True)
    a = r.number(limits, "limits", "base_rotation_deg")
    if not 0.0 < a <= 180.0:
        r.fail("limits.base_rotation_deg", f"expected an angle in (0, 180] deg, got {a}")
    axes = {k[:-4]: _bounds(r, limits, k) for k in ("roll_deg", "pitch_deg", "yaw_deg") if k in limits}
    goal_base, goal_tol = _goal_base(r, goal, planner)
    _start_inside(r, axes, q0)
    grid = r.table(data, "grid")
    timing = r.table(data, "timing")
    duration = r.number(timing, "timing", "segment_duration_s", positive=True, default=10.0)
    interval = r.number(timing, "timing", "interval_s", positive=True, default=0.05)
    samples = budget.samples_per_segment(duration, interval)
    if samples > budget.MAX_SAMPLES:
        r.fail("timing.interval_s", budget.over("trajectory samples of one segment (segment_duration_s / interval_s)",
                                                samples, budget.MAX_SAMPLES))
    steps = round(duration / interval)
    if steps < 3 or abs(steps * interval - duration) > 1e-9 * duration:
        r.fail("timing.interval_s", f"segment_duration_s must be a whole number (>= 3) of intervals, got {duration} / "
                                    f"{interval}")
    sim = _sim(r, r.table(data, "sim"), len(joints), base_dir)
    for key, msg in sim_setting_problems(integrator=sim.integrator, timestep_s=sim.timestep_s):
        r.fail(f"sim.{key}", msg)
    _limit_problems(r, a, axes, sim)
    step_problems(r, sim.timestep_s, sim.kp, sim.kd, interval)
    steps_per_segment = budget.physics_steps(duration, sim.timestep_s)
    if steps_per_segment > budget.MAX_PHYSICS_STEPS:
        r.fail("sim.timestep_s", budget.over("physics steps of one segment (segment_duration_s / timestep_s)",
                                             steps_per_segment, budget.MAX_PHYSICS_STEPS))
    r.table(data, "expect")  # its keys
    expect = expect_table(r, data)  # its values
    return SpatialTask(
        name=name, model_path=model_path, source=origin, text=text, start_joints=joints, start_quat=q0,
        goal_position=position, goal_quat=goal_quat, rotation_limit=math.radians(a), axis_limits=axes,
        planner=planner, cells=_count(r, grid, "grid", "cells", 32, 4, 96),
        ball_axes=_count(r, grid, "grid", "ball_axes", 96, 4, 4096),
        ball_levels=_count(r, grid, "grid", "ball_levels", 4, 1, 64),
        samples=_count(r, grid, "grid", "samples", 40_000, 1000, 2_000_000),
        segment_duration_s=duration, interval_s=interval,
        redundancy=_choice(r, timing, "timing", "redundancy", REDUNDANCY, "pinv"),
        avoid_joint_limits=_flag(r, timing, "timing", "avoid_joint_limits", True),
        law=_choice(r, timing, "timing", "law", LAWS, "quintic"),
        joint_speed_deg_s=timing_limit(r, timing, "joint_speed_deg_s"),
        joint_accel_deg_s2=timing_limit(r, timing, "joint_accel_deg_s2"), sim=sim, expect=dict(expect),
        sweep=_sweep(r, data, origin), robot=robot_table(r, data), goal_base_quat=goal_base, goal_base_tol=goal_tol,
        collision=collision_table(r, data))


def _start_inside(r: Reader, axes: dict, q0) -> None:
    """The start's base attitude inside the roll, pitch, yaw bounds (the practical set's centre)."""
    rpy0 = rotation.rpy_deg(q0)
    for i, axis in enumerate(("roll", "pitch", "yaw")):
        if axis in axes:
            lo, hi = (math.degrees(x) for x in axes[axis])
            if not lo <= rpy0[i] <= hi:
                r.fail(f"limits.{axis}_deg", f"the start's base {axis} {rpy0[i]:.4f} deg lies outside [{lo:g}, {hi:g}] deg")


def _goal_base(r: Reader, goal: dict, planner: str):
    """``[goal] base_attitude_rpy_deg`` / ``base_attitude_quat`` and ``base_attitude_tol_deg``:
    (the attitude, wxyz, or None; the tolerance, rad)."""
    if "base_attitude_rpy_deg" in goal and "base_attitude_quat" in goal:
        r.fail("goal.base_attitude_quat", "give base_attitude_rpy_deg or base_attitude_quat, not both")
    q = None
    if "base_attitude_quat" in goal:
        q = _quat(r, goal, "goal", "base_attitude_quat")
    elif "base_attitude_rpy_deg" in goal:
        q = _rpy(r, goal, "goal", "base_attitude_rpy_deg")
    tol = GOAL_ATTITUDE_TOL_DEG
    if "base_attitude_tol_deg" in goal:
        if q is None:
            r.fail("goal.base_attitude_tol_deg", "a tolerance without [goal] base_attitude_rpy_deg or base_attitude_quat")
        tol = r.number(goal, "goal", "base_attitude_tol_deg", positive=True)
        if tol > 10.0:
            r.fail("goal.base_attitude_tol_deg", f"expected a value in (0, 10] deg, got {tol}")
    if q is not None and planner == "paper":
        key = "base_attitude_quat" if "base_attitude_quat" in goal else "base_attitude_rpy_deg"
        r.fail(f"goal.{key}", "the paper planner cannot aim the base; use planner = \"attitude\" or \"hold\"")
    return q, math.radians(tol)


def _limit_problems(r: Reader, limit_deg: float, axes: dict, sim) -> None:
    """A rotation limit or an axis band narrower than the task's integrator holds the base
    (rsplan.tasks.planar.hold_resolution_deg, measured for the planar hold)."""
    from rsplan.tasks.planar import HOLD_STEP_MAX_S, hold_resolution_deg

    res = hold_resolution_deg(sim) if sim.timestep_s <= HOLD_STEP_MAX_S else 0.0
    if limit_deg < res:
        r.fail("limits.base_rotation_deg", f"a limit of {limit_deg:.3g} deg is narrower than {sim.integrator} at "
                                           f"{sim.timestep_s:g} s holds the base (about {res:.2g} deg); widen it")
    for axis, (lo, hi) in axes.items():
        if math.degrees(hi - lo) < res:
            r.fail(f"limits.{axis}_deg", f"a band of {math.degrees(hi - lo):.3g} deg is narrower than {sim.integrator} "
                                         f"at {sim.timestep_s:g} s holds the base (about {res:.2g} deg); widen it")


def load_spatial_task(path) -> SpatialTask:
    """Read and validate a spatial task file."""
    path = Path(path)
    why = file_problem(path)
    if why is not None:
        raise TaskError(f"{path}: task file {why}")
    try:
        text = path.read_text(encoding="utf-8").removeprefix("\ufeff")
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskError(f"{path}: cannot read: {exc}") from None
    return parse_spatial_task(text, str(path), path.resolve().parent)
