"""Task files (TOML): parsing and validation, degrees at the edge, radians inside.

Every problem is reported as one TaskError line naming the file, the key and what was expected.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rsplan.core import budget
from rsplan.core.errors import TaskError
from rsplan.core.grid import GridSpec
from rsplan.core.kind import MODES
from rsplan.core.outcome import VERDICTS  # noqa: F401 (the [expect] verdict values)
from rsplan.model.robot import RobotSpec
from rsplan.tasks.reader import PLANNERS as TASK_PLANNERS
from rsplan.tasks.reader import (INTEGRATORS, LAWS, ROBOT_KEYS, Reader, expect_table, file_problem,  # noqa: F401
    joint_angles, model_file, robot_table, sim_perturb, sim_setting_problems, start_offsets, step_problems, task_name,
    timing_limit, unprintable)
from rsplan.tasks.collision import COLLISION_KEYS, CollisionSpec, collision_table

PLANNERS = TASK_PLANNERS  # a planar and a spatial task name the same planners (rsplan.tasks.reader)
OBJECTIVES = ("length", "peak")
MAX_CELLS = 16_777_216  # 256^3: the grid's boolean and float arrays stay within a few GB
MAX_DURATION_S = 1e6  # one segment; t^5 of the quintic stays far from overflow
MAX_A5_DISPLACEMENT_M = 1e6  # |a5| t_e^6: what the a5 term alone would move a segment
GOAL_ATTITUDE_TOL_DEG = 0.01  # [goal] base_attitude_tol_deg by default
# How closely MuJoCo's integrators keep the base on the planned attitude: ten times the largest
# difference from the prediction measured on the paper task at 1 ms (docs/method.md, "Physical
# verification": RK4 1.5e-8 deg, implicitfast 2.2e-3 deg), scaled by the step to the method's order.
HOLD_STEP_MAX_S = 0.01
HOLD_RESOLUTION_DEG = {"RK4": (1.5e-7, 4), "implicitfast": (2.2e-2, 1), "implicit": (2.2e-2, 1), "Euler": (2.2e-2, 1)}


if TYPE_CHECKING:  # the [sweep] reader is imported for a file that has the table
    from rsplan.tasks.sweep import SweepSpec


def _sweep(table, origin: str) -> SweepSpec | None:
    """The ``[sweep]`` table (rsplan.tasks.sweep.parse_sweep), None without one; its reader is
    imported for a file that has the table only."""
    if table is None:
        return None
    from rsplan.tasks.sweep import parse_sweep

    return parse_sweep(table, origin)


@dataclass(frozen=True)
class TimingSpec:
    """[timing]: quintic profile per segment (Eq. 37-39), and how joint rates follow the path.

    Attributes:
      redundancy: for chains with more than 3 joints, "pinv" (J_g's pseudo-inverse, Eq. 55),
        "min_base_rotation" (plus a null-space term that cancels the base rotation,
        rsplan.planar.redundancy) or "auto" (the default: min_base_rotation). No effect with 3 joints.
      avoid_joint_limits: for chains with more than 3 joints and limited joints, a null-space
        term that pushes joints away from the ends of their ranges (default on).
      law: "quintic" (the paper's, Eq. 35-40, per segment of segment_duration_s) or "limits"
        (each segment as fast as the joints' speed, acceleration and torque limits allow,
        rsplan.planar.toppra); joint_speed_deg_s, joint_accel_deg_s2: those limits (one value,
        or one per joint), where the model gives none or to override it.
    """

    segment_duration_s: float = 20.0
    interval_s: float = 0.05
    a5: float = 0.0
    redundancy: str = "auto"
    avoid_joint_limits: bool = True
    law: str = "quintic"
    joint_speed_deg_s: tuple | float | None = None
    joint_accel_deg_s2: tuple | float | None = None


@dataclass(frozen=True)
class ConstraintSpec:
    """[constraints]: regions removed from the representation spaces (Eq. 3).

    Attributes:
      min_singular_value: sigma_min, the smallest singular value of J_g (Eq. 54) that a
        configuration on the path may have (m/rad-like units of J_g); 0 = off (the default).
        See :mod:`rsplan.planar.constraints` for which cells it removes.
    """

    min_singular_value: float = 0.0


@dataclass(frozen=True)
class SimSpec:
    """[sim]: how the plan is executed and judged in MuJoCo (see sim/).

    Attributes:
      integrator: MuJoCo integrator name; timestep_s: its step.
      model: MJCF to execute, when it differs from the planning model (to test robustness).
      controller_model: MJCF the controller (feedforward, PD gains) is computed on; None: the
        executed model (``perturb`` included).
      perturb: exact changes to the executed model, edited compiled as ``rsplan sweep`` edits a
        sample's: (label, values) pairs in rsplan.tasks.sweep.PERTURB_KEYS order, a label being
        ``<key>.<body>`` (mass_rel, mass_kg, inertia_rel, inertia_kgm2, centroid_m) or payload_kg.
      start_joints_offset_deg: (n,) added to the executed start's joints (the plan keeps the
        task's start); start_base_attitude_offset_deg: the same for the base attitude; None: none.
      kp, kd: joint PD feedback gains on top of the computed torque, 1/s^2 and 1/s.
      *_tol*: pass/fail tolerances of the verdict.
    """

    integrator: str = "RK4"
    timestep_s: float = 0.001
    model: Path | None = None
    controller_model: Path | None = None
    perturb: tuple[tuple[str, tuple[float, ...]], ...] = ()
    start_joints_offset_deg: tuple[float, ...] | None = None
    start_base_attitude_offset_deg: float | None = None
    kp: float = 100.0
    kd: float = 20.0
    linear_momentum_tol: float = 1e-6
    angular_momentum_tol: float = 1e-6
    ee_position_tol_m: float = 1e-3
    ee_attitude_tol_deg: float = 0.05


@dataclass(frozen=True)
class Task:
    """A planning task. Angles in rad, lengths in m.

    Attributes:
      name: base name of reports and logs.
      model_path: MJCF of the manipulator.
      source: where the task came from (a path, or "<embedded paper example>").
      text: the task file's text, kept so that logs can carry it.
      start_joints: (n,) rad; start_base_attitude: rad.
      goal_pose: (3,) x m, y m, Psi_e rad, in the centre-of-mass frame.
      limits: (lo, hi) allowed base attitude, rad.
      via: via poses, each (3,).
      expect: optional expected outcome, for task suites.
      planner: "attitude" (keeps the predicted base attitude inside the practical range along
        the whole path) or "paper" (the plain PGRS planner of §III).
      objective: for the attitude-aware planner, "length" or "peak".
      robot: the [robot] table: which body is the base, where the end-effector is (rsplan.model.robot).
      base_attitude_tol: [limits] base_attitude_tol_deg, rad: how far the base may pass the
        limits in MuJoCo (the planner aims inside them widened by it; a band of zero width
        needs it).
      goal_base_attitude: [goal] base_attitude_deg, rad, or None: the base attitude the goal
        asks for (planned by the hold planner, rsplan.hold.stage); goal_base_attitude_tol: rad.
      hold_fallback: the attitude-aware planner tries the hold planner before it refuses for the
        base limit (not a task-file key: tests turn it off to see the grid search alone).
    """

    name: str
    model_path: Path
    source: str
    text: str
    start_joints: np.ndarray
    start_base_attitude: float
    goal_pose: np.ndarray
    limits: tuple[float, float]
    via: tuple[np.ndarray, ...] = ()
    grid: GridSpec = field(default_factory=GridSpec)
    timing: TimingSpec = field(default_factory=TimingSpec)
    sim: SimSpec = field(default_factory=SimSpec)
    expect: dict = field(default_factory=dict)
    planner: str = "attitude"
    objective: str = "length"
    constraints: ConstraintSpec = field(default_factory=ConstraintSpec)
    robot: RobotSpec = field(default_factory=RobotSpec)
    base_attitude_tol: float = 0.0
    goal_base_attitude: float | None = None
    goal_base_attitude_tol: float = math.radians(GOAL_ATTITUDE_TOL_DEG)
    hold_fallback: bool = True
    sweep: SweepSpec | None = None  # [sweep]: a Monte Carlo campaign (rsplan.tasks.sweep, `rsplan sweep`)
    collision: CollisionSpec = field(default_factory=CollisionSpec)  # [collision] (rsplan.tasks.collision)


_SCHEMA = {
    "": {"name", "model", "planner", "objective", "start", "goal", "limits", "path", "grid", "timing", "sim", "expect",
         "constraints", "robot", "sweep", "collision"},
    "collision": COLLISION_KEYS,
    "robot": ROBOT_KEYS,
    "start": {"joints_deg", "base_attitude_deg"},
    "goal": {"pose", "base_attitude_deg", "base_attitude_tol_deg"},
    "limits": {"base_attitude_deg", "base_attitude_tol_deg"},
    "path": {"via"},
    "grid": {"size", "cells", "base_step_deg"},
    "timing": {"segment_duration_s", "interval_s", "a5", "redundancy", "avoid_joint_limits", "law",
               "joint_speed_deg_s", "joint_accel_deg_s2"},
    "constraints": {"min_singular_value"},
    "sim": {"integrator", "timestep_s", "model", "kp", "kd", "linear_momentum_tol",
            "angular_momentum_tol", "ee_position_tol_m", "ee_attitude_tol_deg", "controller_model", "perturb",
            "start_joints_offset_deg", "start_base_attitude_offset_deg"},
}
_REQUIRED = {"": {"name", "model", "start", "goal", "limits"}, "start": {"joints_deg", "base_attitude_deg"},
             "goal": {"pose"}, "limits": {"base_attitude_deg"}}


class PlanarReader(Reader):
    schema, required = _SCHEMA, _REQUIRED  # the keys each section allows and needs


def _pose_deg(r: Reader, key: str, p: list, what: str = "") -> np.ndarray:
    """[x_m, y_m, psi_e_deg] -> (3,) with Psi_e in rad, Psi_e inside [-180, 180] deg."""
    if not -180.0 <= p[2] <= 180.0:
        r.fail(key, f"{what}psi_e must lie in [-180, 180] deg, got {p[2]}")
    return np.array([p[0], p[1], math.radians(p[2])])


def _top(r: Reader, data: dict, base_dir: Path) -> dict:
    name = task_name(r, data["name"])
    model_path = model_file(r, "model", data["model"], base_dir)
    planner = data.get("planner", "attitude")
    if planner not in PLANNERS:
        r.fail("planner", f"expected one of {', '.join(PLANNERS)}, got {planner!r}")
    objective = data.get("objective", "length")
    if objective not in OBJECTIVES:
        r.fail("objective", f"expected one of {', '.join(OBJECTIVES)}, got {objective!r}")
    return dict(name=name, model_path=model_path, planner=planner, objective=objective)


def _ends(r: Reader, data: dict) -> dict:
    """[start], [goal], [limits] and [path]."""
    start = r.table(data, "start", required=True)
    joints = np.radians(joint_angles(r, start, "start", "joints_deg"))
    psi0 = math.radians(r.number(start, "start", "base_attitude_deg"))
    if not -math.pi <= psi0 <= math.pi:
        r.fail("start.base_attitude_deg", "expected a value in [-180, 180]")
    goal = r.table(data, "goal", required=True)
    goal_pose = _pose_deg(r, "goal.pose", r.vector(goal, "goal", "pose", 3))
    limits = r.table(data, "limits", required=True)
    lim = r.vector(limits, "limits", "base_attitude_deg", 2)
    tol = r.number(limits, "limits", "base_attitude_tol_deg", default=0.0)
    if not 0.0 <= tol <= 10.0:
        r.fail("limits.base_attitude_tol_deg", f"expected a value in [0, 10] deg, got {tol}")
    if not (-180.0 <= lim[0] <= lim[1] <= 180.0) or (lim[0] == lim[1] and tol == 0):
        r.fail("limits.base_attitude_deg", f"expected [lo, hi] with -180 <= lo < hi <= 180 (lo = hi with "
                                           f"[limits] base_attitude_tol_deg > 0), got {lim}")
    goal_psi, goal_tol = None, math.radians(GOAL_ATTITUDE_TOL_DEG)
    if "base_attitude_deg" in goal:
        g = r.number(goal, "goal", "base_attitude_deg")
        if not -180.0 <= g <= 180.0:
            r.fail("goal.base_attitude_deg", f"expected a value in [-180, 180], got {g}")
        goal_psi = math.radians(g)
    if "base_attitude_tol_deg" in goal:
        if goal_psi is None:
            r.fail("goal.base_attitude_tol_deg", "a tolerance without [goal] base_attitude_deg")
        goal_tol = math.radians(r.number(goal, "goal", "base_attitude_tol_deg", positive=True))
    path = r.table(data, "path")
    via: list[np.ndarray] = []
    if "via" in path:
        raw = path["via"]
        if not isinstance(raw, list):
            r.fail("path.via", "expected a list of [x_m, y_m, psi_e_deg] poses")
        for i, p in enumerate(raw):
            v = _pose_deg(r, "path.via", r.vector({"via": p}, "path", "via", 3), f"pose {i}: ")
            if not via or not np.array_equal(v, via[-1]):  # a repeat would be a zero-length leg
                via.append(v)
        if len(via) > budget.MAX_VIA:
            r.fail("path.via", budget.over("via poses", len(via), budget.MAX_VIA))
    return dict(start_joints=joints, start_base_attitude=psi0, goal_pose=goal_pose,
                limits=(math.radians(lim[0]), math.radians(lim[1])), via=tuple(via), base_attitude_tol=math.radians(tol),
                goal_base_attitude=goal_psi, goal_base_attitude_tol=goal_tol)


def hold_resolution_deg(sim) -> float:
    """How closely the task's integrator at its step keeps the base on the plan, deg
    (:data:`HOLD_RESOLUTION_DEG`)."""
    at_1ms, order = HOLD_RESOLUTION_DEG[sim.integrator]
    return at_1ms * (sim.timestep_s / 1e-3) ** order


def _band_problems(r: Reader, ends: dict, sim, top: dict):
    """A band the integrator cannot hold, and a final base attitude for a planner that cannot aim it."""
    lo, hi = ends["limits"]
    width = math.degrees(hi - lo + 2 * ends["base_attitude_tol"])
    # The measured scaling holds for steps up to HOLD_STEP_MAX_S; a longer step is the
    # simulation's problem (it reports a divergence), not the band's.
    res = hold_resolution_deg(sim) if sim.timestep_s <= HOLD_STEP_MAX_S else 0.0
    if width < res:
        r.fail("limits.base_attitude_deg", f"a band of {width:.3g} deg (with base_attitude_tol_deg) is narrower than "
                                           f"{sim.integrator} at {sim.timestep_s:g} s holds the base (about {res:.2g} deg); "
                                           "widen it, or give [limits] base_attitude_tol_deg")
    if ends["goal_base_attitude"] is not None and top["planner"] == "paper":
        r.fail("goal.base_attitude_deg", "the paper planner cannot aim the base; use planner = \"attitude\" or \"hold\"")


def _flag(r: Reader, table: dict, section: str, key: str, default: bool) -> bool:
    v = table.get(key, default)
    if not isinstance(v, bool):
        r.fail(f"{section}.{key}", f"expected true or false, got {v!r}")
    return v


def _grid(r: Reader, data: dict) -> GridSpec:
    gt = r.table(data, "grid")
    if not gt:
        return GridSpec()
    size = r.vector(gt, "grid", "size", 3) if "size" in gt else [16.0, 16.0, math.degrees(7.0)]
    if any(s <= 0 for s in size):
        r.fail("grid.size", f"expected positive sizes, got {size}")
    cells = r.vector(gt, "grid", "cells", 3, integer=True) if "cells" in gt else [80, 80, 80]
    if any(c <= 0 for c in cells):
        r.fail("grid.cells", f"expected positive cell counts, got {cells}")
    if math.prod(cells) > MAX_CELLS:
        r.fail("grid.cells", f"{math.prod(cells)} cells is more than the {MAX_CELLS} this planner holds in memory")
    step = r.number(gt, "grid", "base_step_deg", positive=True, default=1.0)
    tests = budget.crs_tests(math.prod(cells), math.radians(step))
    if tests > budget.MAX_CRS_TESTS:
        key = "grid.base_step_deg" if budget.attitude_samples(math.radians(step)) > 1e5 else "grid.cells"
        r.fail(key, budget.over(f"cells x base attitudes = {math.prod(cells)} x "
                                f"{budget.attitude_samples(math.radians(step))} =", tests, budget.MAX_CRS_TESTS))
    return GridSpec(size=(size[0], size[1], math.radians(size[2])), cells=tuple(cells), base_step=math.radians(step))


def _timing(r: Reader, data: dict) -> TimingSpec:
    tt = r.table(data, "timing")
    redundancy = tt.get("redundancy", "auto")
    if redundancy not in MODES:
        r.fail("timing.redundancy", f"expected one of {', '.join(MODES)}, got {redundancy!r}")
    timing = TimingSpec(
        segment_duration_s=r.number(tt, "timing", "segment_duration_s", positive=True, default=20.0),
        interval_s=r.number(tt, "timing", "interval_s", positive=True, default=0.05),
        a5=r.number(tt, "timing", "a5", default=0.0) if "a5" in tt else 0.0,
        redundancy=redundancy,
        avoid_joint_limits=_flag(r, tt, "timing", "avoid_joint_limits", True),
        law=tt.get("law", "quintic"),
        joint_speed_deg_s=timing_limit(r, tt, "joint_speed_deg_s"),
        joint_accel_deg_s2=timing_limit(r, tt, "joint_accel_deg_s2"),
    )
    if timing.law not in LAWS:
        r.fail("timing.law", f"expected one of {', '.join(LAWS)}, got {timing.law!r}")
    steps = timing.segment_duration_s / timing.interval_s
    if timing.segment_duration_s > MAX_DURATION_S:
        r.fail("timing.segment_duration_s", f"expected at most {MAX_DURATION_S:g} s, got {timing.segment_duration_s:g}")
    samples = budget.samples_per_segment(timing.segment_duration_s, timing.interval_s)
    if samples > budget.MAX_SAMPLES:
        r.fail("timing.interval_s", budget.over("trajectory samples of one segment (segment_duration_s / interval_s)",
                                                samples, budget.MAX_SAMPLES))
    if abs(timing.a5) * timing.segment_duration_s ** 6 > MAX_A5_DISPLACEMENT_M:
        r.fail("timing.a5", f"|a5| t_e^6 = {abs(timing.a5) * timing.segment_duration_s ** 6:.3g} m: the a5 term "
               f"alone would move a segment by more than {MAX_A5_DISPLACEMENT_M:g} m")
    if abs(steps - round(steps)) > 1e-9 * steps or round(steps) < 3:
        r.fail("timing.interval_s", f"segment_duration_s must be a whole number (>= 3) of intervals, "
               f"got {timing.segment_duration_s} / {timing.interval_s}")
    return timing


def _sim(r: Reader, data: dict, base_dir: Path) -> SimSpec:
    st = r.table(data, "sim")
    if not st:
        return SimSpec()
    d = SimSpec()
    integ = st.get("integrator", d.integrator)
    for key, msg in sim_setting_problems(integrator=integ):
        r.fail(f"sim.{key}", msg)
    sim_model = model_file(r, "sim.model", st["model"], base_dir) if "model" in st else None
    positive = ("timestep_s", "linear_momentum_tol", "angular_momentum_tol", "ee_position_tol_m", "ee_attitude_tol_deg")
    values = {k: r.number(st, "sim", k, positive=k in positive, default=getattr(d, k))
              for k in ("timestep_s", "kp", "kd") + positive[1:]}
    for key, msg in sim_setting_problems(kp=values["kp"], kd=values["kd"]):
        r.fail(f"sim.{key}", msg)
    ctrl_model = (model_file(r, "sim.controller_model", st["controller_model"], base_dir)
                  if "controller_model" in st else None)
    joints = data.get("start", {}).get("joints_deg") if isinstance(data.get("start"), dict) else None
    offsets = start_offsets(r, st, "start_joints_offset_deg", len(joints) if isinstance(joints, list) else None)
    psi_off = start_offsets(r, st, "start_base_attitude_offset_deg", one=True)
    return SimSpec(integrator=integ, model=sim_model, controller_model=ctrl_model, perturb=sim_perturb(r, st),
                   start_joints_offset_deg=offsets, start_base_attitude_offset_deg=psi_off, **values)


def _constraints(r: Reader, data: dict) -> ConstraintSpec:
    ct = r.table(data, "constraints")
    spec = ConstraintSpec(min_singular_value=r.number(ct, "constraints", "min_singular_value", default=0.0))
    if spec.min_singular_value < 0:
        r.fail("constraints.min_singular_value", f"expected a number >= 0 (0 = off), got {spec.min_singular_value}")
    return spec


def parse_task(text: str, origin: str, base_dir: Path) -> Task:
    """Parse and validate task TOML ``text``; relative paths resolve against ``base_dir``."""
    r = PlanarReader(origin)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise TaskError(f"{origin}: not valid TOML: {exc}") from None
    except RecursionError:
        raise TaskError(f"{origin}: not valid TOML here: arrays or tables nested too deeply") from None
    goal = data.get("goal")
    if isinstance(goal, dict) and "position_m" in goal:
        raise TaskError(f"{origin}: goal.position_m: a spatial task (rsplan.tasks.spatial); rsplan plan, run and "
                        "verify take it, this command does not")
    r.check_keys(data, "")
    if "goal" in data and not isinstance(data["goal"], dict):  # it says which kind of task this is: first
        r.fail("goal", f"expected a table [goal], got {type(data['goal']).__name__}")
    top = _top(r, data, base_dir)
    ends = _ends(r, data)
    grid = _grid(r, data)
    timing, sim = _timing(r, data), _sim(r, data, base_dir)
    _band_problems(r, ends, sim, top)
    step_problems(r, sim.timestep_s, sim.kp, sim.kd, timing.interval_s)
    steps = budget.physics_steps(timing.segment_duration_s, sim.timestep_s)
    if steps > budget.MAX_PHYSICS_STEPS:
        r.fail("sim.timestep_s", budget.over("physics steps of one segment (segment_duration_s / timestep_s)",
                                             steps, budget.MAX_PHYSICS_STEPS))
    return Task(source=origin, text=text, **top, **ends, grid=grid, timing=timing, sim=sim,
                constraints=_constraints(r, data), expect=expect_table(r, data), robot=robot_table(r, data),
                sweep=_sweep(data.get("sweep"), origin), collision=collision_table(r, data))


def load_task(path: str | Path) -> Task:
    """Read and validate a task file."""
    path = Path(path)
    if "\0" in str(path):
        raise TaskError(f"{path!r}: the task path contains a NUL character")
    why = file_problem(path)
    if why is not None:
        raise TaskError(f"{path}: task file {why}")
    try:
        text = path.read_text(encoding="utf-8").removeprefix("\ufeff")  # a byte-order mark is no statement
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskError(f"{path}: cannot read: {exc}") from None
    return parse_task(text, str(path), path.resolve().parent)

