"""From a task to a realizability verdict (Eq. 23) and a timed path.

Stages: model (MJCF -> VM), ranges (Eq. 31, Eq. 20), spaces (CRS stack -> MRS, GRS, PGRS),
search (A* legs through the via poses), segments (fewest straight segments, continuous check),
timing (quintic per segment) and integration (theta(t), Psi0(t)).

An unrealizable task is a normal result: ``Plan.realizable`` is False and ``Plan.reason`` says
why. Errors (bad model, bad task) raise.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .attitude import Annulus, annulus, base_attitude_ranges, pgrs_margin, practical_range, segment_in_pgrs
from .grid import GridSpec
from .kinematics import Kinematics, forward, make_kinematics
from .model import Chain, chain_from_mjmodel, load_mjmodel
from .search import fewest_segments, psi_scale, search_leg
from .spaces import Spaces, spaces
from .task import Task
from .timing import quintic
from .trajectory import JointLimitError, Segment, SingularityError, Trajectory, integrate

# Reasons, stable strings that reports and suites compare against.
REASON_OK = "realizable"
REASON_START_MRS = "start outside MRS"
REASON_GOAL_MRS = "goal outside MRS"
REASON_EMPTY_RANGE = "empty practical range"
REASON_START_PGRS = "start outside PGRS"
REASON_GOAL_PGRS = "goal outside PGRS"
REASON_VIA_PGRS = "via pose outside PGRS"
REASON_NO_PATH = "no connected path in PGRS"
REASON_SINGULAR = "dynamic singularity on the path"
REASON_ATTITUDE = "every PGRS path leaves the base limit"
REASON_BUDGET = "attitude-aware search budget exhausted"
REASON_START_SIGMA = "start below the singular-value margin"
REASON_GOAL_SIGMA = "goal below the singular-value margin"
REASON_VIA_SIGMA = "via pose below the singular-value margin"
REASON_SIGMA_PATH = "the path leaves the singular-value margin"
REASON_START_LIMITS = "start outside the joint limits"
REASON_GOAL_LIMITS = "goal outside the joint limits"
REASON_VIA_LIMITS = "via pose outside the joint limits"
REASON_JOINT_LIMIT = "a joint leaves its range on the path"


@dataclass(frozen=True)
class Plan:
    """The planner's result.

    Attributes:
      task: the task planned.
      kin: kinematics of the planning model.
      realizable: Eq. 23's verdict; reason: why (one of the REASON_* strings, plus detail).
      start_pose, goal_pose: (3,) exact poses, rad for Psi_e.
      start_ranges, goal_ranges: base-attitude ranges (Eq. 31), rad.
      practical: (lo, hi) rad (Eq. 20), or None.
      spaces: the rasterized MRS, GRS and PGRS, or None when not computed.
      waypoints: (k, 3) corners of the path, or None.
      trajectory: the integrated trajectory, or None.
      timings_s: wall time of each stage.
      search_expanded: cells expanded by A* over all legs.
      constraints: what the task's [constraints] did (rsplan.constraints): the singular-value
        margin asked for, the cells it removed, and the margin the trajectory kept.
      joint_limits: for a model with limited joints (rsplan.limits): the ranges, the rule, the
        cells removed, the membership check and its miss rate, and the margin the trajectory
        kept to the ends of the ranges; None when no joint is limited.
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
    search_expanded: int = 0
    detail: str = ""
    cross_check: dict | None = None
    eq41: dict | None = None
    constraints: dict | None = None
    joint_limits: dict | None = None


class _Clock:
    def __init__(self):
        self.times: dict[str, float] = {}
        self._t = time.perf_counter()

    def lap(self, name: str):
        now = time.perf_counter()
        self.times[name] = self.times.get(name, 0.0) + (now - self._t)
        self._t = now


def load_task_model(task: Task) -> Chain:
    """The task's chain; a model that does not compile or has the wrong shape is a bad task
    input, reported as one line that names the task file, its ``model`` key and the model file."""
    from .errors import ModelError

    try:
        return chain_from_mjmodel(load_mjmodel(task.model_path))
    except ModelError as exc:
        msg = str(exc)
        if not msg.startswith(str(task.model_path)):
            msg = f"{task.model_path}: {msg}"
        raise ModelError(f"{task.source}: model: {msg}") from None


def check_task_against_model(task: Task, chain: Chain):
    from .errors import TaskError

    if len(task.start_joints) != chain.n:
        raise TaskError(f"{task.source}: start.joints_deg: expected {chain.n} values for model "
                        f"{task.model_path.name} ({', '.join(chain.joint_names)}), got {len(task.start_joints)}")


def _check_in_grid(task: Task, grid: GridSpec, pose, what: str):
    from .errors import TaskError

    if not grid.contains(pose):
        half = np.asarray(grid.size) / 2
        raise TaskError(f"{task.source}: grid.size: the {what} pose "
                        f"[{pose[0]:.4f} m, {pose[1]:.4f} m, {np.degrees(pose[2]):.4f} deg] lies outside the grid "
                        f"(+-{half[0]:g} m, +-{half[1]:g} m, +-{np.degrees(half[2]):.4f} deg); enlarge [grid] size")


CROSS_CHECK_SAMPLES_PER_JOINT = 40
CROSS_CHECK_SAMPLE_BUDGET = 40 ** 3  # joint-space samples of the Step 3 cross-check


def cross_check_samples_per_joint(n: int) -> int:
    """Samples per joint of the Step 3 cross-check: 40 (the paper's 3 joints: 64000 poses), fewer
    for longer chains so that samples_per_joint ** n stays within CROSS_CHECK_SAMPLE_BUDGET
    (4 joints: 15, 6 joints: 6); the report says how many were used."""
    k = CROSS_CHECK_SAMPLES_PER_JOINT
    while k > 2 and k ** n > CROSS_CHECK_SAMPLE_BUDGET:
        k -= 1
    return k


def cross_check(grid: GridSpec, kin: Kinematics, an: Annulus, psi0: float,
                samples_per_joint: int | None = None) -> dict:
    """CRS(psi0) three ways: exact at cell centres, the paper's any-pose rule, and the paper's
    Step 3 joint-space sampling; with the cells where they disagree (reported, not hidden)."""
    from .spaces import crs, crs_any_pose, crs_sampled

    if samples_per_joint is None:
        samples_per_joint = cross_check_samples_per_joint(kin.n)
    exact = crs(grid, an, psi0)
    any_pose = crs_any_pose(grid, an, psi0)
    sampled = crs_sampled(grid, kin, psi0, samples_per_joint)
    return {
        "base_attitude_deg": float(np.degrees(psi0)),
        "samples_per_joint": int(samples_per_joint),
        "exact_cells": int(exact.sum()),
        "any_pose_cells": int(any_pose.sum()),
        "sampled_cells": int(sampled.sum()),
        "sampled_missing_exact": int((exact & ~sampled).sum()),
        "sampled_outside_exact": int((sampled & ~exact).sum()),
        "exact_outside_any_pose": int((exact & ~any_pose).sum()),
        "sampled_outside_any_pose": int((sampled & ~any_pose).sum()),
    }


def plan(task: Task, *, compute_spaces: bool = True, with_cross_check: bool = True) -> Plan:
    """Plan ``task`` (Eq. 20-23, §III, Eq. 35-55)."""
    clock = _Clock()
    chain = load_task_model(task)
    check_task_against_model(task, chain)
    kin = make_kinematics(chain, redundancy=task.timing.redundancy)
    an = annulus(kin)
    clock.lap("model")

    start = forward(kin, task.start_joints, task.start_base_attitude)
    goal = np.asarray(task.goal_pose, dtype=float)
    grid = task.grid
    _check_in_grid(task, grid, start, "start")
    _check_in_grid(task, grid, goal, "goal")
    for i, v in enumerate(task.via):
        _check_in_grid(task, grid, v, f"via {i + 1}")
    s_ranges = base_attitude_ranges(an, start)
    g_ranges = base_attitude_ranges(an, goal)
    practical = None
    if s_ranges and g_ranges:
        practical = practical_range(s_ranges, g_ranges, task.limits, task.start_base_attitude)
    clock.lap("ranges")

    base = dict(task=task, kin=kin, start_pose=start, goal_pose=goal, start_ranges=s_ranges,
                goal_ranges=g_ranges, practical=practical)

    sp = spaces(grid, an, practical) if compute_spaces else None
    clock.lap("spaces")
    xc = cross_check(grid, kin, an, task.start_base_attitude) if with_cross_check else None
    clock.lap("cross_check")

    sigma_req = float(task.constraints.min_singular_value)
    cons: dict = {"min_singular_value": sigma_req}
    lim = _limits_block(kin) if chain.joint_ranges is not None else None
    if lim is not None and with_cross_check:
        lim["membership"] = _limits_cross_check(grid, kin, an, task.start_base_attitude)
        clock.lap("cross_check")

    def verdict(ok: bool, reason: str, **kw) -> Plan:
        traj_ = kw.get("trajectory")
        if traj_ is not None:
            i = int(np.argmin(traj_.sigma_min))
            cons.update(path_min_singular_value=float(traj_.sigma_min[i]), t_of_path_min_s=float(traj_.t[i]),
                        margin_kept=float(traj_.sigma_min[i] - sigma_req))
            if lim is not None:
                lim.update(_path_limit_margin(kin, traj_))
        return Plan(realizable=ok, reason=reason, spaces=sp, timings_s=dict(clock.times),
                    cross_check=xc, constraints=dict(cons), joint_limits=None if lim is None else dict(lim),
                    **base, **kw)

    if not s_ranges:
        return verdict(False, REASON_START_MRS)
    if not g_ranges:
        return verdict(False, REASON_GOAL_MRS)
    if practical is None:
        return verdict(False, REASON_EMPTY_RANGE,
                       detail="start range, goal range and the allowed deflection share no interval "
                              "containing the start's base attitude")
    if lim is not None:
        from .limits import margin_to_limits, ranges_of

        m0 = margin_to_limits(ranges_of(kin), task.start_joints)
        lim["start_margin_deg"] = float(np.degrees(m0.min()))
        if m0.min() < 0:
            j = int(np.argmin(m0))
            return verdict(False, REASON_START_LIMITS,
                           detail=f"joint {j + 1} ('{chain.joint_names[j]}') starts at "
                                  f"{np.degrees(task.start_joints[j]):.4f} deg, outside its range "
                                  f"[{np.degrees(chain.joint_ranges[j, 0]):.4f}, "
                                  f"{np.degrees(chain.joint_ranges[j, 1]):.4f}] deg")
    lo, hi = practical
    margins = pgrs_margin(an, np.array([start, goal]), lo, hi)
    if margins[0] < 0:
        return verdict(False, REASON_START_PGRS)
    if margins[1] < 0:
        return verdict(False, REASON_GOAL_PGRS)
    for i, v in enumerate(task.via):
        if pgrs_margin(an, v, lo, hi) < 0:
            return verdict(False, REASON_VIA_PGRS, detail=f"via pose {i + 1}")

    free = sp.pgrs if sp is not None else spaces(grid, an, practical).pgrs
    stops = [start, *task.via, goal]
    cell_checked = False
    if sigma_req > 0:
        found = _singular_margin(kin, grid, free, task, stops, practical, sp, sigma_req, cons)
        clock.lap("constraints")
        if isinstance(found, tuple):
            return verdict(False, found[0], detail=found[1])
        free, cell_checked = found, cons["applied_to_grid"]
    if lim is not None:
        found = _limit_domain(kin, grid, free, task, stops, practical, sp, lim)
        clock.lap("joint_limits")
        if isinstance(found, tuple):
            return verdict(False, found[0], detail=found[1])
        free, cell_checked = found, cell_checked or lim["applied_to_grid"]
    waypoints, expanded = _paper_path(grid, free, an, stops, practical, clock, cell_checked=cell_checked)
    if waypoints is None:
        return verdict(False, REASON_NO_PATH, search_expanded=expanded)
    singular = limit_hit = None
    try:
        traj = _timed(kin, task, waypoints)
    except SingularityError as exc:
        singular = exc
        traj = None
    except JointLimitError as exc:
        limit_hit = exc
        traj = None
    clock.lap("integration")
    eq41 = None
    if task.planner == "paper" and traj is not None and not _inside(traj, practical):
        # Eq. 41: the paper's lever, a5, on the path this planner returns; it cannot move the
        # base (rsplan.drift), and the report says so.
        from .drift import eq41_search

        eq41 = eq41_search(kin, waypoints, task.start_joints, task.start_base_attitude, practical,
                           duration_s=task.timing.segment_duration_s, interval_s=task.timing.interval_s)
        base["eq41"] = eq41
        clock.lap("eq41")
    keeps = traj is not None and _keeps_margin(traj, sigma_req)
    if task.planner == "paper":
        if singular is not None:
            return verdict(False, REASON_SINGULAR, detail=str(singular), waypoints=waypoints,
                           search_expanded=expanded)
        if limit_hit is not None:
            return verdict(False, REASON_JOINT_LIMIT, detail=str(limit_hit), waypoints=waypoints,
                           search_expanded=expanded)
        if not keeps:
            return verdict(False, REASON_SIGMA_PATH, detail=_margin_detail(traj, sigma_req),
                           waypoints=waypoints, search_expanded=expanded)
        return verdict(True, REASON_OK, waypoints=waypoints, trajectory=traj, search_expanded=expanded)

    # Attitude-aware planner: the shortest PGRS path is the answer when it already keeps the
    # predicted base attitude inside the practical range (and meets no dynamic singularity);
    # otherwise search for one that does.
    if traj is not None and task.objective == "length" and _inside(traj, practical) and keeps:
        return verdict(True, REASON_OK, waypoints=waypoints, trajectory=traj,
                       search_expanded=expanded, detail="the shortest PGRS path keeps the base inside its limits")
    from .attitude_search import SearchBudgetExceeded

    try:
        found = _attitude_path(kin, grid, free, an, task, stops, practical, clock, sigma_req=sigma_req)
    except SearchBudgetExceeded as exc:
        return verdict(False, REASON_BUDGET, search_expanded=expanded + exc.expanded,
                       detail=f"{exc}; no verdict on whether a path keeps the base inside "
                              f"[{np.degrees(lo):.4f}, {np.degrees(hi):.4f}] deg")
    if found is None and limit_hit is not None:
        return verdict(False, REASON_JOINT_LIMIT, search_expanded=expanded,
                       detail=f"the shortest PGRS path: {limit_hit}; no attitude-aware path found that "
                              "keeps the joints inside their ranges and the base inside its limits")
    if found is None:
        why = (f"the shortest PGRS path meets a {singular}; " if singular is not None else "")
        margin_only = singular is None and traj is not None and _inside(traj, practical) and not keeps
        if margin_only:
            return verdict(False, REASON_SIGMA_PATH, search_expanded=expanded,
                           detail=f"the shortest PGRS path: {_margin_detail(traj, sigma_req)}; no path found "
                                  f"that keeps sigma_min(J_g) >= {sigma_req:g} and the base inside "
                                  f"[{np.degrees(lo):.4f}, {np.degrees(hi):.4f}] deg")
        return verdict(False, REASON_ATTITUDE if singular is None else REASON_SINGULAR,
                       search_expanded=expanded,
                       detail=why + f"no path found with the predicted base attitude inside "
                                    f"[{np.degrees(lo):.4f}, {np.degrees(hi):.4f}] deg"
                              + (f" and sigma_min(J_g) >= {sigma_req:g}" if sigma_req > 0 else ""))
    if singular is not None:
        waypoints, traj, exp2 = found
        return verdict(True, REASON_OK, waypoints=waypoints, trajectory=traj,
                       search_expanded=expanded + exp2,
                       detail=f"the shortest PGRS path meets a {singular}; this path avoids it")
    waypoints, traj, exp2 = found
    return verdict(True, REASON_OK, waypoints=waypoints, trajectory=traj,
                   search_expanded=expanded + exp2)


def _inside(traj: Trajectory, bounds) -> bool:
    return bool(traj.psi0.min() >= bounds[0] - 1e-12 and traj.psi0.max() <= bounds[1] + 1e-12)


def _keeps_margin(traj: Trajectory, sigma_req: float) -> bool:
    """The trajectory's samples keep sigma_min(J_g) >= sigma_req (always, when it is off)."""
    return sigma_req <= 0 or bool(traj.sigma_min.min() >= sigma_req)


def _margin_detail(traj: Trajectory, sigma_req: float) -> str:
    i = int(np.argmin(traj.sigma_min))
    return (f"smallest singular value of J_g {traj.sigma_min[i]:.4g} at t = {traj.t[i]:.3f} s, "
            f"below the margin {sigma_req:g}")


def _singular_margin(kin, grid, free, task, stops, practical, sp, sigma_req, cons):
    """[constraints] min_singular_value (rsplan.constraints): the start configuration exactly,
    then for 3 joints the goal and via poses and the PGRS cells on the start's elbow branch at
    every attitude sample of the practical range. Returns the free space left, or
    (reason, detail) when the start, goal or a via pose breaks the margin."""
    from .constraints import GRID_RULE, PATH_RULE, apply_singular_margin, pose_sigma_min, sigma_min_of
    from .ik import elbow_of

    s0 = float(sigma_min_of(kin, task.start_joints, task.start_base_attitude))
    cons["start_singular_value"] = s0
    if s0 < sigma_req:
        return (REASON_START_SIGMA, f"smallest singular value of J_g at the start {s0:.4g} < {sigma_req:g}")
    attitudes = sp.practical_attitudes if sp is not None else grid.base_attitudes(*practical)
    grid_rule = kin.n == 3
    cons.update(applied_to_grid=grid_rule, rule=GRID_RULE if grid_rule else PATH_RULE.format(n=kin.n))
    if grid_rule:
        elbow = float(elbow_of(kin, task.start_joints))
        cons["elbow"] = elbow
        for what, reason, pose in [("goal", REASON_GOAL_SIGMA, stops[-1])] + [
                (f"via pose {i + 1}", REASON_VIA_SIGMA, v) for i, v in enumerate(stops[1:-1])]:
            sg = float(pose_sigma_min(kin, pose, attitudes, elbow)[0])
            cons[f"{what.replace(' ', '_')}_singular_value_min"] = sg
            if sg < sigma_req:
                return (reason, f"smallest singular value of J_g at the {what} {sg:.4g} < {sigma_req:g} "
                                "(start's elbow branch, over the practical range)")
    res = apply_singular_margin(kin, grid, free, attitudes, sigma_req, task.start_joints)
    cons["cells_removed"] = res.removed
    return res.free


def _limits_block(kin) -> dict:
    from .limits import LIMITS_GRID_RULE, LIMITS_PATH_RULE

    r = kin.chain.joint_ranges
    return {"ranges_deg": [None if not np.isfinite(lo) else [float(np.degrees(lo)), float(np.degrees(hi))]
                           for lo, hi in r],
            "applied_to_grid": False,
            "rule": LIMITS_GRID_RULE if kin.n == 3 else LIMITS_PATH_RULE.format(n=kin.n)}


def _limits_cross_check(grid, kin, an, psi0) -> dict:
    """Membership with limits at the start's base attitude: for 3 joints the exact counts on the
    whole grid; for more, the certified method's miss rate against denser sampling."""
    from .limits import crs_within_limits, miss_rate
    from .spaces import crs

    out = miss_rate(grid, kin, an, psi0)
    if kin.n == 3:
        out["crs_cells"] = int(crs(grid, an, psi0).sum())
        out["crs_cells_within_limits"] = int(crs_within_limits(grid, kin, an, psi0).sum())
    return out


def _limit_domain(kin, grid, free, task, stops, practical, sp, lim):
    """The PGRS cells left by the joint limits (rsplan.limits; 3 joints: start's elbow branch at
    every attitude sample of the practical range), with the goal and via poses checked the
    same way. Returns the free space, or (reason, detail)."""
    from .ik import elbow_of
    from .limits import apply_joint_limits, pose_within_limits

    attitudes = sp.practical_attitudes if sp is not None else grid.base_attitudes(*practical)
    if kin.n == 3:
        elbow = float(elbow_of(kin, task.start_joints))
        lim["elbow"] = elbow
        for what, reason, pose in [("goal", REASON_GOAL_LIMITS, stops[-1])] + [
                (f"via pose {i + 1}", REASON_VIA_LIMITS, v) for i, v in enumerate(stops[1:-1])]:
            if not pose_within_limits(kin, pose, attitudes, elbow):
                return (reason, f"the {what}'s configuration on the start's elbow branch leaves the joint "
                                "ranges at some base attitude of the practical range")
    res = apply_joint_limits(kin, grid, free, attitudes, task.start_joints)
    lim.update(applied_to_grid=res.applied_to_grid, cells_removed=res.removed)
    return res.free


def _path_limit_margin(kin, traj) -> dict:
    """The margin the trajectory keeps to the ends of the joint ranges, deg."""
    from .limits import margin_to_limits, ranges_of

    m = margin_to_limits(ranges_of(kin), traj.theta)  # (k, n)
    by_joint = m.min(axis=0)
    j = int(np.argmin(by_joint))
    i = int(np.argmin(m[:, j]))
    return {"path_margin_deg": float(np.degrees(by_joint[j])),
            "path_margin_by_joint_deg": [None if not np.isfinite(x) else float(np.degrees(x)) for x in by_joint],
            "path_margin_joint": j + 1, "t_of_path_margin_s": float(traj.t[i])}


def _refine_cut(grid, free, points, cut):
    """Split the segments of a cut that leave the ``free`` cells (rsplan.constraints
    segment_in_free) at the middle of their run of path points, until every one stays in."""
    from .constraints import segment_in_free

    out = [cut[0]]

    def add(i, j):
        if j == i + 1 or segment_in_free(grid, free, points[i], points[j]):
            out.append(j)
            return
        k = (i + j) // 2
        add(i, k)
        add(k, j)

    for i, j in zip(cut[:-1], cut[1:]):
        add(i, j)
    return out


def _paper_path(grid, free, an, stops, practical, clock, *, cell_checked: bool = False):
    """§III: A* legs through the stops, each cut into the fewest straight segments.

    ``cell_checked``: ``free`` is PGRS with cells removed by a constraint (rsplan.constraints);
    the straight cut, which sees only the continuous PGRS, is then split until every segment
    stays in free cells."""
    lo, hi = practical
    rho = psi_scale(grid)
    corners = [stops[0]]
    expanded = 0
    for a, b in zip(stops[:-1], stops[1:]):
        leg, cut, tries = None, None, 0
        blocked = free.copy()
        while tries < 20:
            leg = search_leg(grid, blocked, an, a, b, practical)
            expanded += leg.expanded
            if leg.points is None:
                break
            clock.lap("search")
            cut = fewest_segments(an, leg.points, practical, rho)
            if cut is not None and cell_checked:
                cut = _refine_cut(grid, blocked, leg.points, cut)
            clock.lap("segments")
            if cut is not None:
                break
            # A diagonal step between cell centres left the continuous PGRS: drop the cells of
            # the first unseen step and search again.
            for i in range(len(leg.points) - 1):
                if not segment_in_pgrs(an, leg.points[i], leg.points[i + 1], lo, hi):
                    for p in (leg.points[i], leg.points[i + 1]):
                        idx = grid.index_of(p)
                        if idx is not None and not np.allclose(p, a) and not np.allclose(p, b):
                            blocked[idx] = False
                    break
            tries += 1
        clock.lap("search")
        if leg is None or leg.points is None or cut is None:
            return None, expanded
        corners.extend(leg.points[cut[1:]])
    return np.array(corners), expanded


def _timed(kin, task, waypoints) -> Trajectory:
    """Quintic timing per segment (Eq. 37-40) and the integrated trajectory (Eq. 53-55)."""
    segs = []
    t0 = 0.0
    tm = task.timing
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        d_lin = float(np.hypot(*(b[:2] - a[:2])))
        dist = d_lin if d_lin > 0 else float(abs(b[2] - a[2]))
        prof = quintic(dist, tm.segment_duration_s, tm.interval_s, tm.a5)
        segs.append(Segment(start=a, end=b, profile=prof, t0=t0))
        t0 += tm.segment_duration_s
    return integrate(kin, segs, task.start_joints, task.start_base_attitude, tm.interval_s)


ATTITUDE_MARGINS_DEG = (0.1, 0.3, 1.0)
ATTITUDE_BIN_DEG = 0.25


def _attitude_path(kin, grid, free, an, task, stops, practical, clock, *, sigma_req: float = 0.0):
    """Attitude-aware legs (rsplan.attitude_search), re-integrated exactly; the margin grows
    until the exact prediction stays inside the practical range. With a singular-value margin
    (``sigma_req`` > 0) the search and the cut enter no configuration below it, and the exact
    trajectory must keep it too."""
    from .attitude_search import SIGMA_FLOOR, attitude_astar, cut_with_attitude

    floor = max(SIGMA_FLOOR, sigma_req)

    expanded = 0
    for margin_deg in ATTITUDE_MARGINS_DEG:
        margin = np.radians(margin_deg)
        theta, psi = np.asarray(task.start_joints, float), float(task.start_base_attitude)
        corners = [stops[0]]
        failed = False
        for a, b in zip(stops[:-1], stops[1:]):
            path = attitude_astar(kin, grid, free, an, a, theta, psi, b, practical, margin=margin,
                                  bin_width=np.radians(ATTITUDE_BIN_DEG), objective=task.objective,
                                  sigma_floor=floor)
            clock.lap("attitude_search")
            if path is None:
                # The search ran out of states: with a larger margin it only has fewer.
                return None
            expanded += path.expanded
            bounds = practical
            if task.objective == "peak":
                # Keep the straight cut within the peak the search achieved (plus the margin).
                bounds = (max(practical[0], task.start_base_attitude - path.peak - margin),
                          min(practical[1], task.start_base_attitude + path.peak + margin))
            cut = cut_with_attitude(kin, an, path, bounds, margin=margin / 2, pgrs_range=practical,
                                    sigma_floor=floor)
            clock.lap("segments")
            if cut is None:
                failed = True
                break
            cut, theta, psi = cut
            corners.extend(path.points[cut[1:]])
            psi = float(psi)
        if failed:
            continue
        waypoints = np.array(corners)
        try:
            traj = _timed(kin, task, waypoints)
        except (SingularityError, JointLimitError):
            clock.lap("integration")
            continue
        clock.lap("integration")
        if _inside(traj, practical) and _keeps_margin(traj, sigma_req):
            return waypoints, traj, expanded
    return None
