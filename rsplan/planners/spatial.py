"""The spatial planner: the representation-space method of the planar core
on a 3-D grid of end-effector positions.

Stages, each timed in ``timings_s``:

1. model: the spatial chain from the compiled MJCF (rsplan.spatial.chain) and its kind
   (rsplan.spatial.kinds.spatial_kind_of), which the later stages ask how many joints are spare, which
   membership test applies and how the rates are resolved; a model whose hinges are all about z
   is planar and refused (its tasks use the planar keys).
2. spaces: the grid (a cube of ``cells``^3 around the arm's reach), the membership (exact shell
   test for a spherical-wrist arm with a held attitude, certified sampling otherwise: the
   kind's, rsplan.spatial.kinds.SpatialKind.reach), the rotation ball of angle ``base_rotation_deg`` around the
   start attitude and the PGRS over the ball's samples at which the start and the goal are
   themselves reachable (Eq. 20-21). The PGRS is built at the goal's end-effector attitude.
3. search: A* on the PGRS cells, 26-connected, Euclidean cost and heuristic, from the start's
   cell to the goal's.
4. segments: the fewest straight segments along the cell path (greedy: from each point the
   farthest cell of the path whose line is certified), each certified in the continuous PGRS:
   points every quarter cell along it, with the attitude the slerp gives there, reachable at
   every practical base attitude (exact per point with the shell test; for sampled membership,
   the points' cells are PGRS cells, each holding a certificate configuration).
5. integration: rsplan.spatial.path with the quintic per segment, joint rates by the
   generalized Jacobian; a dynamic singularity refuses the path. Where the model has collision
   pairs (rsplan.planners.collision_stage), the lazy reroute: while the integrated path brings a
   pair within the margin, the grid cells around the end-effector where it does (one cell of
   dilation, 26-connected) are blocked and stages 3-5 run again, A* forced and no segment
   certified through a blocked cell, at most MAX_REROUTES times; never around the start's or the
   goal's own cell.
6. decision: the paper planner returns that path; the attitude-aware one keeps it when its
   predicted base rotation stays within the limit (and the roll, pitch, yaw bounds), else, for an
   arm with joints to spare (the kind's ``attitude_modes``), integrates it again with the reaction null-space term
   (``min_base_rotation``), and refuses when that does not keep it either.
7. timing law: for ``law = "limits"``, the path decided on re-timed by TOPP-RA (the same joint path).
8. collision: the trajectory decided on (whichever it is) checked along its whole length; one
   that brings a pair within the margin is refused, naming the pair (and, after reroutes, how
   many times the path was searched again and why that stopped).
"""
from __future__ import annotations

import dataclasses
import heapq
import math
import time
from dataclasses import dataclass, field

import numpy as np

from rsplan.core import rotation
from rsplan.spatial import spaces as ss
from rsplan.spatial.kinds import SpatialKind, spatial_kind_of
from rsplan.core.errors import ModelError, TaskError
from rsplan.spatial.chain import SpatialChain, frames, quat_to_mat, spatial_chain_from_mjmodel
from rsplan.spatial import ik
from rsplan.spatial.path import SpatialTrajectory, integrate, segment_of, segments_through
from rsplan.timing.toppra import JointLimits, joint_limits
from rsplan.spatial.reach import in_shell, wrist_centre
from rsplan.tasks.spatial import SpatialTask
from rsplan.core.errors import SingularityError

from rsplan.core.outcome import REASON_ATTITUDE, REASON_HOLD, REASON_JOINT_LIMIT, REASON_OK, REASON_SINGULAR
from rsplan.core.outcome import REASON_SPATIAL_GOAL as REASON_GOAL
from rsplan.core.outcome import REASON_SPATIAL_GOAL_IK as REASON_GOAL_IK
from rsplan.core.outcome import REASON_SPATIAL_NO_PATH as REASON_NO_PATH
from rsplan.core.outcome import REASON_SPATIAL_START as REASON_START
from rsplan.core.outcome import reason_kind
from rsplan.reports.spatial import plan_report

PATH_STRAIGHT = "straight segments"
PATH_NULL = "straight segments, joint rates in the reaction null space"
PATH_HELD = "joint path holding the base (hold planner)"
ORIENTATION_TOL = math.radians(0.01)  # a goal attitude this close to the start's is the same one (membership)


@dataclass(frozen=True)
class SpatialPlan:
    """The planner's result. ``pgrs`` (nx, ny, nz) bool; ``cell_path`` (k, 3) grid indices;
    ``waypoints`` (m, 3) m and ``waypoint_quats`` (m, 4) or None; ``trajectory`` when realizable
    (or, for the paper planner, whenever integrated)."""

    task: SpatialTask
    chain: SpatialChain
    kind: SpatialKind
    robot: object  # rsplan.model.robot.Robot: the compiled model, its names and conversions
    realizable: bool
    reason: str
    detail: str = ""
    grid: ss.Grid3 | None = None
    spaces_method: str = ""
    pgrs: np.ndarray | None = None
    practical_quats: np.ndarray | None = None
    dropped: int = 0
    start_position: np.ndarray | None = None
    start_ee_quat: np.ndarray | None = None
    cell_path: np.ndarray | None = None
    waypoints: np.ndarray | None = None
    waypoint_quats: np.ndarray | None = None
    trajectory: SpatialTrajectory | None = None
    redundancy: str = "pinv"
    avoid_limits: bool = False  # the null space also pushed the joints away from their range ends
    timing_limits: JointLimits | None = None  # the joints' speed, acceleration, torque limits (rsplan.timing.toppra)
    timings_s: dict = field(default_factory=dict)
    stages_reused: tuple = ()
    hold: object | None = None  # rsplan.hold.spatial_stage.SpatialHoldSearch: what the hold planner tried, when it ran
    choice: str | None = None  # which path the plan's trajectory is (PATH_*), None without one
    choice_why: str = ""  # why that one, in words
    collision: object | None = None  # rsplan.model.collision.CollisionSet: the geom pairs kept clear
    collision_check: object | None = None  # rsplan.planners.collision_stage.PathClearance of the path
    collision_reroutes: int = 0  # searches of the fewest-segment path again around cells where it collided

    pipeline = "spatial"  # which pipeline made it (rsplan.pipeline)

    @property
    def reason_kind(self) -> str | None:
        """"proof", "search" or "condition" for a refusal, None when realizable (rsplan.core.outcome)."""
        return reason_kind(self.reason)

    def report(self) -> dict:
        """The plan's JSON report (rsplan.reports.spatial)."""
        return plan_report(self)

    def predicted(self) -> dict | None:
        """The report's ``predicted`` block, or None without a trajectory."""
        if self.trajectory is None:
            return None
        return attitude_figures(self.trajectory.quat)


def attitude_figures(quats) -> dict:
    """``base_rotation_deg_max`` (from the first attitude), ``final_base_rotation_deg`` and
    ``base_attitude_rpy_deg`` {min, max} of base attitudes (k, 4)."""
    from rsplan.spatial.path import rotation_angle_deg

    rot = rotation_angle_deg(quats, quats[0])
    rpy = rotation.rpy_deg(quats)
    return {"base_rotation_deg_max": float(rot.max()), "final_base_rotation_deg": float(rot[-1]),
            "base_attitude_rpy_deg": {"min": [float(x) for x in rpy.min(axis=0)],
                                      "max": [float(x) for x in rpy.max(axis=0)]}}


def limit_problems(task: SpatialTask, figures: dict, tol_deg: float = 0.0) -> list[str]:
    """The base-limit figures of ``figures`` (attitude_figures') that exceed the task's limits."""
    out = []
    lim = math.degrees(task.rotation_limit) + tol_deg
    if figures["base_rotation_deg_max"] > lim:
        out.append(f"base rotation {figures['base_rotation_deg_max']:.4f} deg > limit {lim:.4f} deg")
    rpy = figures["base_attitude_rpy_deg"]
    for i, axis in enumerate(("roll", "pitch", "yaw")):
        if axis in task.axis_limits:
            lo, hi = (math.degrees(x) for x in task.axis_limits[axis])
            if rpy["min"][i] < lo - tol_deg or rpy["max"][i] > hi + tol_deg:
                out.append(f"base {axis} [{rpy['min'][i]:.4f}, {rpy['max'][i]:.4f}] deg outside "
                           f"[{lo:.4f}, {hi:.4f}] deg")
    return out


def load_chain(task: SpatialTask) -> SpatialChain:
    """The task's spatial chain (see :func:`load_task_model`)."""
    return load_task_model(task)[0]


def load_task_model(task: SpatialTask):
    """(the task's spatial chain, its robot): the model read as every model is (rsplan.model: MJCF
    or URDF as its maker published it, with the task's ``[robot]`` names and locked joints,
    checked for anything that pushes the base from outside); a planar model, or one whose joints
    do not match, is refused."""
    from rsplan.model.checks import check_free_floating
    from rsplan.model.robot import load_robot
    from rsplan.planar.chain import chain_from_mjmodel

    try:
        robot = load_robot(task.model_path, task.robot)
        check_free_floating(robot.model, task.model_path, robot.base)
    except ModelError as exc:
        msg = str(exc)
        raise ModelError(f"{task.source}: model: {msg if msg.startswith(str(task.model_path)) else f'{task.model_path}: {msg}'}") from None
    model = robot.model
    try:
        chain_from_mjmodel(model, robot.base, robot.site)
    except ModelError:
        pass
    else:
        raise TaskError(f"{task.source}: model: {task.model_path.name} is a planar chain (every hinge about z); "
                        "a spatial task ([goal] position_m) needs a spatial model; give the planar keys "
                        "([goal] pose, [limits] base_attitude_deg) for this one")
    try:
        chain = spatial_chain_from_mjmodel(model, robot.base, robot.site)
    except ModelError as exc:
        raise TaskError(f"{task.source}: model: {exc}") from None
    if len(task.start_joints) != chain.n:
        raise TaskError(f"{task.source}: start.joints_deg: {len(task.start_joints)} values for a model of "
                        f"{chain.n} joints")
    if task.sim.controller_model is not None:
        _check_controller_model(task, chain)
    _check_perturbed_bodies(task, model, chain)
    return chain, robot


def _check_perturbed_bodies(task: SpatialTask, model, chain: SpatialChain) -> None:
    """``[sim.perturb]`` and ``[sweep.perturb]`` name bodies of the model, and a sweep's laws keep
    its masses positive: checked here, before any planning, rather than when the run starts."""
    import mujoco

    from rsplan.tasks.sweep import check_against_model

    for label, _ in task.sim.perturb:
        body = label.partition(".")[2]
        if body and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body) <= 0:
            raise TaskError(f"{task.source}: sim.perturb.{label}: no body named {body!r} in the model")
    if task.sweep is not None:
        check_against_model(task.sweep, model, chain.n, centroid_axes=3)


def _check_controller_model(task: SpatialTask, chain: SpatialChain) -> None:
    """``[sim] controller_model`` must be a spatial chain of the model's bodies, joints and site."""
    from rsplan.model.robot import load_robot

    where = f"{task.source}: sim.controller_model: {task.sim.controller_model.name}"
    try:
        r = load_robot(task.sim.controller_model, task.robot)
        other = spatial_chain_from_mjmodel(r.model, r.base, r.site)
    except ModelError as exc:
        raise TaskError(f"{where}: {' '.join(str(exc).split())}") from None
    for what in ("joint_names", "body_names", "site_name"):
        if getattr(other, what) != getattr(chain, what):
            raise TaskError(f"{where}: its {what.replace('_', ' ')} {getattr(other, what)} are not the model's "
                            f"{getattr(chain, what)}")


def _ee_quat(chain, theta, quat) -> np.ndarray:
    from rsplan.core.interrupts import heavy_import

    Rotation = heavy_import("scipy.spatial.transform").Rotation

    return rotation.from_xyzw(Rotation.from_matrix(frames(chain, theta, quat).ee_rot).as_quat())


def _cell_of(grid: ss.Grid3, p) -> tuple | None:
    lo = np.asarray(grid.centre) - np.asarray(grid.size) / 2.0
    idx = np.floor((np.asarray(p, dtype=float) - lo) / grid.cell_size).astype(int)
    if np.any(idx < 0) or np.any(idx >= np.asarray(grid.shape)):
        return None
    return tuple(int(i) for i in idx)


NEIGHBOURS = [(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1) if (i, j, k) != (0, 0, 0)]


def astar3(free: np.ndarray, start: tuple, goal: tuple, cell_size) -> np.ndarray | None:
    """A* on the True cells of ``free`` (nx, ny, nz), 26-connected, Euclidean cost and
    heuristic (in metres, cells of ``cell_size``); the cell path (k, 3) or None."""
    cs = np.asarray(cell_size, dtype=float)
    steps = [(d, float(np.linalg.norm(np.asarray(d) * cs))) for d in NEIGHBOURS]
    g_goal = np.asarray(goal)
    shape = free.shape

    def h(c):
        return float(np.linalg.norm((np.asarray(c) - g_goal) * cs))

    best = {start: 0.0}
    parent = {start: None}
    heap = [(h(start), 0.0, start)]
    closed = set()
    while heap:
        _, g, c = heapq.heappop(heap)
        if c in closed:
            continue
        if c == goal:
            path = [c]
            while parent[path[-1]] is not None:
                path.append(parent[path[-1]])
            return np.array(path[::-1])
        closed.add(c)
        for d, w in steps:
            nb = (c[0] + d[0], c[1] + d[1], c[2] + d[2])
            if not (0 <= nb[0] < shape[0] and 0 <= nb[1] < shape[1] and 0 <= nb[2] < shape[2]) or not free[nb]:
                continue
            ng = g + w
            if ng < best.get(nb, math.inf):
                best[nb] = ng
                parent[nb] = c
                heapq.heappush(heap, (ng + h(nb), ng, nb))
    return None


def _slerp(qa, qb, s) -> np.ndarray:
    u = rotation.log(rotation.mul(qb, rotation.conj(qa)))
    return rotation.mul(rotation.exp(np.asarray(s, dtype=float)[:, None] * u), qa)


class _Certifier:
    """Whether the straight line a -> b (attitudes qa -> qb by slerp, or free) lies in the
    continuous PGRS (module docstring, stage 4). With the exact shell test, point by point at
    every practical base attitude. With sampled membership, a line whose points all fall in
    PGRS cells (each holding a certificate configuration) passes at once; any other is
    certified by inverse kinematics (rsplan.spatial.ik): a joint solution at every practical base
    attitude for every point, followed along the line from the solutions at its start
    (``ik_start``: the practical set's solutions at the task's start), so that a line the sampled
    map misses is not refused. A line with a point in a ``blocked`` cell (:meth:`around`: where
    an earlier path collided) is refused, whichever the membership."""

    def __init__(self, reach, grid: ss.Grid3, pgrs_flat: np.ndarray, quats, ik_start=None):
        self.reach, self.grid, self.pgrs, self.quats = reach, grid, pgrs_flat, quats
        self.spacing = float(np.min(grid.cell_size)) / 4.0
        self.ik_start = ik_start
        self.solved: dict = {} if ik_start is None else {ik_start[0]: ik_start[1]}  # point -> (m, n) solutions
        self.blocked: np.ndarray | None = None  # (total,) bool: cells no certified line enters

    def around(self, blocked: np.ndarray | None) -> None:
        """Certify from now on around the ``blocked`` cells (total,) (None: none), from the start's
        solutions alone, as a search that never saw the lines certified before."""
        self.blocked = blocked
        self.solved = {} if self.ik_start is None else {self.ik_start[0]: self.ik_start[1]}

    def cells(self, pts) -> np.ndarray:
        """(k,) the flat indices of the cells of ``pts`` (k, 3) (Eq. 26, as _cell_of), -1 outside the grid."""
        lo = np.asarray(self.grid.centre) - np.asarray(self.grid.size) / 2.0
        idx = np.floor((pts - lo) / self.grid.cell_size).astype(int)
        inside = np.all((idx >= 0) & (idx < np.asarray(self.grid.shape)), axis=1)
        out = np.full(len(pts), -1, dtype=int)
        out[inside] = np.ravel_multi_index(idx[inside].T, self.grid.shape)
        return out

    def points(self, a, b):
        k = max(8, int(math.ceil(np.linalg.norm(b - a) / self.spacing)) + 1)
        s = np.linspace(0.0, 1.0, k)
        return s, a + s[:, None] * (b - a)

    def point(self, p, q=None) -> bool:
        """Whether the position ``p`` (attitude ``q``, or the rule's) is in the continuous PGRS:
        exact with the shell test, its cell otherwise; False outside the grid."""
        if _cell_of(self.grid, p) is None:
            return False
        if isinstance(self.reach, ss.ShellReach):
            return self.line(p, p, q, q)
        return bool(self.pgrs[np.ravel_multi_index(_cell_of(self.grid, p), self.grid.shape)])

    def line(self, a, b, qa=None, qb=None) -> bool:
        s, pts = self.points(a, b)
        flat = self.cells(pts)
        if self.blocked is not None and bool(self.blocked[flat[flat >= 0]].any()):
            return False
        if isinstance(self.reach, ss.ShellReach):
            R_ee = quat_to_mat(_slerp(qa, qb, s)) if qa is not None else self.reach.R_ee
            W = wrist_centre(self.reach.shell, pts, R_ee @ self.reach.chain.site_rot.T) if qa is not None \
                else self.reach.wrist_points(pts)
            return all(bool(in_shell(self.reach.chain, self.reach.shell, W, quat_to_mat(q)).all()) for q in self.quats)
        if np.any(flat < 0):
            return False
        if bool(self.pgrs[flat].all()):
            return True
        return self._by_ik(s, pts, qa, qb)

    def _by_ik(self, s, pts, qa, qb) -> bool:
        """The line certified by inverse kinematics, point after point (see the class docstring)."""
        theta = self.solved.get(tuple(pts[0]))
        if theta is None:
            return False
        chain = self.reach.chain
        att = quat_to_mat(_slerp(qa, qb, s)) if qa is not None else [None] * len(pts)
        for p, R in zip(pts[1:], att[1:]):
            sol = ik.solve(chain, self.quats, p, R, theta, iterations=ik.ITERATIONS)
            if not sol.ok.all():
                return False
            theta = sol.theta
        self.solved[tuple(pts[-1])] = theta
        return True


def _lapper(times: dict):
    """lap(name): add the time since the last lap (or since now) to ``times[name]``, s."""
    t = [time.perf_counter()]

    def lap(name):
        now = time.perf_counter()
        times[name] = times.get(name, 0.0) + now - t[0]
        t[0] = now

    return lap


SHARED_STAGES = ("model", "spaces", "search", "segments", "integration")  # alike for every planner


@dataclass(frozen=True)
class _Path:
    """Stages 1-5, which every planner of a task computes alike: a refusal (``early``), or the
    integrated fewest-segment path (``segs``, ``traj``) with the plan's fields so far (``base``)
    and, where the model has pairs, its collision check after the reroutes."""

    early: SpatialPlan | None
    base: dict
    held: bool = False
    segs: tuple = ()
    traj: SpatialTrajectory | None = None
    check: object | None = None  # rsplan.planners.collision_stage.PathClearance of ``traj``, where checked
    reroutes: int = 0  # how many times the path was searched again around the cells where it collided
    stopped: str = ""  # why the rerouting stopped with ``traj`` colliding, in words


def plan_spatial(task: SpatialTask, *, progress=None, shared=None) -> SpatialPlan:
    """Plan ``task`` (the module docstring's stages). ``shared``: a rsplan.planners.shared.SharedStages
    holding this task's stages 1-5 (the collision reroute of the fewest-segment path among them)
    from a plan with another planner, reused instead of computed again (the plan is the same; its
    ``stages_reused`` name the stages that ran there, and its ``timings_s`` hold only what it
    computed itself: the null-space integration, ``attitude``, where the attitude-aware decision
    ran one, and ``collision`` where its final path is another than the one checked there; the
    paper planner's decision is not timed)."""
    from rsplan.core import compiled

    say = progress or (lambda *a, **k: None)
    with compiled.compile_notes("spatial", say):
        return _collision_stage(task, *_plan_spatial(task, progress=progress, shared=shared), say)


def _collision_stage(task: SpatialTask, p: SpatialPlan, path: _Path | None, say) -> SpatialPlan:
    """The plan's geom pairs (rsplan.planners.collision_stage) and its path's clearance along the
    whole path: a path that brings a pair within the margin is refused, naming the pair. The
    last word on every trajectory (the null space's and the hold planner's too); the pairs and the
    check of stages 1-5 (``path``, :func:`_clear_route`) are reused where the plan has them, the
    check when the plan's trajectory is the very one checked there."""
    from rsplan.core.outcome import REASON_COLLISION

    if p.robot is None:
        return p
    t0 = time.perf_counter()
    cset = p.collision if p.collision is not None else task_pairs(task, p.robot, p.chain.body_names)
    if not cset.pairs or p.trajectory is None:
        return dataclasses.replace(p, collision=cset)
    times = p.timings_s
    if path is not None and path.check is not None and p.trajectory is path.traj:
        check = path.check
    else:
        say(f"planning: the path's clearance from {len(cset.pairs)} geom pair(s)")
        check = path_clearance(task, p.chain, p.robot, cset, p.trajectory)
        times = dict(times, collision=times.get("collision", 0.0) + time.perf_counter() - t0)
    if check.clear:
        return dataclasses.replace(p, collision=cset, collision_check=check, timings_s=times)
    at = check.first_below_t_s if check.first_below_t_s is not None else check.t_s
    detail = (f"the planned path brings {check.first_below_pair or check.pair} within the margin {cset.margin_m:g} m "
              f"at t = {at:.3f} s (least clearance {check.min_m:.4f} m, {check.pair}, at t = {check.t_s:.3f} s)")
    if path is not None and path.reroutes:
        detail += (f"; the fewest-segment PGRS path searched {path.reroutes} more time(s) around the cells where it "
                   "collided")
    if path is not None and path.stopped:
        detail += f" ({'not searched again: ' if not path.reroutes else 'then '}{path.stopped})"
    return dataclasses.replace(p, realizable=False, reason=REASON_COLLISION, detail=detail, trajectory=None,
                               collision=cset, collision_check=check, timings_s=times)


SHARED_LAPS = SHARED_STAGES + ("collision",)  # and the fewest-segment path's check, where the model has pairs


def _plan_spatial(task: SpatialTask, *, progress=None, shared=None) -> tuple[SpatialPlan, _Path | None]:
    """:func:`plan_spatial` but the final collision check: (the plan, stages 1-5's result or None
    for the hold planner)."""
    say = progress or (lambda *a, **k: None)
    if task.planner == "hold" or task.goal_base_quat is not None:
        return _hold_plan(task, say), None
    memo = None if shared is None else shared.bind(task)
    got = _path_stages(task, say) if memo is None else memo.get("spatial_path", lambda: _path_stages(task, say))
    ran = got.base["timings_s"]  # the stages 1-5 that ran (a refusal stops them early)
    reused = tuple(x for x in SHARED_LAPS if x in ran) if memo is not None and "spatial_path" in memo.reused else ()
    times = {} if reused else dict(ran)
    lap = _lapper(times)

    if got.early is not None and got.early.reason == REASON_JOINT_LIMIT and task.planner == "attitude":
        # the straight path takes a joint past its range: a joint path of the hold planner may not
        base = dict(got.base, task=task, timings_s=times, stages_reused=reused)
        return _hold_stage(task, base, lap, say, f"the fewest-segment PGRS path: {got.early.detail}"), got
    if got.early is not None:
        return dataclasses.replace(got.early, task=task, timings_s=times, stages_reused=reused), got
    base = dict(got.base, task=task, timings_s=times, stages_reused=reused)
    return _law_stage(task, _decide(task, base["chain"], got.held, got.segs, got.traj, base, lap, say), lap, say), got


def _law_stage(task: SpatialTask, p: SpatialPlan, lap, say) -> SpatialPlan:
    """Stage 7, for ``law = "limits"``: the path decided on, re-timed by TOPP-RA under the joint
    limits (rsplan.spatial.timing): the same joint path, so the same base attitude."""
    if task.law != "limits" or p.trajectory is None or p.choice == PATH_HELD:  # a hold path is timed by its stage
        return p
    from rsplan.spatial.timing import SpatialDynamics, limits_trajectory

    say("planning: timing the path by the joint limits (TOPP-RA)")
    dyn = SpatialDynamics(p.robot.model, p.robot.base, p.chain.joint_names)
    try:
        traj = limits_trajectory(p.chain, p.trajectory.segments, task.start_joints, task.start_quat, p.timing_limits,
                                 dyn, task.interval_s, mode=p.redundancy, avoid_limits=p.avoid_limits,
                                 quantum_s=task.sim.timestep_s)
    except SingularityError as exc:
        lap("timing_law")
        return dataclasses.replace(p, realizable=False, reason=REASON_SINGULAR, trajectory=None,
                                   detail=f"timed by the joint limits: {exc}")
    lap("timing_law")
    return dataclasses.replace(p, trajectory=traj)


def _model_stage(task: SpatialTask, times: dict, say):
    """Stage 1: the chain, its robot and kind, the start's end-effector pose, the rates' rule; and
    the plan's fields so far (``base``)."""
    say(f"planning: reading the spatial model {task.model_path.name}")
    chain, robot = load_task_model(task)
    tlimits = joint_limits(robot, chain, task, task.source, required=task.law == "limits")
    f0 = frames(chain, task.start_joints, task.start_quat)
    p_s, q_es = np.asarray(f0.ee_pos, dtype=float), _ee_quat(chain, task.start_joints, task.start_quat)
    held = task.goal_quat is not None
    q_eg = task.goal_quat if held else None
    turn = float(np.linalg.norm(rotation.log(rotation.mul(q_eg, rotation.conj(q_es))))) if held else 0.0
    kind = spatial_kind_of(chain)
    mode = kind.resolve(chain.n, held, task.redundancy)
    avoid = bool(task.avoid_joint_limits and kind.spare_joints(chain.n, held) > 0
                 and np.isfinite(chain.joint_ranges).any())
    problem = kind.null_space_problem(chain.n, held, mode)
    if problem:
        raise TaskError(f"{task.source}: timing.redundancy: {problem}")
    if np.linalg.norm(task.goal_position - p_s) < 1e-6 and turn < ORIENTATION_TOL and task.goal_base_quat is None:
        raise TaskError(f"{task.source}: goal.position_m: the goal is the start's end-effector pose; nothing to plan")
    base = dict(task=task, chain=chain, robot=robot, kind=kind, start_position=p_s, start_ee_quat=q_es, timings_s=times,
                redundancy=mode, avoid_limits=avoid, timing_limits=tlimits)
    return chain, robot, held, q_es, q_eg, turn, kind, mode, avoid, p_s, base


def _path_stages(task: SpatialTask, say) -> _Path:
    """Stages 1-5 of the module docstring, the fewest-segment path kept clear of collisions where
    the model has pairs (:func:`_clear_route`)."""
    times = {}
    lap = _lapper(times)

    chain, robot, held, q_es, q_eg, turn, kind, mode, avoid, p_s, base = _model_stage(task, times, say)
    lap("model")
    say(f"planning: spatial CRS and PGRS on {task.cells}^3 cells")
    sp = _spaces_stage(task, chain, kind, p_s, q_es, q_eg, turn)
    reach, grid, pgrs, prac = sp.reach, sp.grid, sp.pgrs, sp.practical
    lap("spaces")
    base.update(grid=grid, spaces_method=reach.method, pgrs=pgrs.reshape(grid.shape), practical_quats=prac,
                dropped=sp.dropped)
    sampled = isinstance(reach, ss.SampledReach)
    if not len(prac) and sampled:  # a search result: inverse kinematics found no joint solution
        return _Path(SpatialPlan(realizable=False, reason=REASON_GOAL_IK, detail=(
            f"no joint solution reaches the goal at any of the {sp.ball} sampled base attitudes within "
            f"{math.degrees(task.rotation_limit):g} deg of the start, after {ik.RESTARTS} restarts at the start's "
            "attitude (damped least squares within the joint ranges); not a proof that none exists"), **base), base)
    if not len(prac):  # the start is reachable at its own attitude (the ball's centre): the goal is not
        return _Path(SpatialPlan(realizable=False, reason=REASON_GOAL, detail=(
            f"the goal is reachable at none of the {sp.ball} sampled base attitudes within "
            f"{math.degrees(task.rotation_limit):g} deg of the start (Eq. 20 leaves no practical set)"), **base), base)
    cert = _Certifier(reach, grid, pgrs, prac, None if sp.start_theta is None else (tuple(p_s), sp.start_theta))
    start_ok = sampled or cert.point(p_s, q_es if held else None)  # sampled: the practical set's certificates
    goal_ok = sampled or cert.point(task.goal_position, q_eg)
    if not start_ok:
        return _Path(SpatialPlan(realizable=False, reason=REASON_START, **base), base)
    if not goal_ok:
        return _Path(SpatialPlan(realizable=False, reason=REASON_GOAL, detail=(
            "the goal position is not reachable at every practical base attitude with the goal's end-effector "
            f"attitude ({len(prac)} sampled base attitudes, {reach.method} membership)"), **base), base)
    ends = _Ends(chain, mode, avoid, grid, pgrs, p_s, q_es, q_eg)
    got = _route(task, ends, cert, base, say, lap)
    if got.early is not None:
        return got
    # the pairs, once, on the plan's robot model (the final check, _collision_stage, takes them from here)
    cset = task_pairs(task, robot, chain.body_names)
    if not cset.pairs:
        return dataclasses.replace(got, base=dict(got.base, collision=cset))
    return _clear_route(task, ends, cert, got, cset, robot, say, lap)


@dataclass(frozen=True)
class _Ends:
    """What stages 3-5 take from stages 1-2: the chain and its rates' rule (``mode``, ``avoid``),
    the grid and its PGRS (total,), the start's end-effector position and attitude, the goal's
    end-effector attitude (None: free)."""

    chain: SpatialChain
    mode: str
    avoid: bool
    grid: ss.Grid3
    pgrs: np.ndarray
    p_s: np.ndarray
    q_es: np.ndarray
    q_eg: np.ndarray | None

    @property
    def held(self) -> bool:
        return self.q_eg is not None


def _route(task: SpatialTask, ends: _Ends, cert: _Certifier, base: dict, say, lap, blocked=None) -> _Path:
    """Stages 3-5 from the start to the goal: the cell path, its fewest segments, their
    integration, the joint ranges along it; around the ``blocked`` cells (total,) where an earlier
    path collided, when given (the search forced, no line certified through them). ``base`` is
    not changed: the path's fields go on a copy."""
    held, grid, p_s, q_es, q_eg = ends.held, ends.grid, ends.p_s, ends.q_es, ends.q_eg
    base = {k: v for k, v in base.items() if k not in ("cell_path", "waypoints", "waypoint_quats")}
    cert.around(blocked)
    cells = _cell_path(cert, grid, ends.pgrs, p_s, task.goal_position, q_es if held else None, q_eg, say, blocked)
    lap("search")
    if cells is None:
        return _Path(SpatialPlan(realizable=False, reason=REASON_NO_PATH, **base), base)
    centres = np.stack([grid.axis_centres(i)[cells[:, i]] for i in range(3)], axis=1)
    if blocked is not None:  # by the start's and the goal's own cells' centres: a step out of them stays off the blocked
        route = np.concatenate([[p_s], centres, [task.goal_position]])
        route = route[np.r_[True, np.linalg.norm(np.diff(route, axis=0), axis=1) > 1e-9]]
        route[-1] = task.goal_position
    else:
        route = np.concatenate([[p_s], centres[1:-1], [task.goal_position]]) if len(cells) > 1 else np.stack(
            [p_s, task.goal_position])
    waypoints, quats = _fewest_segments(cert, route, q_es, q_eg, held)
    lap("segments")
    if waypoints is None:
        return _Path(SpatialPlan(realizable=False, reason=REASON_NO_PATH, cell_path=cells, detail=(
            "a step between neighbouring cells of the A* path is not certified in the continuous PGRS"
            + (" (off the cells blocked where an earlier path collided)" if blocked is not None else "")), **base), base)
    base = dict(base, cell_path=cells, waypoints=waypoints, waypoint_quats=quats)
    say("planning: integration by the generalized Jacobian")
    segs = segments_through(waypoints, quats, task.segment_duration_s, task.interval_s)
    try:
        traj = integrate(ends.chain, segs, task.start_joints, task.start_quat, task.interval_s, mode=ends.mode,
                         avoid_limits=ends.avoid)
    except SingularityError as exc:
        lap("integration")
        return _Path(SpatialPlan(realizable=False, reason=REASON_SINGULAR, detail=str(exc), **base), base)
    lap("integration")
    stop = _joint_range_problem(ends.chain, traj)
    if stop is not None:
        return _Path(SpatialPlan(realizable=False, reason=REASON_JOINT_LIMIT, detail=stop, **base), base)
    return _Path(None, base, held, segs, traj)


MAX_REROUTES = 40  # searches of the fewest-segment path again, each around the cells where the last collided


def path_clearance(task: SpatialTask, chain: SpatialChain, robot, cset, traj: SpatialTrajectory):
    """The clearance of ``cset``'s pairs along the spatial trajectory ``traj`` (its joint angles
    and predicted base attitude at rsplan.planners.collision_stage.check_times, the centre of mass
    at the origin), certified between the checked configurations: a PathClearance."""
    from rsplan.planners.collision_stage import check_times, check_trajectory

    t = check_times(traj.duration_s, task.interval_s)
    theta, quat = traj.state(t)
    return check_trajectory(robot.model, chain.body_names, cset, t, theta, quat)


def ee_positions(traj: SpatialTrajectory, t) -> np.ndarray:
    """(k, 3) the planned end-effector positions of ``traj`` at times ``t`` (k,), each on its
    segment's straight line (rsplan.spatial.path.SpatialSegment.pose)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    which = segment_of(traj.segments, t)
    out = np.empty((len(t), 3))
    for i, seg in enumerate(traj.segments):
        sel = which == i
        if np.any(sel):
            out[sel] = seg.pose(np.clip(t[sel], seg.t0, seg.t0 + seg.profile.duration_s))[0]
    return out


def blocked_cells(grid: ss.Grid3, positions, ends) -> tuple[np.ndarray, str | None]:
    """(cells (total,) bool, None): the cells holding ``positions`` (k, 3) and their 26
    neighbours (one cell of dilation); or (those, "start" / "goal") when they take in the cell of
    one of ``ends`` = (the start's position, the goal's), which no path can go around."""
    lo = np.asarray(grid.centre) - np.asarray(grid.size) / 2.0
    idx = np.floor((np.asarray(positions, dtype=float).reshape(-1, 3) - lo) / grid.cell_size).astype(int)
    near = (idx[:, None, :] + np.array([(0, 0, 0), *NEIGHBOURS])[None]).reshape(-1, 3)
    near = near[np.all((near >= 0) & (near < np.asarray(grid.shape)), axis=1)]
    out = np.zeros(grid.total, dtype=bool)
    out[np.ravel_multi_index(near.T, grid.shape)] = True
    for name, p in zip(("start", "goal"), ends):
        c = _cell_of(grid, p)
        if c is not None and out[np.ravel_multi_index(c, grid.shape)]:
            return out, name
    return out, None


def _clear_route(task: SpatialTask, ends: _Ends, cert: _Certifier, got: _Path, cset, robot, say, lap) -> _Path:
    """The fewest-segment path kept clear of ``cset``'s pairs (the lazy reroute): while its
    trajectory brings a pair within the margin, the cells around the end-effector's planned
    positions at the times it does (:func:`blocked_cells`) are blocked, and stages 3-5 run again
    around every cell blocked so far (:func:`_route`), at most MAX_REROUTES times. The rerouting
    stops, keeping the last integrated path, when the cells to block take in the start's or the
    goal's, add none, or the search around them refuses. The path returned carries its check,
    the reroutes (also in its ``base``, as ``collision_reroutes``) and, when it collides, why the
    rerouting stopped."""
    reroutes, blocked = 0, np.zeros(ends.grid.total, dtype=bool)
    say(f"planning: the path's clearance from {len(cset.pairs)} geom pair(s)")
    while True:
        check = path_clearance(task, ends.chain, robot, cset, got.traj)
        lap("collision")
        stopped = ""
        if check.clear:
            break
        if reroutes >= MAX_REROUTES:
            stopped = f"the limit of {MAX_REROUTES} searches reached"
            break
        more, end = blocked_cells(ends.grid, ee_positions(got.traj, check.below_t_s or (check.t_s,)),
                                  (ends.p_s, task.goal_position))
        if end is not None:
            stopped = f"the cells around the end-effector where it collides take in the {end}'s cell"
            break
        if not (more & ~blocked).any():
            stopped = "every cell around the end-effector where it collides is blocked already"
            break
        blocked = blocked | more
        reroutes += 1
        say(f"planning: the path searched again around {int(blocked.sum())} cells where it collided ({reroutes})")
        new = _route(task, ends, cert, got.base, say, lap, blocked)
        if new.early is not None:
            stopped = (f"around the {int(blocked.sum())} cells blocked, {new.early.reason}"
                       + (f" ({new.early.detail})" if new.early.detail else ""))
            break
        got = new
    base = dict(got.base, collision=cset, collision_reroutes=reroutes)
    return dataclasses.replace(got, base=base, check=check, reroutes=reroutes, stopped=stopped)


def _cell_path(cert: _Certifier, grid: ss.Grid3, pgrs, start, goal, q_start, q_goal, say,
               blocked=None) -> np.ndarray | None:
    """Stage 3: the cells (k, 3) from the start's to the goal's: the two alone when the straight
    line is certified (no search needed), else A* on the PGRS cells; None when there is no path.
    With ``blocked`` cells (total,), A* on the PGRS cells less them, whatever the straight line."""
    sc, gc = _cell_of(grid, start), _cell_of(grid, goal)
    if blocked is None and cert.line(start, goal, q_start, q_goal):
        return np.array([sc, gc])
    say("planning: A* on the spatial PGRS (26-connected)")
    free = (pgrs if blocked is None else pgrs & ~blocked).reshape(grid.shape).copy()
    free[sc] = free[gc] = True  # the start's and the goal's own cells (each in the PGRS as a point)
    return astar3(free, sc, gc, grid.cell_size)


def _joint_range_problem(chain: SpatialChain, traj: SpatialTrajectory) -> str | None:
    """Where the path takes a joint past its MJCF range (the joint stop MuJoCo would enforce), in words."""
    lo, hi = chain.joint_ranges[:, 0], chain.joint_ranges[:, 1]
    bad = (traj.theta < lo) | (traj.theta > hi)
    if not bad.any():
        return None
    k, j = np.argwhere(bad)[0]
    return (f"joint {chain.joint_names[j]!r} reaches {math.degrees(traj.theta[k, j]):.2f} deg at t = {traj.t[k]:.2f} s, "
            f"outside [{math.degrees(lo[j]):.1f}, {math.degrees(hi[j]):.1f}] deg")


def within_axis_limits(task: SpatialTask, ball: ss.RotationBall) -> ss.RotationBall:
    """The ball's samples whose roll, pitch and yaw lie within the task's bounds (the practical
    set is the ball intersected with them, as the planar range is with the deflection limit)."""
    if not task.axis_limits:
        return ball
    rpy = np.radians(rotation.rpy_deg(ball.quats))
    keep = np.ones(len(ball.quats), dtype=bool)
    for i, axis in enumerate(("roll", "pitch", "yaw")):
        if axis in task.axis_limits:
            lo, hi = task.axis_limits[axis]
            keep &= (rpy[:, i] >= lo) & (rpy[:, i] <= hi)
    return dataclasses.replace(ball, quats=ball.quats[keep])


@dataclass(frozen=True)
class _Spaces:
    """Stage 2's result: the membership, the grid, PGRS (total,), the practical base attitudes
    (m, 4), how many ball samples Eq. 20 dropped, the ball's size, and for sampled membership
    the start's joint solutions at the practical attitudes (m, n), else None."""

    reach: object
    grid: ss.Grid3
    pgrs: np.ndarray
    practical: np.ndarray
    dropped: int
    ball: int
    start_theta: np.ndarray | None = None


def _check_spaces_budget(task: SpatialTask, kind: SpatialKind, chain, held: bool) -> None:
    """The spaces stage's work within rsplan.core.budget, before any of it: the ball's attitudes,
    and the membership tests they multiply (exact: cells^3 each; sampled: the samples each)."""
    from rsplan.core import budget

    ball = budget.ball_size(task.ball_axes, task.ball_levels)
    if ball > budget.MAX_BALL:
        raise TaskError(f"{task.source}: grid.ball_axes: " + budget.over(
            "the rotation ball's attitudes (ball_axes, ball_levels)", ball, budget.MAX_BALL))
    from rsplan.spatial.kinds import SpatialShell

    if not (isinstance(kind, SpatialShell) and held):  # the kind's rule (rsplan.spatial.kinds): sampled membership
        work, what, cap, key = ball * task.samples, "sampled membership tests (samples x ball attitudes)", \
            budget.MAX_SAMPLED_TESTS, "grid.samples"
    else:
        work, what, cap, key = ball * task.cells ** 3, "membership tests (cells^3 x ball attitudes)", \
            budget.MAX_SHELL_TESTS, "grid.cells"
    if work > cap:
        raise TaskError(f"{task.source}: {key}: " + budget.over(what, work, cap))


def _spaces_stage(task: SpatialTask, chain, kind: SpatialKind, p_s, q_es, q_eg, turn: float) -> _Spaces:
    """Stage 2. With sampled membership Eq. 20's filter is decided by inverse kinematics (a joint
    solution for the start and one for the goal at each ball attitude: rsplan.spatial.ik), so
    that the sampled map, which misses cells, never refuses a reachable start or goal; the map
    gives the PGRS cells the search runs on."""
    held = q_eg is not None
    _check_spaces_budget(task, kind, chain, held)
    reach = kind.reach(chain, quat_to_mat(q_eg) if held else "free", samples=task.samples)
    if isinstance(reach, ss.SampledReach) and held and turn > ORIENTATION_TOL:
        rpy = rotation.rpy_deg(q_es)
        raise TaskError(f"{task.source}: goal.orientation_rpy_deg: this arm's reach is sampled for one end-effector "
                        f"attitude, and the goal's turns it by {math.degrees(turn):.3f} deg from the start's; give "
                        f"the start's [{rpy[0]:.4f}, {rpy[1]:.4f}, {rpy[2]:.4f}] or orientation = \"free\"")
    grid = ss.workspace_grid(chain, task.start_quat, cells=task.cells)
    ball = within_axis_limits(task, ss.rotation_ball(task.start_quat, task.rotation_limit, axes=task.ball_axes,
                                                      levels=task.ball_levels))
    if isinstance(reach, ss.SampledReach):
        R_s, R_g = (quat_to_mat(q_es), quat_to_mat(q_eg)) if held else (None, None)
        start = ik.reach_over(chain, ball.quats, p_s, R_s, task.start_joints)
        goal = ik.reach_over(chain, ball.quats, task.goal_position, R_g, task.start_joints)
        keep = start.ok & goal.ok
        prac = ball.quats[keep]
        pgrs = reach.intersection(grid, prac) if len(prac) else np.zeros(grid.total, dtype=bool)
        return _Spaces(reach, grid, pgrs, prac, int((~keep).sum()), len(ball.quats), start.theta[keep])
    pts = np.stack([p_s, task.goal_position])
    if held and isinstance(reach, ss.ShellReach) and turn > ORIENTATION_TOL:
        # the start is reachable with its own attitude, not necessarily with the goal's: Eq. 20's
        # filter on the goal only, the start checked at its own attitude afterwards
        pts = pts[1:]
    pgrs, prac, dropped = ss.pgrs_of(reach, grid, ball, pts)
    return _Spaces(reach, grid, pgrs, prac, dropped, len(ball.quats))


def _decide(task: SpatialTask, chain, held: bool, segs, traj: SpatialTrajectory, base: dict, lap, say) -> SpatialPlan:
    """Stage 6: the planner's decision on the integrated path's base rotation."""
    if task.planner == "paper":
        return SpatialPlan(realizable=True, reason=REASON_OK, trajectory=traj, choice=PATH_STRAIGHT,
                           choice_why="the paper's planner (section III) executes the fewest-segment PGRS path as it is",
                           **base)
    if not limit_problems(task, attitude_figures(traj.quat)):
        return SpatialPlan(realizable=True, reason=REASON_OK, trajectory=traj, choice=PATH_STRAIGHT,
                           choice_why="its predicted base rotation stays within the limits", **base)
    tried = [base["redundancy"]]
    for mode in base["kind"].attitude_modes(chain.n, held, base["redundancy"]):  # joints to spare: the null space
        say(f"planning: the reaction null space ({mode})")
        try:
            quiet = integrate(chain, segs, task.start_joints, task.start_quat, task.interval_s, mode=mode,
                              avoid_limits=base["avoid_limits"])
        except SingularityError:
            quiet = None
        lap("attitude")
        if quiet is None:
            tried.append(f"{mode}: a dynamic singularity on the path")
            continue
        why = limit_problems(task, attitude_figures(quiet.quat)) or [_joint_range_problem(chain, quiet)]
        if why == [None]:
            base["redundancy"] = mode
            return SpatialPlan(realizable=True, reason=REASON_OK, trajectory=quiet, choice=PATH_NULL,
                               choice_why=(f"the straight path by {tried[0]} turns the base past the limit; with "
                                           f"{mode} it stays within"), **base)
        tried.append(f"{mode}: " + "; ".join(why))
    tried[0] = f"{tried[0]}: " + "; ".join(limit_problems(task, attitude_figures(traj.quat)))
    straight = f"the fewest-segment PGRS path, joint rates by {'; then by '.join(tried)}"
    return _hold_stage(task, dict(base, waypoints=base.get("waypoints"), waypoint_quats=base.get("waypoint_quats")),
                       lap, say, straight)


def _bracket_map(chain):
    from rsplan.hold.spatial_brackets import spatial_bracket_map

    return spatial_bracket_map(chain)


def _hold_plan(task: SpatialTask, say) -> SpatialPlan:
    """``planner = "hold"``, or a goal base attitude: stage 1, then the hold planner."""
    times = {}
    lap = _lapper(times)

    base = _model_stage(task, times, say)[-1]
    lap("model")
    return _hold_stage(task, base, lap, say, None)


def task_pairs(task: SpatialTask, robot, chain_names):
    """The geom pairs ``task`` keeps clear on ``robot``'s model (rsplan.planners.collision_stage.
    collision_set with the task's ``[collision]``): one reading for the reroute, the hold planner's
    constraint and the final check."""
    from rsplan.planners.collision_stage import collision_set, fused_bodies
    from rsplan.tasks.collision import CollisionSpec

    return collision_set(robot.model, chain_names, getattr(task, "collision", None) or CollisionSpec(), task.source,
                         planar=False, fused=fused_bodies(getattr(robot, "conversions", ())))


def _hold_clearance(task: SpatialTask, base: dict) -> tuple:
    """(the plan's pairs, or None without a robot; the collision margin as a constraint of the hold
    planner, rsplan.hold.clearance, or None without pairs to measure). The pairs are the ones
    :func:`_collision_stage` certifies afterwards: it takes them from the plan."""
    from rsplan.hold.clearance import spatial_clearance

    robot, names = base.get("robot"), base["chain"].body_names
    if robot is None:
        return None, None
    cset = base.get("collision") or task_pairs(task, robot, names)
    return cset, (spatial_clearance(robot.model, names, cset) if cset.pairs else None)


def _hold_stage(task: SpatialTask, base: dict, lap, say, straight: str | None) -> SpatialPlan:
    """The hold planner (rsplan.hold.spatial_stage): its path timed by the task's law, or the
    refusal. ``straight``: what the straight path and the null space did, when they ran first."""
    from rsplan.hold import spatial_stage as hs

    chain = base["chain"]
    say("planning: a joint path that holds the base (the hold planner)")
    cset, clearance = _hold_clearance(task, base)
    if cset is not None:
        base = dict(base, collision=cset)
    found = hs.hold_search(task, chain, bracket_map=_bracket_map, say=say, clearance=clearance)
    lap("hold")
    if found.path is None:
        if straight is None:
            return SpatialPlan(realizable=False, reason=found.reason, detail=found.detail, hold=found.search, **base)
        detail = f"{straight}; then {found.search.summary()}: {found.reason} ({found.detail})" if \
            found.reason != REASON_HOLD else f"{straight}; nor did {found.detail}"
        first = REASON_JOINT_LIMIT if straight.startswith("the fewest-segment PGRS path:") else REASON_ATTITUDE
        return SpatialPlan(realizable=False, reason=first if found.reason == REASON_HOLD else found.reason,
                           detail=detail, hold=found.search, **base)
    dyn = None
    if task.law == "limits":
        from rsplan.spatial.timing import SpatialDynamics

        say("planning: timing the hold path by the joint limits (TOPP-RA)")
        dyn = SpatialDynamics(base["robot"].model, base["robot"].base, chain.joint_names)
    traj = hs.timed(task, chain, found.path, base["timing_limits"], dyn)
    lap("timing_law" if task.law == "limits" else "hold")
    why = ("the base held within the limits by a joint path, the end-effector off straight lines"
           + (f" ({straight})" if straight else "")) if getattr(task, "goal_base_quat", None) is None else \
        "the base turned to the goal's attitude by arm motion alone, the end-effector off straight lines"
    base = dict(base, waypoints=hs.waypoints_of(chain, found.path), waypoint_quats=None, redundancy="hold")
    return SpatialPlan(realizable=True, reason=REASON_OK, trajectory=traj, hold=found.search, choice=PATH_HELD,
                       choice_why=why, detail=why, **base)


def _fewest_segments(cert: _Certifier, route, q_es, q_eg, held: bool):
    """The fewest straight certified segments along ``route`` (k, 3): (waypoints, their
    end-effector attitudes by the slerp over the route's length, or None), or (None, None) when
    a step of the route itself is not certified."""
    lengths = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(route, axis=0), axis=1))])
    last = len(route) - 1

    def att(i):
        if not held:
            return None
        frac = lengths[i] / lengths[-1] if lengths[-1] > 0 else float(i == last)  # a pure turn: at the end
        return _slerp(q_es, q_eg, np.array([frac]))[0]

    keep = [0]
    i = 0
    while i < last:
        j = last
        while j > i and not cert.line(route[i], route[j], att(i), att(j)):
            j -= 1
        if j == i:
            return None, None
        keep.append(j)
        i = j
    wp = route[keep]
    return wp, (np.stack([att(k) for k in keep]) if held else None)
