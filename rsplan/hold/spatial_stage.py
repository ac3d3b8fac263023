"""The hold planner of a spatial chain as a stage of rsplan.planners.spatial: the goal's
configurations, the decision, the timed trajectory.

``planner = "hold"`` plans with it directly; the default (attitude-aware) planner tries it after
the straight path and the reaction null space, before it refuses for the base limit; a goal with
``[goal] base_attitude_rpy_deg`` (or ``base_attitude_quat``), the classical reorientation by arm
motion alone, is always planned by it. rsplan.hold.spatial_paths finds the joint path; here:

- the final base attitude: the start's (the base held), or the goal's;
- what is a proof: a final attitude outside the rotation ball or the roll, pitch, yaw bounds; a
  goal farther from the system's centre of mass than the Virtual Manipulator reaches
  (|p_e| <= sum_k |l^_k|, Eq. 1 in 3-D); a flat connection when the base must turn
  (rsplan.hold.spatial_brackets: the base attitude is then a function of the joint angles). What
  is a search result: no inverse-kinematics solution of the goal at the final attitude
  (rsplan.spatial.ik, restarts), or no optimisation converged (the report lists every attempt);
- the trajectory: sigma(t) one quintic over the whole path (Eq. 37-40 with distance 1) of
  ``segment_duration_s`` per half turn of joint travel, or TOPP-RA under the joint limits for
  ``law = "limits"`` (rsplan.timing.toppra); theta(t) = theta(sigma(t)),
  theta_dot = theta'(sigma) sigma_dot, the base attitude q(sigma(t)).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from rsplan.core import rotation
from rsplan.core.outcome import (REASON_COLLISION, REASON_FINAL_ATTITUDE, REASON_FINAL_REACH, REASON_HOLD,
    REASON_NOT_REORIENTABLE, REASON_SPATIAL_FINAL_IK)
from rsplan.hold import clearance as hc
from rsplan.hold import spatial_paths as hp
from rsplan.spatial import ik
from rsplan.spatial.chain import SpatialChain, frames, quat_to_mat, spatial_vm
from rsplan.spatial.path import SINGULAR_SIGMA, SpatialTrajectory
from rsplan.timing.quintic import quintic
from rsplan.timing.toppra import SigmaPath, limits_profile, segment_samples

GOALS = 2  # goal configurations tried, nearest the start first (with SEEDS starts each: the planning budget)
GOAL_RESTARTS = 8  # inverse-kinematics restarts for them
DISTINCT_RAD = 1e-3  # two goal configurations closer than this (max over joints) are one
WAYPOINTS = 101  # end-effector positions along a hold path, for the report and the recordings


@dataclass(frozen=True)
class SpatialHoldSearch:
    """What the hold planner tried: the limit and bounds (rad), the final attitude (wxyz), the goal
    configurations (k, n), every attempt, which was taken, and the bracket map when it was asked."""

    limit: float
    axes: dict
    final_quat: np.ndarray
    goals: np.ndarray
    attempts: tuple
    chosen: int | None = None
    distribution: object | None = None
    clearance: object | None = None  # rsplan.hold.clearance.HoldClearance, when the margin was a constraint

    def summary(self) -> str:
        k = len(self.goals)
        return (f"the hold planner ({len(self.attempts)} optimisations from {k} goal configuration"
                f"{'s' if k != 1 else ''}, {hp.HARMONICS} sine terms per joint)")

    def report(self) -> dict:
        d = math.degrees
        return {"base_rotation_limit_deg": d(self.limit), **{f"{k}_deg": [d(v[0]), d(v[1])] for k, v in self.axes.items()},
                "final_base_attitude_quat": [float(x) for x in self.final_quat],
                "final_base_attitude_rpy_deg": [float(x) for x in rotation.rpy_deg(self.final_quat)],
                "harmonics": hp.HARMONICS, "goal_configurations_deg": np.degrees(self.goals).round(6).tolist(),
                "attempts": [{"goal": a.goal, "seed": a.seed, "converged": a.converged, "energy_rad2": a.energy,
                              "iterations": a.iterations, "result": a.message,
                              "below_margin": a.blocked[0], "only_the_margin": a.blocked[1]}
                             for a in self.attempts],
                "chosen": self.chosen, "clearance": None if self.clearance is None else self.clearance.report(),
                "distribution": None if self.distribution is None else self.distribution.report()}


@dataclass(frozen=True)
class HoldFound:
    """The stage's answer: ``path`` (rsplan.hold.spatial_paths.SpatialHoldPath) or None with the
    refusal's ``reason`` and ``detail``; ``search`` what was tried."""

    reason: str
    detail: str
    search: SpatialHoldSearch
    path: hp.SpatialHoldPath | None = None


def final_attitude(task) -> np.ndarray:
    """The base attitude the path ends in (wxyz): the goal's, or the start's."""
    q = getattr(task, "goal_base_quat", None)
    return np.asarray(task.start_quat if q is None else q, float)


def _outside(task, q) -> str:
    """Why the attitude q lies outside the task's ball or bounds ("" when inside)."""
    rot = float(np.linalg.norm(rotation.log(rotation.mul(q, rotation.conj(task.start_quat)))))
    if rot > task.rotation_limit + 1e-12:
        return (f"the goal's base attitude is {math.degrees(rot):.4f} deg from the start's, beyond the limit "
                f"{math.degrees(task.rotation_limit):.4f} deg")
    rpy = rotation.rpy_deg(q)
    for i, axis in enumerate(hp.AXES):
        if axis in task.axis_limits:
            lo, hi = (math.degrees(x) for x in task.axis_limits[axis])
            if not lo - 1e-10 <= rpy[i] <= hi + 1e-10:
                return f"the goal's base {axis} {rpy[i]:.4f} deg lies outside [{lo:.4f}, {hi:.4f}] deg"
    return ""


def goal_configurations(chain: SpatialChain, task, q_f) -> np.ndarray:
    """(k, n) joint solutions of the goal pose at base attitude q_f inside the joint ranges,
    distinct, nearest the start first, at most :data:`GOALS` (damped least squares from the start's
    joints, then from deterministic restarts: rsplan.spatial.ik)."""
    R = None if task.goal_quat is None else quat_to_mat(task.goal_quat)
    seeds = np.concatenate([np.asarray(task.start_joints, float)[None], ik.restart_seeds(chain, GOAL_RESTARTS)])
    sol = ik.solve(chain, np.broadcast_to(q_f, (len(seeds), 4)), task.goal_position, R, seeds)
    found = sol.theta[sol.ok]
    found = found[np.argsort(np.linalg.norm(found - task.start_joints, axis=1), kind="stable")]
    out: list = []
    for th in found:
        if all(np.abs(th - o).max() > DISTINCT_RAD for o in out):
            out.append(th)
    return np.array(out[:GOALS]).reshape(-1, chain.n)


def _check(chain: SpatialChain, task, p: hp.SpatialHoldPath, tol: float | None) -> str:
    """Why a converged path is not taken ("" when it is)."""
    if p.peak > task.rotation_limit + 1e-12:
        return f"base rotation reaches {math.degrees(p.peak):.5f} deg"
    for i, axis in enumerate(hp.AXES):
        if axis in task.axis_limits:
            lo, hi = task.axis_limits[axis]
            if p.rpy_range[0][i] < lo - 1e-12 or p.rpy_range[1][i] > hi + 1e-12:
                return f"base {axis} reaches [{math.degrees(p.rpy_range[0][i]):.5f}, {math.degrees(p.rpy_range[1][i]):.5f}] deg"
    r = chain.joint_ranges
    if (p.theta_range[0] < r[:, 0] - 1e-9).any() or (p.theta_range[1] > r[:, 1] + 1e-9).any():
        return "a joint leaves its range"
    if p.sigma_min < SINGULAR_SIGMA:
        return f"sigma_min {p.sigma_min:.4g} below the margin {SINGULAR_SIGMA:g}"
    if tol is not None and p.final_turn > tol:
        return f"the base ends {math.degrees(p.final_turn):.3g} deg from the goal's attitude"
    return ""


def _proof(task, chain: SpatialChain, q_f, turning: bool, bracket_map):
    """(reason, detail, distribution) of a refusal that proves no path exists, or (None, None, distribution)."""
    why = _outside(task, q_f)
    if why:
        return REASON_FINAL_ATTITUDE, why + " (the practical set, Eq. 20)", None
    reach = float(np.linalg.norm(spatial_vm(chain).vectors, axis=1).sum())
    if float(np.linalg.norm(task.goal_position)) > reach:
        return REASON_FINAL_REACH, (f"the goal is {float(np.linalg.norm(task.goal_position)):.4f} m from the system's "
                                    f"centre of mass, beyond the Virtual Manipulator's reach {reach:.4f} m (Eq. 1)"), None
    dist = bracket_map(chain) if turning and bracket_map is not None else None
    if dist is not None and dist.flat:
        return REASON_NOT_REORIENTABLE, ("the connection's curvature vanishes on every sample (rsplan.hold."
                                         "spatial_brackets): the base attitude is a function of the joint angles, so "
                                         "no joint path chooses where it ends"), dist
    return None, None, dist


def _clear_goals(task, goals, clr):
    """(the goal configurations that keep the margin, (reason, detail) of the refusal when the start's
    or every goal's does not: no path between can be clear)."""
    why = hc.end_problem(clr, task.start_joints, "the start's configuration")
    if why:
        return goals[:0], (REASON_COLLISION, why)
    kept = [g for g in goals if not hc.end_problem(clr, g, "")]
    if not kept:
        return goals[:0], (REASON_COLLISION, "every goal configuration found at the final base attitude: " + "; ".join(
            hc.end_problem(clr, g, f"configuration {i + 1}") for i, g in enumerate(goals)))
    return np.array(kept).reshape(-1, goals.shape[1]), None


def hold_search(task, chain: SpatialChain, bracket_map=None, say=None, clearance=None) -> HoldFound:
    """The hold planner on ``task`` (the module docstring). ``bracket_map``: chain -> the spatial
    bracket map, asked when the base must turn. ``clearance`` (rsplan.hold.clearance.HoldClearance):
    the collision margin as a constraint of every optimisation, the ends checked first; a search
    that only the margin stopped is refused for the collision, naming the pair."""
    say = say or (lambda *a, **k: None)
    q_s = np.asarray(task.start_quat, float)
    q_f = final_attitude(task)
    turning = getattr(task, "goal_base_quat", None) is not None
    tol = float(task.goal_base_tol) if turning else None
    empty = SpatialHoldSearch(task.rotation_limit, dict(task.axis_limits), q_f, np.zeros((0, chain.n)), (),
                              clearance=clearance)
    reason, detail, dist = _proof(task, chain, q_f, turning, bracket_map)
    empty = dataclasses.replace(empty, distribution=dist)
    if reason is not None:
        return HoldFound(reason, detail, empty)
    goals = goal_configurations(chain, task, q_f)
    if not len(goals):
        return HoldFound(REASON_SPATIAL_FINAL_IK, (f"no joint solution reaches the goal with the base at "
                                                   f"{np.round(rotation.rpy_deg(q_f), 4).tolist()} deg (roll, pitch, "
                                                   f"yaw), after {GOAL_RESTARTS} restarts; not a proof that none exists"),
                         empty)
    if clearance is not None:
        goals, why = _clear_goals(task, goals, clearance)
        if why is not None:
            return HoldFound(*why, empty)
    band = hp.band_of(q_s, q_f, task.rotation_limit, task.axis_limits)
    held = task.goal_quat is not None
    attempts = []
    left = hp.ITERATION_BUDGET
    for g, goal in enumerate(goals):
        for seed in range(hp.SEEDS):
            if left <= 0:
                break
            say(f"planning: the hold planner, goal configuration {g + 1} of {len(goals)}, start {seed + 1}")
            b, res, ok = hp.optimise(chain, task.start_joints, goal, band, chain.joint_ranges, seed,
                                     max_iter=min(hp.MAX_ITER, left), clearance=clearance)
            left -= int(res.nit)
            msg = "converged" if ok else f"no solution: {res.message}"
            path = hp.check_path(chain, task.start_joints, goal, b, g, q_s, q_f, held, task.goal_position) if ok else None
            if path is not None:
                msg = _check(chain, task, path, tol) or hc.path_problem(
                    clearance, path.at(np.linspace(0.0, 1.0, hc.CHECK_POINTS))[0]) or "taken"
            attempts.append(hp.Attempt(g, seed, ok, float(res.fun), int(res.nit), msg, hc.blocked_by(res, ok, msg)))
            if msg == "taken":
                search = dataclasses.replace(empty, goals=goals, attempts=tuple(attempts), chosen=len(attempts) - 1)
                return HoldFound("", "", search, path)
    search = dataclasses.replace(empty, goals=goals, attempts=tuple(attempts))
    spent = "" if left > 0 else f" within its budget of {hp.ITERATION_BUDGET} iterations"
    collides, detail = hc.refusal(search.summary(), [a.blocked for a in attempts],
                                  0.0 if clearance is None else clearance.margin_m, spent)
    return HoldFound(REASON_COLLISION if collides else REASON_HOLD, detail, search)


# --- the trajectory -------------------------------------------------------------------------------


@dataclass(frozen=True)
class HoldSegment:
    """The one segment of a hold trajectory: the joint path timed by ``profile`` from ``t0``; its
    pose is the end-effector's along it (forward kinematics at theta(sigma), q(sigma)), not a line."""

    t0: float
    profile: object
    path: hp.SpatialHoldPath
    chain: SpatialChain
    held: bool
    p_a: np.ndarray
    p_b: np.ndarray

    @property
    def q_a(self):
        return None

    def pose(self, t):
        """(positions (k, 3), attitudes (k, 4) or None) of the end-effector at times ``t`` (k,)."""
        th, _, _, q = self.path.at(self.profile.progress(np.asarray(t, float) - self.t0))
        f = frames(self.chain, th, q)
        if not self.held:
            return f.ee_pos, None
        from rsplan.core.interrupts import heavy_import

        Rotation = heavy_import("scipy.spatial.transform").Rotation

        return f.ee_pos, rotation.from_xyzw(Rotation.from_matrix(f.ee_rot).as_quat())


@dataclass(frozen=True)
class SpatialHoldTrajectory(SpatialTrajectory):
    """A hold path timed: SpatialTrajectory's interface (``state``, ``evaluate``, the sampled
    arrays) over theta(sigma(t)) and q(sigma(t))."""

    path: hp.SpatialHoldPath | None = None

    def state(self, t):
        t = np.atleast_1d(np.asarray(t, float))
        th, _, _, q = self.path.at(self.segments[0].profile.progress(t))
        return th, q

    def evaluate(self, t):
        t = np.atleast_1d(np.asarray(t, float))
        prof = self.segments[0].profile
        th, td, _, q = self.path.at(prof.progress(t))
        rot = np.linalg.norm(rotation.log(rotation.mul(q, rotation.conj(self.quat[0]))), axis=-1)
        return th, td * prof.progress_rate(t)[:, None], rot


def duration_of(task, p: hp.SpatialHoldPath) -> float:
    """segment_duration_s per half turn of joint travel (at least one), whole intervals."""
    return float(task.segment_duration_s) * max(1, math.ceil(p.joint_length / math.pi - 1e-9))


def hold_trajectory(task, chain: SpatialChain, p: hp.SpatialHoldPath, profile=None) -> SpatialHoldTrajectory:
    """The path timed by the quintic (or by ``profile``, sigma(t) of the limits law), sampled every
    ``interval_s``."""
    prof = profile if profile is not None else quintic(1.0, duration_of(task, p), task.interval_s)
    T = prof.duration_s
    t = segment_samples(0.0, T, task.interval_s, first=True) if profile is not None else \
        np.linspace(0.0, T, max(1, int(round(T / task.interval_s))) + 1)
    sig, sd = prof.progress(t), prof.progress_rate(t)
    th, td, _, q = p.at(sig)
    held = task.goal_quat is not None
    ee = frames(chain, th, q).ee_pos
    seg = HoldSegment(t0=0.0, profile=prof, path=p, chain=chain, held=held, p_a=ee[0], p_b=ee[-1])
    return SpatialHoldTrajectory(chain=chain, segments=(seg,), held=held, mode="hold", avoid_limits=False, t=t,
                                 theta=th, theta_dot=td * sd[:, None], quat=q, ee_pos=ee, solutions=(), path=p)


class _TimedHoldPath(SigmaPath):
    """theta(sigma) of a hold path for TOPP-RA (rsplan.timing.toppra's interface): exact
    derivatives of the sine series."""

    def __init__(self, chain: SpatialChain, p: hp.SpatialHoldPath, dynamics):
        self.p, self.names, self.dynamics = p, tuple(chain.joint_names), dynamics
        th = p.at(np.array([0.0, 1.0]))[0]
        self.d = th[1] - th[0]
        self.length = 1.0

    def travel_rate(self) -> float:
        return float(np.max(np.abs(self(np.linspace(0.0, 1.0, 65), 1))))

    def __call__(self, ss, order: int = 0):
        return self.p.at(np.atleast_1d(np.asarray(ss, float)))[order]


def timed(task, chain: SpatialChain, p: hp.SpatialHoldPath, limits=None, dynamics=None) -> SpatialHoldTrajectory:
    """The hold path timed by the task's law: the quintic, or TOPP-RA under ``limits``."""
    if task.law != "limits":
        return hold_trajectory(task, chain, p)
    prof = limits_profile(_TimedHoldPath(chain, p, dynamics), limits, task.sim.timestep_s)
    return hold_trajectory(task, chain, p, prof)


def waypoints_of(chain: SpatialChain, p: hp.SpatialHoldPath) -> np.ndarray:
    """(WAYPOINTS, 3) end-effector positions along the path, for the report and the recordings."""
    th, _, _, q = p.at(np.linspace(0.0, 1.0, WAYPOINTS))
    return frames(chain, th, q).ee_pos
