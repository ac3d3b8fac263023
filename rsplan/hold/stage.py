"""The hold planner as a stage of rsplan.planners.planar: candidates, the decision, the timed trajectory.

``planner = "hold"`` plans with it directly; the default (attitude-aware) planner tries it
before it refuses for the base limit, and a goal with ``base_attitude_deg`` (the classical
reorientation problem) is always planned by it. rsplan.hold.paths finds the joint path; here:

- the band: the practical range of Eq. 20 (inside the allowed deflection) widened by
  ``[limits] base_attitude_tol_deg``; the final base attitude: the start's, or the goal's;
- what is a proof: a final attitude outside the band, a goal pose no configuration reaches at
  the final attitude (the VM's annulus, rsplan.planar.ik), a goal outside the joint ranges on every
  branch (3 joints: the inverse kinematics is complete); what is a search result: no
  candidate converged (the report lists every attempt);
- the trajectory: sigma(t) one quintic over the whole path (Eq. 37-40 with distance 1) of
  ``segment_duration_s`` per half turn of joint travel, or TOPP-RA under the joint limits for
  ``law = "limits"``, and theta(t) = theta(sigma(t)), theta_dot = theta'(sigma) sigma_dot.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from rsplan.hold import clearance as hc
from rsplan.hold import paths as hold
from rsplan.hold.brackets import BracketMap, bracket_map
from rsplan.planar.kinematics import Kinematics, forward, generalized_jacobian, smallest_singular_value
from rsplan.core.outcome import (REASON_COLLISION, REASON_FINAL_ATTITUDE, REASON_FINAL_REACH, REASON_GOAL_LIMITS,
    REASON_HOLD, REASON_NOT_REORIENTABLE, Outcome, found, refused)
from rsplan.timing.quintic import quintic
from rsplan.planar.toppra import PlanarDynamics, SigmaPath, limits_profile
from rsplan.planar.trajectory import Segment, Trajectory


@dataclass(frozen=True)
class HoldSearch:
    """What the hold planner tried: the band (rad, absolute), the final attitude, every attempt."""

    band: tuple[float, float]
    final_attitude: float
    attempts: tuple
    chosen: int | None = None
    distribution: BracketMap | None = None
    clearance: object | None = None  # rsplan.hold.clearance.HoldClearance, when the margin was a constraint

    def summary(self) -> str:
        branches = len({a.elbow for a in self.attempts})
        return (f"the hold planner ({len(self.attempts)} optimisations over {branches} goal branch"
                f"{'es' if branches != 1 else ''}, {hold.HARMONICS} sine terms per joint)")

    def report(self) -> dict:
        d = math.degrees
        return {"band_deg": [d(self.band[0]), d(self.band[1])], "final_base_attitude_deg": d(self.final_attitude),
                "harmonics": hold.HARMONICS,
                "attempts": [{"elbow": int(a.elbow), "seed": a.seed, "converged": a.converged,
                              "energy_rad2": a.energy, "result": a.message,
                              "below_margin": a.blocked[0], "only_the_margin": a.blocked[1]}
                             for a in self.attempts],
                "chosen": self.chosen, "clearance": None if self.clearance is None else self.clearance.report()}


def band_of(task, practical) -> tuple[float, float]:
    """The base attitude band of the hold planner, absolute, rad."""
    tol = float(task.base_attitude_tol)
    return practical[0] - tol, practical[1] + tol


def _check(kin: Kinematics, p: hold.HoldPath, band, sigma_req: float, clr=None) -> str:
    """Why a converged path is not taken ("" when it is); with ``clr`` (rsplan.hold.clearance.
    HoldClearance) also its clearance at :data:`rsplan.hold.clearance.CHECK_POINTS` points."""
    if p.psi0_range[0] < band[0] - 1e-12 or p.psi0_range[1] > band[1] + 1e-12:
        return f"base attitude reaches [{math.degrees(p.psi0_range[0]):.5f}, {math.degrees(p.psi0_range[1]):.5f}] deg"
    ranges = kin.chain.joint_ranges
    if ranges is not None:
        r = np.asarray(ranges, float)
        if (p.theta_range[0] < r[:, 0] - 1e-9).any() or (p.theta_range[1] > r[:, 1] + 1e-9).any():
            return "a joint leaves its range"
    if sigma_req > 0 and p.sigma_min < sigma_req:
        return f"sigma_min(J_g) {p.sigma_min:.4g} below the margin {sigma_req:g}"
    if clr is not None:
        return hc.path_problem(clr, p.at(np.linspace(0.0, 1.0, hc.CHECK_POINTS))[0])
    return ""


def _goals(kin: Kinematics, task, psi_f: float):
    """The goal's configurations at the final attitude inside the joint ranges, shortest first;
    or the refusal that says there is none (a proof for 3 joints, whose inverse kinematics is
    complete; for a longer chain the prefix grid of rsplan.hold.paths.goal_joints is what was searched)."""
    if not hold.goal_joints(kin, task.goal_pose, psi_f, task.start_joints):
        return None, refused(REASON_FINAL_REACH, f"no configuration reaches the goal pose with the base at "
                                                 f"{math.degrees(psi_f):.4f} deg (the Virtual Manipulator's annulus)")
    goals = hold.goal_joints(kin, task.goal_pose, psi_f, task.start_joints, kin.chain.joint_ranges)
    if not goals:
        return None, refused(REASON_GOAL_LIMITS, f"at the final base attitude {math.degrees(psi_f):.4f} deg "
                                                 "every configuration of the goal found is outside the joint ranges")
    return sorted(goals, key=lambda eg: float(np.linalg.norm(eg[1] - task.start_joints))), None


def _proofs(task, kin: Kinematics, band, psi_s: float, psi_f: float, dist: BracketMap):
    """The refusal that proves no path exists, or None."""
    d = math.degrees
    if not band[0] - 1e-12 <= psi_f <= band[1] + 1e-12:
        return refused(REASON_FINAL_ATTITUDE, f"the final base attitude {d(psi_f):.4f} deg lies outside "
                                              f"[{d(band[0]):.4f}, {d(band[1]):.4f}] deg (the practical range, "
                                              "Eq. 20, inside the allowed deflection)")
    if psi_f != psi_s and not dist.reorientable:
        return refused(REASON_NOT_REORIENTABLE, "J_bm . d theta is exact on every sample (its curl vanishes): "
                                                "the base attitude is a function of the joint angles, so no path "
                                                "chooses where it ends (rsplan.hold.brackets)")
    return None


def _clear_goals(task, goals, clr):
    """The goals (elbow, theta) whose configuration keeps the margin, or the refusal when the start's
    or every goal's does not (the collision's reason: nothing in between can be clear then)."""
    why = hc.end_problem(clr, task.start_joints, "the start's configuration")
    if why:
        return None, refused(REASON_COLLISION, why)
    kept = [(e, g) for e, g in goals if not hc.end_problem(clr, g, "")]
    if not kept:
        return None, refused(REASON_COLLISION, "every configuration of the goal found at the final base attitude: "
                             + "; ".join(hc.end_problem(clr, g, f"elbow {int(e):+d}") for e, g in goals))
    return kept, None


def hold_search(task, kin: Kinematics, practical, clearance=None) -> tuple[Outcome, HoldSearch, hold.HoldPath | None]:
    """The hold planner on ``task``: (outcome without trajectory, what was tried, the path).
    ``clearance`` (rsplan.hold.clearance.HoldClearance): the collision margin kept as a constraint
    of every optimisation, the ends checked first; a search that only the margin stopped is refused
    for the collision (rsplan.hold.clearance.refusal), naming the pair."""
    band = band_of(task, practical)
    psi_s = float(task.start_base_attitude)
    psi_f = psi_s if task.goal_base_attitude is None else float(task.goal_base_attitude)
    dist = bracket_map(kin)
    empty = HoldSearch(band, psi_f, (), distribution=dist, clearance=clearance)
    why = _proofs(task, kin, band, psi_s, psi_f, dist)
    goals = None
    if why is None:
        goals, why = _goals(kin, task, psi_f)
    if why is None and clearance is not None:
        goals, why = _clear_goals(task, goals, clearance)
    if why is not None:
        return why, empty, None
    rel = (band[0] - psi_s, band[1] - psi_s)
    sigma_req = float(task.constraints.min_singular_value)
    attempts = []
    left = hold.ITERATION_BUDGET
    for elbow, goal in goals:
        for seed in range(hold.SEEDS):
            if left <= 0:
                break
            b, res, ok = hold.optimise(kin, task.start_joints, goal, psi_f - psi_s, rel, kin.chain.joint_ranges, seed,
                                       max_iter=min(hold.MAX_ITER, left), clearance=clearance)
            left -= int(res.nit)
            msg = "converged" if ok else f"no solution: {res.message}"
            path = hold.check_path(kin, task.start_joints, goal, b, elbow, psi_s) if ok else None
            if path is not None:
                msg = _check(kin, path, band, sigma_req, clearance) or "taken"
            attempts.append(hold.Attempt(elbow, seed, ok, float(res.fun), msg, hc.blocked_by(res, ok, msg)))
            if msg == "taken":
                search = HoldSearch(band, psi_f, tuple(attempts), len(attempts) - 1, dist, clearance)
                return found(None, None, 0, "the hold planner's joint path: the base held inside "
                                            f"[{math.degrees(band[0]):.4f}, {math.degrees(band[1]):.4f}] deg, the "
                                            "end-effector off straight lines"), search, path
    search = HoldSearch(band, psi_f, tuple(attempts), distribution=dist, clearance=clearance)
    spent = "" if left > 0 else f" within its budget of {hold.ITERATION_BUDGET} iterations"
    margin = 0.0 if clearance is None else clearance.margin_m
    collides, detail = hc.refusal(search.summary(), [a.blocked for a in attempts], margin, spent)
    return refused(REASON_COLLISION if collides else REASON_HOLD, detail), search, None


# --- the trajectory -------------------------------------------------------------------------------


@dataclass(frozen=True)
class HoldTrajectory(Trajectory):
    """A hold path timed: the Trajectory interface (rsplan.planar.trajectory) over theta(sigma(t)).

    ``segments`` holds one segment from the start pose to the goal pose whose profile is
    sigma(t); the end-effector pose along it is forward(theta, Psi0), not a straight line."""

    path: hold.HoldPath | None = None

    def evaluate(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        prof = self.segments[0].profile
        sig, sd = prof.progress(t), prof.progress_rate(t)
        th, td, _, psi = self.path.at(sig)
        return th, td * sd[:, None], psi

    def desired_pose(self, t) -> np.ndarray:
        th, _, psi = self.evaluate(t)
        return forward(self.kin, th, psi)


def _duration(task, p: hold.HoldPath) -> float:
    """segment_duration_s per half turn of joint travel (at least one), whole intervals."""
    return float(task.timing.segment_duration_s) * max(1, math.ceil(p.joint_length / math.pi - 1e-9))


def hold_trajectory(task, kin: Kinematics, p: hold.HoldPath, start_pose, goal_pose, profile=None) -> HoldTrajectory:
    """The path timed by the quintic (or by ``profile``, sigma(t) of the limits law) and sampled
    every ``interval_s``."""
    prof = profile if profile is not None else quintic(1.0, _duration(task, p), task.timing.interval_s)
    T = prof.duration_s
    t = np.linspace(0.0, T, max(1, int(round(T / task.timing.interval_s))) + 1)
    seg = Segment(start=np.asarray(start_pose, float), end=np.asarray(goal_pose, float), profile=prof, t0=0.0)
    sig, sd = prof.progress(t), prof.progress_rate(t)
    th, td, _, psi = p.at(sig)
    Jg, _ = generalized_jacobian(kin, th, psi)

    def solution(tt, prof=prof):
        a, _, _, ps = p.at(prof.progress(np.atleast_1d(np.asarray(tt, float))))
        return np.concatenate([a, ps[:, None]], axis=1).T

    return HoldTrajectory(segments=(seg,), t=t, theta=th, theta_dot=td * sd[:, None], psi0=psi,
                          sigma_min=smallest_singular_value(Jg), solutions=(solution,), kin=kin, path=p)


class _TimedHoldPath(SigmaPath):
    """theta(sigma) of a hold path for TOPP-RA (toppra's geometric-path interface, as
    rsplan.planar.toppra's segment paths): exact derivatives of the sine series."""

    def __init__(self, kin: Kinematics, p: hold.HoldPath, start_pose, goal_pose):
        self.kin, self.p = kin, p
        self.names, self.dynamics = kin.chain.joint_names, PlanarDynamics(kin)
        self.d = np.asarray(goal_pose, float) - np.asarray(start_pose, float)
        self.length = 1.0

    def travel_rate(self) -> float:
        return float(np.max(np.abs(self(np.linspace(0.0, 1.0, 65), 1))))

    def __call__(self, ss, order: int = 0):
        out = self.p.at(np.atleast_1d(np.asarray(ss, float)))
        return out[order]


WAYPOINTS = 101  # end-effector poses along a hold path, for the report and the recordings


def hold_stage(task, kin: Kinematics, practical, start_pose, clearance=None) -> Outcome:
    """The hold planner's outcome: the path timed by the quintic, its end-effector poses as
    waypoints, and what was searched (``hold``). ``clearance``: the collision margin as a
    constraint (:func:`hold_search`)."""
    outcome, search, p = hold_search(task, kin, practical, clearance)
    if p is None:
        return dataclasses.replace(outcome, hold=search)
    traj = hold_trajectory(task, kin, p, start_pose, task.goal_pose)
    sig = np.linspace(0.0, 1.0, WAYPOINTS)
    th, _, _, psi = p.at(sig)
    return dataclasses.replace(outcome, trajectory=traj, waypoints=forward(kin, th, psi), hold=search)


def retime(task, kin: Kinematics, traj: HoldTrajectory, tlimits, quantum_s: float = 0.0) -> HoldTrajectory:
    """The same joint path timed by the ``limits`` law: TOPP-RA (rsplan.planar.toppra)."""
    seg = traj.segments[0]
    profile = limits_profile(_TimedHoldPath(kin, traj.path, seg.start, seg.end), tlimits, quantum_s)
    return hold_trajectory(task, kin, traj.path, seg.start, seg.end, profile)
