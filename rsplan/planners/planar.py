"""From a task to a realizability verdict (Eq. 23) and a timed path: a pipeline of named stages.

1. model: the MJCF compiled and read as a chain, its kinematics and kind (rsplan.planar.kinds), the
   membership constants of its Virtual Manipulator (Eq. 1, rsplan.planar.attitude.annulus);
2. ranges: the exact start and goal poses, their base-attitude ranges (Eq. 31) and the
   practical range (Eq. 20);
3. spaces: MRS, GRS and PGRS on the grid (Eq. 16-22), and the cross-checks of the paper's
   rasterizations (rsplan.planar.crosscheck, and membership with joint limits);
4. constraints and limits: the planning domain (rsplan.planar.domain);
5. search and segments: A* legs through the stops, cut into straight segments (rsplan.planar.route);
6. timing and integration: the quintic per segment and theta(t), Psi0(t) (rsplan.planar.trajectory);
7. the planner's decision: the paper planner (§III) takes that path or refuses; the
   attitude-aware planner keeps it when its predicted Psi0 stays in range, else reroutes
   (rsplan.planar.attitude_search; searched again where the rerouted path collides).

Each stage returns a frozen result; an unrealizable task is an :class:`rsplan.core.outcome.Outcome`,
a normal value. Errors (a bad model, a bad task) raise.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from rsplan.planar.advice import plan_warnings
from rsplan.planar.attitude import Annulus, annulus, base_attitude_ranges, outside_mrs_detail, practical_range
from rsplan.planar.kinds import make_kinematics
from rsplan.planar.crosscheck import CrossCheck, cross_check
from rsplan.planar.domain import Domain, LimitsReport, MarginReport, domain_stage
from rsplan.core import budget
from rsplan.model.collision import CollisionSet
from rsplan.planners.collision_stage import PathClearance, check_times, check_trajectory, collision_set, fused_bodies
from rsplan.tasks.collision import CollisionSpec
from rsplan.core.errors import ModelError, TaskError
from rsplan.model.checks import check_free_floating
from rsplan.core.grid import GridSpec
from rsplan.planar.kinematics import Kinematics, forward
from rsplan.planar.limits import ranges_of
from rsplan.planar.chain import Chain, chain_from_mjmodel
from rsplan.model.robot import Robot, load_robot
from rsplan.core.outcome import (  # noqa: F401 (the reasons, importable from the planner)
    REASON_ATTITUDE, REASON_BUDGET, REASON_EMPTY_RANGE, REASON_GOAL_MRS,
    REASON_GOAL_LIMITS, REASON_GOAL_PGRS, REASON_GOAL_SIGMA, REASON_JOINT_LIMIT, REASON_NO_PATH, REASON_OK,
    REASON_SIGMA_PATH, REASON_SINGULAR, REASON_START_LIMITS, REASON_START_MRS, REASON_START_PGRS, REASON_START_SIGMA,
    REASON_VIA_LIMITS, REASON_VIA_PGRS, REASON_VIA_SIGMA, Outcome, found, refused)
from rsplan.core.outcome import REASON_COLLISION, reason_kind
from rsplan.planar.route import paper_route
from rsplan.reports.planar import plan_report
from rsplan.planar.spaces import Spaces, spaces
from rsplan.planners.shared import SharedStages
from rsplan.tasks.planar import Task
from rsplan.planar.toppra import JointLimits, joint_limits
from rsplan.planar.timing_law import timed_trajectory
from rsplan.core.errors import JointLimitError, SingularityError

if TYPE_CHECKING:  # the hold planner, the attitude search and Eq. 41's search: imported where they run
    from rsplan.hold.brackets import BracketMap
    from rsplan.hold.stage import HoldSearch
    from rsplan.planar.drift import Eq41Search
from rsplan.planar.trajectory import Trajectory


@dataclass(frozen=True)
class Plan:
    """The planner's result.

    Attributes:
      task: the task planned.
      kin: kinematics of the planning model (its kind in ``kin.kind``).
      realizable: Eq. 23's verdict; reason: why (one of the REASON_* strings, plus detail).
      start_pose, goal_pose: (3,) exact poses, rad for Psi_e.
      start_ranges, goal_ranges: base-attitude ranges (Eq. 31), rad.
      practical: (lo, hi) rad (Eq. 20), or None.
      spaces: the rasterized MRS, GRS and PGRS, or None when not computed.
      waypoints: (k, 3) corners of the path, or None.
      trajectory: the integrated trajectory, or None.
      timings_s: wall time of each stage this plan computed (those in stages_reused, taken from
        a SharedStages, are not among them).
      search_expanded: cells (and attitude-search states) expanded over all legs.
      cross_check: CRS at the start attitude three ways (rsplan.planar.crosscheck), or None.
      eq41: the a5 search of Eq. 41 on the paper planner's path, when it leaves the range.
      constraints: what ``[constraints]`` did (rsplan.planar.domain.MarginReport).
      joint_limits: what the joint ranges did (rsplan.planar.domain.LimitsReport); None when no joint
        is limited.
      robot: the compiled model and its names (rsplan.model.robot), as the sim and recordings read it.
      timing_limits: the joints' speed, acceleration and torque limits (rsplan.planar.toppra),
        from the model and the task; the ``limits`` law times the path by them, and a run is
        judged against them whatever the law.
      warnings: what the path does that a user should know (rsplan.planar.advice), in words.
      hold: what the hold planner tried (rsplan.hold.stage), when it ran; distribution: then
        also where the base-preserving distribution is bracket-generating (rsplan.hold.brackets).
      collision: the geom pairs kept clear and the margin (rsplan.planners.collision_stage);
        collision_check: the path's clearance (None without pairs or path); collision_reroutes:
        how many times the shortest PGRS path was searched again around cells where it collided;
        collision_cells_removed: the PGRS cells removed where the arm collides (3 joints).
    """

    task: Task
    kin: Kinematics
    realizable: bool
    reason: str
    start_pose: np.ndarray
    goal_pose: np.ndarray
    start_ranges: list
    goal_ranges: list
    practical: tuple[float, float] | None
    spaces: Spaces | None = None
    waypoints: np.ndarray | None = None
    trajectory: Trajectory | None = None
    timings_s: dict = field(default_factory=dict)
    stages_reused: tuple = ()
    search_expanded: int = 0
    detail: str = ""
    cross_check: CrossCheck | None = None
    eq41: Eq41Search | None = None
    constraints: MarginReport | None = None
    joint_limits: LimitsReport | None = None
    robot: Robot | None = None
    timing_limits: JointLimits | None = None
    warnings: tuple[str, ...] = ()
    hold: HoldSearch | None = None
    distribution: BracketMap | None = None
    collision: CollisionSet | None = None
    collision_check: PathClearance | None = None
    collision_reroutes: int = 0
    collision_cells_removed: int = 0

    pipeline = "planar"  # which pipeline made it (rsplan.pipeline)

    @property
    def reason_kind(self) -> str | None:
        """"proof", "search" or "condition" for a refusal, None when realizable (rsplan.core.outcome)."""
        return reason_kind(self.reason)

    def report(self) -> dict:
        """The plan's JSON report (rsplan.reports.planar)."""
        return plan_report(self)


class _Clock:
    """Wall time per stage; ``progress`` (plan's) rides along for the stages that report it."""

    def __init__(self, progress=None):
        self.times: dict[str, float] = {}
        self._t = time.perf_counter()
        self.progress = progress

    def lap(self, name: str):
        now = time.perf_counter()
        self.times[name] = self.times.get(name, 0.0) + (now - self._t)
        self._t = now


class _Keyed:
    """``memo``'s entries under a key that includes the plan's options (spaces, cross-checks)."""

    def __init__(self, memo, opts):
        self.memo, self.opts = memo, opts

    def get(self, name, compute):
        return self.memo.get((name, self.opts), compute)


class _NoSharing:
    reused: list = []

    @staticmethod
    def get(name, compute):
        return compute()


# --- stage 1: model ------------------------------------------------------------------------------


def load_task_model(task: Task) -> tuple[Chain, Robot]:
    """The task's chain and robot (rsplan.model.robot: MJCF or URDF, with the [robot] names); a model
    that cannot be read or made a free-floating planar chain is a bad task input, reported as
    one line that names the task file, its ``model`` key and the model file."""
    try:
        robot = load_robot(task.model_path, task.robot)
        chain = chain_from_mjmodel(robot.model, robot.base, robot.site)
        check_free_floating(robot.model, task.model_path, robot.base)
    except ModelError as exc:
        msg = str(exc)
        if not msg.startswith(str(task.model_path)):
            msg = f"{task.model_path}: {msg}"
        raise ModelError(f"{task.source}: model: {msg}") from None
    if len(task.start_joints) != chain.n:
        raise TaskError(f"{task.source}: start.joints_deg: expected {chain.n} values for model "
                        f"{task.model_path.name} ({', '.join(chain.joint_names)}), got {len(task.start_joints)}")
    return chain, robot


# --- stage 2: ranges -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Ends:
    """The exact stops and their base-attitude ranges (Eq. 31) and the practical range (Eq. 20).

    Attributes:
      stops: (start, via poses..., goal), each (3,).
      start_ranges, goal_ranges: lists of (lo, hi) rad; practical: (lo, hi) rad or None.
      refusal: the outcome when the start or goal is outside MRS or the range is empty.
    """

    stops: tuple
    start_ranges: list
    goal_ranges: list
    practical: tuple[float, float] | None
    refusal: Outcome | None


def _check_in_grid(task: Task, grid: GridSpec, pose, what: str):
    if not grid.contains(pose):
        half = np.asarray(grid.size) / 2
        raise TaskError(f"{task.source}: grid.size: the {what} pose "
                        f"[{pose[0]:.4f} m, {pose[1]:.4f} m, {np.degrees(pose[2]):.4f} deg] lies outside the grid "
                        f"(+-{half[0]:g} m, +-{half[1]:g} m, +-{np.degrees(half[2]):.4f} deg); enlarge [grid] size")


def _distinct(poses) -> tuple:
    """The poses without consecutive repeats: a repeat would be a leg of zero length."""
    out = [poses[0]]
    for p in poses[1:]:
        if not np.allclose(p, out[-1], rtol=0.0, atol=1e-12):
            out.append(p)
    return tuple(out) if len(out) > 1 else (poses[0], poses[-1])


def ranges_stage(task: Task, kin: Kinematics, an: Annulus) -> Ends:
    start = forward(kin, task.start_joints, task.start_base_attitude)
    goal = np.asarray(task.goal_pose, dtype=float)
    stops = _distinct((start, *task.via, goal))
    s_ranges = base_attitude_ranges(an, start)
    g_ranges = base_attitude_ranges(an, goal)
    # A goal that no base attitude reaches is outside MRS wherever the grid is (Eq. 31, exactly):
    # that is the answer, not "enlarge the grid".
    checks = [("start", start)] + ([("goal", goal)] if g_ranges else [])
    for what, pose in checks + [(f"via {i + 1}", v) for i, v in enumerate(task.via)]:
        _check_in_grid(task, task.grid, pose, what)
    practical = None
    if s_ranges and g_ranges:
        practical = practical_range(s_ranges, g_ranges, task.limits, task.start_base_attitude)
    refusal = None
    if not s_ranges:
        refusal = refused(REASON_START_MRS, "the start: " + outside_mrs_detail(an, start))
    elif not g_ranges:
        refusal = refused(REASON_GOAL_MRS, "the goal: " + outside_mrs_detail(an, goal))
    elif practical is None:
        refusal = refused(REASON_EMPTY_RANGE, "start range, goal range and the allowed deflection share no "
                                              "interval containing the start's base attitude")
    return Ends(stops, s_ranges, g_ranges, practical, refusal)


# --- stages 6-7: timing, integration and the decision ---------------------------------------------


@dataclass(frozen=True)
class Timed:
    """The route timed and integrated: the trajectory, or the reason integration stopped."""

    trajectory: Trajectory | None
    singular: SingularityError | None = None
    limit_hit: JointLimitError | None = None


def timing_stage(task: Task, kin: Kinematics, waypoints, limits: JointLimits | None = None) -> Timed:
    """The route timed (the quintic, unless ``limits`` are given for the ``limits`` law, whose
    segments then last whole physics steps of the task's [sim])."""
    try:
        return Timed(timed_trajectory(kin, waypoints, task.timing, task.start_joints, task.start_base_attitude,
                                      limits, task.sim.timestep_s))
    except SingularityError as exc:
        return Timed(None, singular=exc)
    except JointLimitError as exc:
        if limits is None and task.timing.law == "limits":  # the quintic's path, checked before the law times it
            dur = float(task.timing.segment_duration_s)
            k = min(int(exc.t // dur), max(len(waypoints) - 2, 0))
            exc = JointLimitError(exc.t, exc.joint, exc.name, exc.bound, exc.side,
                                  where=f"on segment {k + 1} of {len(waypoints) - 1}, at {100 * (exc.t - k * dur) / dur:.1f} % "
                                        "of its quintic timing (the path's geometry, checked before the limits law times it)")
        return Timed(None, limit_hit=exc)


def _margin_detail(traj: Trajectory, sigma_req: float) -> str:
    i = int(np.argmin(traj.sigma_min))
    return (f"smallest singular value of J_g {traj.sigma_min[i]:.4g} at t = {traj.t[i]:.3f} s, "
            f"below the margin {sigma_req:g}")


def paper_decision(task: Task, timed: Timed, waypoints, expanded: int) -> Outcome:
    """§III: the shortest PGRS path is the answer, or the reason it cannot be executed."""
    sigma = float(task.constraints.min_singular_value)
    kw = dict(waypoints=waypoints, expanded=expanded)
    if timed.singular is not None:
        return refused(REASON_SINGULAR, str(timed.singular), **kw)
    if timed.limit_hit is not None:
        return refused(REASON_JOINT_LIMIT, str(timed.limit_hit), **kw)
    if not timed.trajectory.keeps_margin(sigma):
        return refused(REASON_SIGMA_PATH, _margin_detail(timed.trajectory, sigma), **kw)
    return found(waypoints, timed.trajectory, expanded)


def attitude_decision(task: Task, kin: Kinematics, an: Annulus, dom: Domain, ends: Ends, timed: Timed,
                      waypoints, expanded: int, clock, shared=_NoSharing, coll=None) -> Outcome:
    """The attitude-aware planner: the shortest PGRS path when its predicted Psi0 stays inside
    the practical range (and it meets no singularity or margin), otherwise a rerouted path, kept
    clear of ``coll``'s pairs (:func:`_clear_attitude`), and when none is found the reason that
    names what the shortest path broke (or that the rerouted paths collided)."""
    sigma = float(task.constraints.min_singular_value)
    traj, practical = timed.trajectory, ends.practical
    keeps = traj is not None and traj.keeps_margin(sigma)
    if traj is not None and task.objective == "length" and traj.inside(practical) and keeps:
        return found(waypoints, traj, expanded, "the shortest PGRS path keeps the base inside its limits")
    box = f"[{np.degrees(practical[0]):.4f}, {np.degrees(practical[1]):.4f}] deg"
    res = _clear_attitude(task, kin, an, dom, ends, clock, coll)
    if res.budget is not None:
        more = f" (on its search {res.again + 1}, around the cells where the earlier paths collided)" if res.again else ""
        return refused(REASON_BUDGET, f"{res.budget}{more}; no verdict on whether a path keeps the base inside {box}",
                       expanded=expanded + res.expanded)
    if res.path is not None:
        detail = "" if timed.singular is None else f"the shortest PGRS path meets a {timed.singular}; this path avoids it"
        if res.again:
            detail += ("; " if detail else "") + (f"the attitude-aware path searched again {res.again} time(s) around "
                                                  "the cells where the earlier one collided")
        return found(res.path.waypoints, res.path.trajectory, expanded + res.expanded, detail)
    if res.collided is not None:
        return _hold_or_refuse(task, kin, ends, timed, expanded + res.expanded, box, clock, shared, coll,
                               collided=res.describe(coll[0].margin_m))
    if timed.limit_hit is not None:
        return refused(REASON_JOINT_LIMIT, f"the shortest PGRS path: {timed.limit_hit}; no attitude-aware path found "
                                           "that keeps the joints inside their ranges and the base inside its limits",
                       expanded=expanded)
    if timed.singular is None and traj is not None and traj.inside(practical) and not keeps:
        return refused(REASON_SIGMA_PATH, f"the shortest PGRS path: {_margin_detail(traj, sigma)}; no path found "
                                          f"that keeps sigma_min(J_g) >= {sigma:g} and the base inside {box}",
                       expanded=expanded)
    return _hold_or_refuse(task, kin, ends, timed, expanded, box, clock, shared, coll)


@dataclass(frozen=True)
class _AttitudeSearched:
    """What :func:`_clear_attitude` found: a clear path (None when none), the searches again, the
    states expanded by all of them; when every path found collides, the last one's check and why
    it was not searched again; the SearchBudgetExceeded that stopped a search."""

    path: object | None
    again: int
    expanded: int
    collided: PathClearance | None = None
    stopped: str = ""
    budget: Exception | None = None

    def describe(self, margin_m: float) -> str:
        """The colliding paths, in words, for a refusal."""
        c = self.collided
        at = c.first_below_t_s if c.first_below_t_s is not None else c.t_s
        return (f"found only paths that collide ({self.again + 1} search(es), {self.again} of them around the cells "
                f"where the earlier path collided; the last path found brings {c.first_below_pair or c.pair} within "
                f"the margin {margin_m:g} m at t = {at:.3f} s, least clearance {c.min_m:.4f} m, {c.pair}; "
                f"not searched again: {self.stopped})")


def _clear_attitude(task, kin, an, dom: Domain, ends: Ends, clock, coll=None) -> _AttitudeSearched:
    """The attitude-aware search (rsplan.planar.attitude_search.attitude_route) kept clear of the
    pairs of ``coll`` = (pairs, robot): while its path brings a pair within the margin, the cells
    around the end-effector where it does (:func:`_blocked`) are removed from the free cells and
    the search runs again, at most MAX_ATTITUDE_REROUTES times (each can cost far more than an A*)."""
    from rsplan.planar.attitude_search import SearchBudgetExceeded, attitude_route

    cset, robot = coll if coll is not None else (None, None)
    free, again, states, check, last = dom.free, 0, 0, None, None
    while True:
        try:
            alt = attitude_route(kin, task.grid, free, an, ends.stops, ends.practical, clock,
                                 theta0=task.start_joints, psi0=task.start_base_attitude, timing=task.timing,
                                 objective=task.objective, sigma_min=float(task.constraints.min_singular_value))
        except SearchBudgetExceeded as exc:
            clock.lap("attitude_search")
            return _AttitudeSearched(None, again, states + exc.expanded, budget=exc)
        if alt is None:
            return _AttitudeSearched(None, again, states, check, "no path without the cells removed")
        states += alt.expanded
        if last is not None and np.array_equal(alt.waypoints, last):  # its cut crosses the cells removed
            return _AttitudeSearched(None, again, states, check, "the search found the same path again")
        last = alt.waypoints
        if cset is None or not cset.pairs:
            return _AttitudeSearched(alt, again, states)
        check = path_clearance(task, robot, kin, cset, alt.trajectory)
        clock.lap("collision")
        if check.clear:
            return _AttitudeSearched(alt, again, states)
        cols = _blocked(task, alt.trajectory, check.below_t_s, ends.stops)
        if not cols or again >= MAX_ATTITUDE_REROUTES:
            stopped = (f"the limit of {MAX_ATTITUDE_REROUTES} searches again reached" if cols else
                       "the cells around the end-effector where it collides take in the start's or the goal's cell")
            return _AttitudeSearched(None, again, states, check, stopped)
        free = free.copy()
        for ix, iy in cols:
            free[ix, iy, :] = False
        again += 1


def _hold_or_refuse(task, kin, ends: Ends, timed: Timed, expanded: int, box: str, clock, shared=_NoSharing,
                    coll=None, collided: str | None = None) -> Outcome:
    """No grid path keeps the base (or, ``collided``, those found collide: what they did, in words):
    the hold planner (rsplan.hold.stage) is tried, with the collision margin as a constraint
    (``coll`` = (pairs, robot)), and when it finds none either the reason says which searches
    failed (neither is a proof)."""
    from rsplan.hold.stage import hold_stage

    # The hold planner joins the start to the goal; it passes no via pose, so with via poses it is not tried.
    held = (shared.get("hold", lambda: hold_stage(task, kin, ends.practical, ends.stops[0], _hold_clearance(kin, coll)))
            if task.hold_fallback and not task.via else None)
    clock.lap("hold")
    if held is not None and held.realizable:
        lead = "no grid path" if collided is None else "no collision-free grid path"
        return dataclasses.replace(held, expanded=expanded, detail=f"{lead} keeps the base inside {box}; " + held.detail)
    sigma = float(task.constraints.min_singular_value)
    why = f"the shortest PGRS path meets a {timed.singular}; " if timed.singular is not None else ""
    grid = "x".join(str(int(c)) for c in task.grid.cells)
    searched = f"the attitude-aware grid search ({grid} cells) {collided or 'found none'}"
    if held is not None and held.reason == REASON_COLLISION:
        searched += f", and {held.detail}"
    elif held is not None and held.hold.attempts:
        searched += f", nor did {held.hold.summary()}"
    elif held is not None:
        searched += f"; the hold planner cannot start: {held.reason} ({held.detail})"
    reason = REASON_COLLISION if collided else REASON_ATTITUDE if timed.singular is None else REASON_SINGULAR
    what = "no collision-free path" if collided else "no path"
    return refused(reason, why + f"{what} with the predicted base attitude inside {box}"
                   + (f" and sigma_min(J_g) >= {sigma:g}" if sigma > 0 else "")
                   + (f" (joint rates resolved by {kin.redundancy})" if kin.kind.redundant else "")
                   + f": {searched}; not a proof that none exists", expanded=expanded,
                   hold=None if held is None else held.hold)


# --- the pipeline ----------------------------------------------------------------------------------


def law_stage(task: Task, kin: Kinematics, outcome: Outcome, tlimits: JointLimits) -> Outcome:
    """The path found, re-timed by the ``limits`` law (rsplan.planar.toppra): the same joint
    path, so the same base attitude, in the least time the joint limits allow. A path the
    re-integration finds singular or past a joint end (it lay on the edge) is refused for that."""
    if task.timing.law != "limits" or outcome.trajectory is None:
        return outcome
    if outcome.hold is not None:  # a hold path: its joint path, re-timed (rsplan.hold.stage)
        from rsplan.hold.stage import retime

        try:
            return dataclasses.replace(outcome, trajectory=retime(task, kin, outcome.trajectory, tlimits,
                                                                  task.sim.timestep_s))
        except TaskError as exc:
            raise TaskError(f"{task.source}: {exc}") from None
    try:
        timed = timing_stage(task, kin, outcome.waypoints, tlimits)
    except TaskError as exc:  # raised where the task's file name is not known
        raise TaskError(f"{task.source}: {exc}") from None
    if timed.singular is not None:
        return refused(REASON_SINGULAR, f"timed by the joint limits: {timed.singular}", waypoints=outcome.waypoints,
                       expanded=outcome.expanded)
    if timed.limit_hit is not None:
        return refused(REASON_JOINT_LIMIT, f"timed by the joint limits: {timed.limit_hit}",
                       waypoints=outcome.waypoints, expanded=outcome.expanded)
    return dataclasses.replace(outcome, trajectory=timed.trajectory)


def _check_samples(task: Task, segments: int):
    """The whole path's trajectory samples against their budget, before they are integrated (the
    ``limits`` law checks its own, once the durations are known: rsplan.planar.trajectory)."""
    if task.timing.law == "limits":
        return
    n = segments * budget.samples_per_segment(task.timing.segment_duration_s, task.timing.interval_s)
    if n > budget.MAX_SAMPLES:
        raise TaskError(f"{task.source}: timing.interval_s: "
                        + budget.over(f"trajectory samples of the path ({segments} segments)", n, budget.MAX_SAMPLES))


def _limits_record(kin: Kinematics, grid, an, psi0, with_cross_check: bool) -> LimitsReport | None:
    if kin.chain.joint_ranges is None:
        return None
    membership = kin.kind.limits_membership(grid, kin, an, psi0) if with_cross_check else None
    return LimitsReport(ranges_of(kin), kin.kind.limits_rule(kin.n), membership)


PRUNE_ATTITUDES = 9  # base attitudes (the practical range's ends among them) at which the collision pruning tests a cell
MAX_REROUTES = 40  # searches of the shortest PGRS path again, each around the cells where the last collided
MAX_ATTITUDE_REROUTES = 8  # searches of the attitude-aware path again (each can cost far more than an A*)


def _collision_stage(task: Task, robot: Robot, chain: Chain) -> CollisionSet:
    """The pairs this task keeps clear (rsplan.planners.collision_stage), on the planning model."""
    spec = getattr(task, "collision", None) or CollisionSpec()
    return collision_set(robot.model, chain.body_names, spec, task.source, planar=True,
                         fused=fused_bodies(robot.conversions))


def _hold_clearance(kin: Kinematics, coll):
    """The collision margin as a constraint of the hold planner (rsplan.hold.clearance.
    planar_clearance) from ``coll`` = (pairs, robot), or None without pairs to measure."""
    if coll is None or not coll[0].pairs:
        return None
    from rsplan.hold.clearance import planar_clearance

    return planar_clearance(coll[1].model, kin.chain, coll[0])


_CHECKED: list = []  # (trajectory, pairs, interval, check) of the latest checks, newest last


def path_clearance(task: Task, robot: Robot, kin: Kinematics, cset: CollisionSet, traj: Trajectory) -> PathClearance:
    """The clearance of ``cset``'s pairs along the planar trajectory ``traj`` (joint angles and the
    predicted base attitude, CoM at the origin), certified between the checked configurations.
    A trajectory checked already (the very object, with the same pairs: the reroutes' last check
    and the final one) is not checked again."""
    from rsplan.core import rotation

    interval = task.timing.interval_s
    for seen, pairs, dt, check in reversed(_CHECKED):
        if seen is traj and pairs is cset and dt == interval:
            return check
    t = check_times(traj.duration_s, interval)
    theta, _, psi0 = traj.evaluate(t)
    check = check_trajectory(robot.model, kin.chain.body_names, cset, t, theta, rotation.from_yaw(psi0))
    _CHECKED.append((traj, cset, interval, check))
    del _CHECKED[:-4]
    return check


def _blocked(task: Task, traj: Trajectory, times, stops) -> list[tuple[int, int]] | None:
    """The (ix, iy) columns of the grid around the end-effector's positions at ``times`` (one cell
    of dilation, every Psi_e layer); None when they take in the start's or the goal's cell."""
    g = task.grid
    cols = set()
    for pose in traj.desired_pose(np.asarray(times, float)):
        idx = g.index_of(pose)
        if idx is not None:
            cols.update((idx[0] + dx, idx[1] + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1))
    ends = {g.index_of(p)[:2] for p in (stops[0], stops[-1]) if g.index_of(p) is not None}
    if cols & ends:
        return None
    return sorted(c for c in cols if 0 <= c[0] < g.shape[0] and 0 <= c[1] < g.shape[1])


def _clear_route(task, kin, an, ends, dom, route, timed, cset, robot, clock) -> tuple:
    """The shortest PGRS route kept clear of collisions: while its trajectory brings a pair within
    the margin, the cells around the end-effector where it does are removed from the free cells
    and the route searched again (at most MAX_REROUTES times). (route, timed, the last check,
    reroutes); the check None when nothing is checked."""
    free, reroutes, check = dom.free, 0, None
    while timed.trajectory is not None:
        check = path_clearance(task, robot, kin, cset, timed.trajectory)
        clock.lap("collision")
        if check.clear or reroutes >= MAX_REROUTES:
            break
        cols = _blocked(task, timed.trajectory, check.below_t_s, ends.stops)
        if not cols:
            break
        free = free.copy()
        for ix, iy in cols:
            free[ix, iy, :] = False
        reroutes += 1
        # cells removed: the straight cut must keep out of them (it sees only the continuous PGRS)
        new = paper_route(task.grid, free, an, ends.stops, ends.practical, clock, cell_checked=True)
        if new.waypoints is None:
            break
        route = new
        _check_samples(task, len(route.waypoints) - 1)
        timed = timing_stage(task, kin, route.waypoints)
        clock.lap("integration")
    return route, timed, check, reroutes


def _collision_cut(task, kin, dom, attitudes, coll, stops) -> tuple:
    """3 joints: the free cells without those whose configuration on the start's elbow branch
    brings a pair of ``coll`` = (pairs, robot) within the margin at some practical base attitude
    (rsplan.planar.clearance, as the joint ranges prune), the exact stops' cells kept (their
    paths are certified whole); (domain, cells removed). The start in collision is refused."""
    from rsplan.planar.clearance import distances, planar_pairs, prune_collisions
    from rsplan.planar.ik import elbow_of

    cset, robot = coll
    pp = planar_pairs(robot.model, kin.chain, cset.pairs)
    if not pp.shapes:
        return dom, 0
    d0 = distances(pp, np.asarray(task.start_joints, float)[None])[0]
    if d0.min() < cset.margin_m:
        j = int(np.argmin(d0))
        return dataclasses.replace(dom, refusal=refused(
            REASON_COLLISION, f"the start's configuration brings {pp.labels[j]} within the margin "
                              f"{cset.margin_m:g} m (clearance {d0[j]:.4f} m in the plane)")), 0
    elbow = float(elbow_of(kin, task.start_joints))
    # At the cells' centres, with the margin padded by half a cell's diagonal in the plane: the
    # end-effector anywhere in a cell kept is that close to its centre.
    pad = 0.5 * float(np.hypot(*task.grid.cell_size[:2]))
    att = np.asarray(attitudes, float)
    att = att[np.unique(np.linspace(0, len(att) - 1, min(len(att), PRUNE_ATTITUDES)).round().astype(int))]
    kept, removed = prune_collisions(kin, task.grid, dom.free, att, elbow, pp, cset.margin_m + pad)
    for pose in stops:
        idx = task.grid.index_of(pose)
        if idx is not None and dom.free[idx]:
            kept[idx] = True
    return dataclasses.replace(dom, free=kept, cell_checked=dom.cell_checked or removed > 0), int(removed)


def _collision_refusal(check: PathClearance, cset: CollisionSet, reroutes: int, what: str) -> Outcome:
    at = check.first_below_t_s if check.first_below_t_s is not None else check.t_s
    pair = check.first_below_pair or check.pair
    detail = (f"{what} brings {pair} within the margin {cset.margin_m:g} m at t = {at:.3f} s (least clearance "
              f"{check.min_m:.4f} m, {check.pair}, at t = {check.t_s:.3f} s)"
              + (f"; the shortest PGRS path searched {reroutes} more time(s) around the cells where it collided"
                 if reroutes else ""))
    return refused(REASON_COLLISION, detail)


def _final_collision(task, kin, robot, cset, outcome, checked, reroutes: int = 0) -> tuple[Outcome, PathClearance | None]:
    """The outcome's trajectory checked for collisions (``checked``: the shortest path's check,
    reused when the outcome is that very trajectory); a trajectory that collides is refused."""
    traj = outcome.trajectory
    if traj is None or not cset.pairs:
        return outcome, None
    check = checked[0] if checked is not None and checked[1] is traj else path_clearance(task, robot, kin, cset, traj)
    if check.clear:
        return outcome, check
    what = "the planned path" if task.planner != "hold" else "the hold planner's path"
    return _collision_refusal(check, cset, reroutes, what), check


def _shortest(task, kin, an, ends, sp, limits, clock, coll=None) -> tuple:
    """Stages 4-6, alike for every planner: (the domain, the shortest PGRS route, its timing and
    integration, and with ``coll`` = (pairs, robot) the route kept clear of collisions:
    :func:`_clear_route`'s check and reroutes); the route and the timing are None where the
    stage before refuses."""
    attitudes = sp.practical_attitudes if sp is not None else task.grid.base_attitudes(*ends.practical)
    pgrs = sp.pgrs if sp is not None else spaces(task.grid, an, ends.practical).pgrs
    dom = domain_stage(task, kin, an, ends.stops, ends.practical, pgrs, attitudes, limits, clock)
    if dom.refusal is not None:
        return dom, None, None, None, (0, 0)
    removed = 0
    if coll is not None and coll[0].pairs and kin.kind.cell_ik:
        dom, removed = _collision_cut(task, kin, dom, attitudes, coll, ends.stops)
        clock.lap("collision")
        if dom.refusal is not None:
            return dom, None, None, None, (0, removed)
    route = paper_route(task.grid, dom.free, an, ends.stops, ends.practical, clock, cell_checked=dom.cell_checked)
    if route.waypoints is None:
        return dom, route, None, None, (0, removed)
    _check_samples(task, len(route.waypoints) - 1)
    timed = timing_stage(task, kin, route.waypoints)
    clock.lap("integration")
    if coll is None or not coll[0].pairs:
        return dom, route, timed, None, (0, removed)
    route, timed, check, reroutes = _clear_route(task, kin, an, ends, dom, route, timed, coll[0], coll[1], clock)
    return dom, route, timed, check, (reroutes, removed)


def _decide(task, kin, an, ends, sp, limits, clock, shared=_NoSharing, coll=None) -> tuple:
    """Stages 4-7, from the ranges to the outcome, every candidate path timed by the quintic (the
    base attitude along a path, Eq. 53, does not depend on its timing: :func:`law_stage`):
    (outcome, domain, Eq. 41's search, (the shortest path's collision check, its reroutes, its
    trajectory) or None)."""
    if ends.refusal is not None:
        return ends.refusal, None, None, None
    if task.planner == "hold" or task.goal_base_attitude is not None:
        if task.planner == "paper":
            raise TaskError(f"{task.source}: goal.base_attitude_deg: the paper planner cannot aim the base; "
                            "use planner = \"attitude\" or \"hold\"")
        if task.via:
            raise TaskError(f"{task.source}: path.via: the hold planner joins the start to the goal in joint space "
                            "and passes no via pose (a goal base attitude is planned by it)")
        from rsplan.hold.stage import hold_stage

        held = shared.get("hold", lambda: hold_stage(task, kin, ends.practical, ends.stops[0],
                                                     _hold_clearance(kin, coll)))
        clock.lap("hold")
        return held, None, None, None
    dom, route, timed, check, (reroutes, removed) = shared.get(
        "path", lambda: _shortest(task, kin, an, ends, sp, limits, clock, coll))
    checked = (check, reroutes, None if timed is None else timed.trajectory, removed)
    if dom.refusal is not None:
        return dom.refusal, dom, None, checked
    if route.waypoints is None and removed:
        labels = ", ".join(coll[0].labels)
        return refused(REASON_COLLISION, f"no path in the PGRS without the {removed} cells where the arm comes within "
                       f"the margin {coll[0].margin_m:g} m of a pair ({labels})", expanded=route.expanded), dom, None, checked
    if route.waypoints is None:
        return refused(REASON_NO_PATH, expanded=route.expanded), dom, None, checked
    if task.planner == "attitude":
        return (attitude_decision(task, kin, an, dom, ends, timed, route.waypoints, route.expanded, clock, shared,
                                  coll),
                dom, None, checked)
    eq41 = None
    if timed.trajectory is not None and not timed.trajectory.inside(ends.practical):
        # Eq. 41: the paper's lever, a5, on the path this planner returns; it cannot move the
        # base (rsplan.planar.drift), and the report says so.
        from rsplan.planar.drift import eq41_search

        eq41 = eq41_search(kin, route.waypoints, task.start_joints, task.start_base_attitude, ends.practical,
                           duration_s=task.timing.segment_duration_s, interval_s=task.timing.interval_s)
        clock.lap("eq41")
    return paper_decision(task, timed, route.waypoints, route.expanded), dom, eq41, checked


# The clock's laps of each shareable stage (rsplan.planners.planar.SharedStages' names -> _Clock's).
STAGE_LAPS = {"model": ("model",), "collision": ("collision",), "ranges": ("ranges",), "spaces": ("spaces",), "cross_check": ("cross_check",),
              "limits": ("cross_check",), "path": ("constraints", "joint_limits", "search", "segments", "integration",
                                                   "collision"),
              "hold": ("hold",)}


def _own_times(times: dict, reused) -> dict:
    """``times`` without the laps of the ``reused`` stages (which took no time here: a plan's
    timings are what it computed itself)."""
    drop = {lap for stage in reused for lap in STAGE_LAPS.get(stage, ())}
    if "cross_check" in drop and not {"cross_check", "limits"} <= set(reused):
        drop.discard("cross_check")  # one lap of two stages: kept while one was computed here
    return {k: v for k, v in times.items() if k not in drop}


def _model_stage(task: Task):
    chain, robot = load_task_model(task)
    kin = make_kinematics(chain, redundancy=task.timing.redundancy, avoid_limits=task.timing.avoid_joint_limits)
    tlimits = joint_limits(robot, chain, task.timing, task.source, required=task.timing.law == "limits")
    return chain, robot, kin, annulus(kin), tlimits


def plan(task: Task, *, compute_spaces: bool = True, with_cross_check: bool = True, progress=None,
         shared: SharedStages | None = None) -> Plan:
    """Plan ``task`` (Eq. 20-23, §III, Eq. 35-55): the stages of the module docstring.

    ``progress``, when given, is called as ``progress(description)`` when a stage starts, and by
    the attitude-aware search as ``progress(description, fraction)`` (states expanded / budget).
    ``shared``: the planner-independent stages of this task's earlier plans (:class:`SharedStages`),
    reused instead of computed again; the plan is the same, only its ``timings_s`` lose them."""
    from rsplan.core import compiled

    with compiled.compile_notes("planar", progress or (lambda description, fraction=None: None)):
        return _plan(task, compute_spaces=compute_spaces, with_cross_check=with_cross_check, progress=progress,
                     shared=shared)


def plan_checks_later(task: Task, *, progress=None, shared: SharedStages | None = None) -> tuple[Plan, object]:
    """:func:`plan` in two steps: the plan without its cross-checks (the stage that decides
    nothing, rsplan.planar.crosscheck, with the joint limits' membership check), and a function
    that computes them and returns the whole plan, the one ``plan(task, progress=progress,
    shared=shared)`` returns but for the time they took. ``rsplan run`` computes them beside
    the simulation (sim.runs.planar). The cross-checks are shared through ``shared`` with
    :func:`plan`'s; the other stages are shared between plans made by this function (their
    entries, made without the membership check, are kept apart from :func:`plan`'s, so with a
    ``shared`` used by both, each computes its own and ``stages_reused`` differs)."""
    from rsplan.core import compiled

    with compiled.compile_notes("planar", progress or (lambda description, fraction=None: None)):
        return _plan(task, progress=progress, shared=shared, checks_later=True)


def _checks_later(p: Plan, kin: Kinematics, an: Annulus, memo):
    """The function :func:`plan_checks_later` returns: ``p`` with :func:`plan`'s cross-checks."""

    def finish() -> Plan:
        t0 = time.perf_counter()
        task, key, reused = p.task, (p.spaces is not None, True), []

        def get(name, compute):
            before = len(memo.reused)
            value = memo.get((name, key), compute)
            if len(memo.reused) > before:
                reused.append(name)
            return value

        xc = get("cross_check", lambda: cross_check(task.grid, kin, an, task.start_base_attitude))
        record = get("limits", lambda: _limits_record(kin, task.grid, an, task.start_base_attitude, True))
        times = dict(p.timings_s)
        if len(reused) < 2:  # as plan's: a lap taken from an earlier plan is not this plan's
            times = _with_lap(times, "cross_check", time.perf_counter() - t0)
        order = list(STAGE_LAPS)
        stages = tuple(sorted({*p.stages_reused, *reused}, key=lambda k: order.index(k) if k in order else len(order)))
        limits = p.joint_limits
        if record is not None and limits is not None:
            limits = dataclasses.replace(limits, membership=record.membership)
        return dataclasses.replace(p, cross_check=xc, joint_limits=limits, timings_s=times, stages_reused=stages)

    return finish


def _with_lap(times: dict, name: str, seconds: float) -> dict:
    """``times`` with the lap ``name`` where plan's clock takes it, after the stages before it."""
    order = [lap for laps in STAGE_LAPS.values() for lap in laps]
    before = set(order[:order.index(name)])
    keys = list(times)
    at = max((i + 1 for i, k in enumerate(keys) if k in before), default=0)
    out = {k: times[k] for k in keys[:at]}
    out[name] = seconds
    out.update((k, times[k]) for k in keys[at:])
    return out


def _plan(task: Task, *, compute_spaces: bool = True, with_cross_check: bool = True, progress=None,
         shared: SharedStages | None = None, checks_later: bool = False):
    """:func:`plan` with the first-compile note set up; with ``checks_later``,
    :func:`plan_checks_later`'s pair."""
    say = progress or (lambda description, fraction=None: None)
    memo = _NoSharing if shared is None else shared.bind(task)
    with_cross_check = with_cross_check and not checks_later
    opts = (bool(compute_spaces), bool(with_cross_check))
    clock = _Clock(progress)
    say(f"planning: reading the model {task.model_path.name}")
    chain, robot, kin, an, tlimits = memo.get("model", lambda: _model_stage(task))
    clock.lap("model")
    cset = memo.get("collision", lambda: _collision_stage(task, robot, chain))
    clock.lap("collision")
    ends = memo.get("ranges", lambda: ranges_stage(task, kin, an))
    clock.lap("ranges")
    say(f"planning: MRS, GRS and PGRS on {task.grid.total} cells")
    sp = memo.get(("spaces", opts), lambda: spaces(task.grid, an, ends.practical) if compute_spaces else None)
    clock.lap("spaces")
    if checks_later:  # neither memoized nor timed: the checks' own entries and lap are plan's (_checks_later)
        xc, limits = None, _limits_record(kin, task.grid, an, task.start_base_attitude, False)
    else:
        say("planning: cross-checks (CRS three ways, joint limits)")
        xc = memo.get(("cross_check", opts), lambda: cross_check(task.grid, kin, an, task.start_base_attitude)
                      if with_cross_check else None)
        clock.lap("cross_check")
        limits = memo.get(("limits", opts), lambda: _limits_record(kin, task.grid, an, task.start_base_attitude,
                                                                   with_cross_check))
        if limits is not None and with_cross_check:
            clock.lap("cross_check")
    if task.planner == "hold" or task.goal_base_attitude is not None:
        say("planning: a joint path that holds the base (the hold planner)")
    else:
        say("planning: constraints, the shortest PGRS path, its timing and integration"
            + (" (and Eq. 41's a5 search when it leaves the practical range)" if task.planner == "paper" else ""))
    outcome, dom, eq41, checked = _decide(task, kin, an, ends, sp, limits, clock, _Keyed(memo, opts),
                                          coll=(cset, robot))
    if task.timing.law == "limits" and outcome.trajectory is not None:
        say("planning: timing the path by the joint limits (TOPP-RA)")
    outcome = law_stage(task, kin, outcome, tlimits)
    clock.lap("timing_law")
    if cset.pairs and outcome.trajectory is not None:
        say(f"planning: the path's clearance from {len(cset.pairs)} geom pair(s)")
    reroutes, removed = (checked[1], checked[3]) if checked is not None else (0, 0)
    outcome, ccheck = _final_collision(task, kin, robot, cset, outcome,
                                       None if checked is None or checked[0] is None else (checked[0], checked[2]),
                                       reroutes)
    clock.lap("collision")
    order = list(STAGE_LAPS)  # the stages' own order
    reused = tuple(sorted(dict.fromkeys(str(k if isinstance(k, str) else k[0]) for k in memo.reused),
                          key=lambda k: order.index(k) if k in order else len(order)))
    margin = dom.margin if dom is not None else MarginReport(float(task.constraints.min_singular_value))
    limits = dom.limits if dom is not None else limits
    if outcome.trajectory is not None:
        margin = margin.with_path(outcome.trajectory)
        limits = limits if limits is None else limits.with_path(kin, outcome.trajectory)
    p = Plan(task=task, kin=kin, realizable=outcome.realizable, reason=outcome.reason, detail=outcome.detail,
                start_pose=ends.stops[0], goal_pose=ends.stops[-1], start_ranges=ends.start_ranges,
                goal_ranges=ends.goal_ranges, practical=ends.practical, spaces=sp, waypoints=outcome.waypoints,
                trajectory=outcome.trajectory, timings_s=_own_times(clock.times, reused),
                stages_reused=reused,
                search_expanded=outcome.expanded,
                cross_check=xc, eq41=eq41, constraints=margin, joint_limits=limits, robot=robot,
                timing_limits=tlimits, warnings=plan_warnings(kin, outcome.trajectory, task.start_base_attitude),
                hold=outcome.hold, distribution=None if outcome.hold is None else outcome.hold.distribution,
                collision=cset, collision_check=ccheck, collision_reroutes=reroutes, collision_cells_removed=removed)
    return (p, _checks_later(p, kin, an, memo)) if checks_later else p
