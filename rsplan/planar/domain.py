"""The planning domain: PGRS with what the constraints and the joint limits take away.

Stage "constraints and limits" of the planner: the start must lie inside the joint ranges, the
start, goal and via poses inside the continuous PGRS (Eq. 21, exactly, not by cell); then
``[constraints] min_singular_value`` (Eq. 3's regions removed, rsplan.planar.constraints) and the MJCF
joint ranges (rsplan.planar.limits) each remove cells by the rule of the chain's kind (rsplan.planar.kinds)
after checking the goal and via poses by the same rule. The report blocks ``constraints`` and
``joint_limits`` are the typed records :class:`MarginReport` and :class:`LimitsReport`.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from rsplan.planar.attitude import Annulus, pgrs_margin
from rsplan.planar.kinds import DomainCut
from rsplan.planar.constraints import sigma_min_of
from rsplan.planar.kinematics import Kinematics
from rsplan.planar.limits import margin_to_limits, ranges_of
from rsplan.core.outcome import (REASON_GOAL_LIMITS, REASON_GOAL_PGRS, REASON_GOAL_SIGMA, REASON_START_LIMITS,
    REASON_START_PGRS, REASON_START_SIGMA, REASON_VIA_LIMITS, REASON_VIA_PGRS, REASON_VIA_SIGMA, Outcome, refused)


def _deg(x) -> float:
    return float(np.degrees(x))


@dataclass(frozen=True)
class MarginReport:
    """What ``[constraints] min_singular_value`` did (the report's ``constraints`` block).

    Attributes:
      min_singular_value: the margin asked for (0: off).
      start_singular_value: sigma_min(J_g) at the start, when the margin is on.
      cut: what the kind's rule did (None: not reached).
      path: the margin kept along the trajectory, when there is one.
    """

    min_singular_value: float
    start_singular_value: float | None = None
    rule: str | None = None
    cut: DomainCut | None = None
    path: dict | None = None

    def with_path(self, traj) -> "MarginReport":
        i = int(np.argmin(traj.sigma_min))
        return dataclasses.replace(self, path={
            "path_min_singular_value": float(traj.sigma_min[i]), "t_of_path_min_s": float(traj.t[i]),
            "margin_kept": float(traj.sigma_min[i] - self.min_singular_value)})

    def report(self) -> dict:
        out: dict = {"min_singular_value": self.min_singular_value}
        if self.start_singular_value is not None:
            out["start_singular_value"] = self.start_singular_value
        if self.rule is not None:
            out.update(applied_to_grid=self.cut.applied_to_grid, rule=self.rule)
            if self.cut.elbow is not None:
                out["elbow"] = self.cut.elbow
            for what, value in self.cut.pose_values:
                out[f"{what.replace(' ', '_')}_singular_value_min"] = value
            if self.cut.removed is not None:
                out["cells_removed"] = self.cut.removed
        out.update(self.path or {})
        return out


@dataclass(frozen=True)
class LimitsReport:
    """What the MJCF joint ranges did (the report's ``joint_limits`` block).

    Attributes:
      ranges: (n, 2) rad, (-inf, inf) for an unlimited joint; rule: the kind's rule, in words.
      membership: how membership with limits was checked (rsplan.planar.kinds), or None.
      start_margin: the start's smallest distance to a range end, rad (None: not reached).
      cut: what the kind's rule did to the cells (None: not reached).
      path: the margin kept along the trajectory, when there is one.
    """

    ranges: np.ndarray
    rule: str
    membership: dict | None = None
    start_margin: float | None = None
    cut: DomainCut | None = None
    path: dict | None = None

    def with_path(self, kin: Kinematics, traj) -> "LimitsReport":
        m = margin_to_limits(ranges_of(kin), traj.theta)  # (k, n)
        by_joint = m.min(axis=0)
        j = int(np.argmin(by_joint))
        i = int(np.argmin(m[:, j]))
        return dataclasses.replace(self, path={
            "path_margin_deg": _deg(by_joint[j]),
            "path_margin_by_joint_deg": [None if not np.isfinite(x) else _deg(x) for x in by_joint],
            "path_margin_joint": j + 1, "t_of_path_margin_s": float(traj.t[i])})

    def report(self) -> dict:
        done = self.cut is not None and self.cut.removed is not None
        out: dict = {"ranges_deg": [None if not np.isfinite(lo) else [_deg(lo), _deg(hi)] for lo, hi in self.ranges],
                     "applied_to_grid": bool(done and self.cut.applied_to_grid), "rule": self.rule}
        if self.membership is not None:
            out["membership"] = self.membership
        if self.start_margin is not None:
            out["start_margin_deg"] = _deg(self.start_margin)
        if self.cut is not None and self.cut.elbow is not None:
            out["elbow"] = self.cut.elbow
        if done:
            out["cells_removed"] = self.cut.removed
        out.update(self.path or {})
        return out


@dataclass(frozen=True)
class Domain:
    """The outcome of the stage: the free cells to search and the two report records.

    Attributes:
      free: (nx, ny, npsi) cells a path may cross, or None when the stage refused.
      cell_checked: a rule removed cells, so a straight cut must also be checked cell by cell.
      margin, limits: the report records (limits None for a model without limited joints).
      refusal: the unrealizable outcome when a start, goal or via pose breaks a constraint.
    """

    free: np.ndarray | None
    cell_checked: bool
    margin: MarginReport
    limits: LimitsReport | None
    refusal: Outcome | None = None


def _stop_poses(stops) -> list[tuple[str, np.ndarray]]:
    """(what, pose) of the goal, then of each via pose: the order constraints check them in."""
    return [("goal", stops[-1])] + [(f"via pose {i + 1}", v) for i, v in enumerate(stops[1:-1])]


def _pgrs_refusal(an: Annulus, stops, practical) -> Outcome | None:
    lo, hi = practical
    margins = pgrs_margin(an, np.array([stops[0], stops[-1]]), lo, hi)
    if margins[0] < 0:
        return refused(REASON_START_PGRS)
    if margins[1] < 0:
        return refused(REASON_GOAL_PGRS)
    for i, v in enumerate(stops[1:-1]):
        if pgrs_margin(an, v, lo, hi) < 0:
            return refused(REASON_VIA_PGRS, f"via pose {i + 1}")
    return None


def _start_limits(kin: Kinematics, theta0) -> tuple[float, Outcome | None]:
    m0 = margin_to_limits(ranges_of(kin), theta0)
    if m0.min() >= 0:
        return float(m0.min()), None
    j = int(np.argmin(m0))
    lo, hi = kin.chain.joint_ranges[j]
    return float(m0.min()), refused(REASON_START_LIMITS,
                                    f"joint {j + 1} ('{kin.chain.joint_names[j]}') starts at {_deg(theta0[j]):.4f} deg, "
                                    f"outside its range [{_deg(lo):.4f}, {_deg(hi):.4f}] deg")


def _margin(kin, grid, free, attitudes, task, stops) -> tuple[MarginReport, Outcome | None]:
    """[constraints] min_singular_value: the start configuration exactly, then the kind's rule."""
    sigma = float(task.constraints.min_singular_value)
    s0 = float(sigma_min_of(kin, task.start_joints, task.start_base_attitude))
    rep = MarginReport(sigma, start_singular_value=s0)
    if s0 < sigma:
        return rep, refused(REASON_START_SIGMA, f"smallest singular value of J_g at the start {s0:.4g} < {sigma:g}")
    cut = kin.kind.singular_margin(kin, grid, free, attitudes, sigma, task.start_joints, _stop_poses(stops))
    rep = dataclasses.replace(rep, rule=kin.kind.margin_rule(kin.n), cut=cut)
    if cut.failed is None:
        return rep, None
    value = dict(cut.pose_values)[cut.failed]
    return rep, refused(REASON_GOAL_SIGMA if cut.failed == "goal" else REASON_VIA_SIGMA,
                        f"smallest singular value of J_g at the {cut.failed} {value:.4g} < {sigma:g} "
                        "(start's elbow branch, over the practical range)")


def _limits(kin, grid, free, attitudes, task, stops, rep: LimitsReport) -> tuple[LimitsReport, Outcome | None]:
    cut = kin.kind.joint_limits(kin, grid, free, attitudes, task.start_joints, _stop_poses(stops))
    rep = dataclasses.replace(rep, cut=cut)
    if cut.failed is None:
        return rep, None
    return rep, refused(REASON_GOAL_LIMITS if cut.failed == "goal" else REASON_VIA_LIMITS,
                        f"the {cut.failed}'s configuration on the start's elbow branch leaves the joint ranges "
                        "at some base attitude of the practical range")


def domain_stage(task, kin: Kinematics, an: Annulus, stops, practical, pgrs: np.ndarray, attitudes,
                 limits: LimitsReport | None, clock) -> Domain:
    """The free space for the search (see the module docstring). ``stops`` are the exact start,
    via and goal poses, ``pgrs`` the rasterized PGRS over ``attitudes`` (the practical range's
    samples), ``limits`` the record so far (None without limited joints); ``clock.lap`` times
    the margin ("constraints") and the limits ("joint_limits")."""
    margin = MarginReport(float(task.constraints.min_singular_value))
    if limits is not None:
        start_margin, refusal = _start_limits(kin, task.start_joints)
        limits = dataclasses.replace(limits, start_margin=start_margin)
        if refusal is not None:
            return Domain(None, False, margin, limits, refusal)
    refusal = _pgrs_refusal(an, stops, practical)
    if refusal is not None:
        return Domain(None, False, margin, limits, refusal)
    free, checked = pgrs, False
    if margin.min_singular_value > 0:
        margin, refusal = _margin(kin, task.grid, free, attitudes, task, stops)
        clock.lap("constraints")
        if refusal is not None:
            return Domain(None, False, margin, limits, refusal)
        free, checked = margin.cut.free, margin.cut.applied_to_grid
    if limits is not None:
        limits, refusal = _limits(kin, task.grid, free, attitudes, task, stops, limits)
        clock.lap("joint_limits")
        if refusal is not None:
            return Domain(None, False, margin, limits, refusal)
        free, checked = limits.cut.free, checked or limits.cut.applied_to_grid
    return Domain(free, checked, margin, limits)
