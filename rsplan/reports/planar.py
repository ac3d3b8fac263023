"""The plan's JSON report. Its keys are a contract (docs/reports.md): add keys, never rename them.

Degrees at this edge only, and every key says its unit.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from rsplan.core.outcome import reason_kind
from rsplan.reports.collision import collision_report
from rsplan.planar.trajectory import final_pose_error

if TYPE_CHECKING:  # the planner's result; the planner calls this module
    from rsplan.planners.planar import Plan


def _deg(x):
    return float(np.degrees(x))


def _pose(p):
    return [float(p[0]), float(p[1]), _deg(p[2])]


def _ranges(rs):
    return [[_deg(lo), _deg(hi)] for lo, hi in rs]


def _segment(s) -> dict:
    """One segment: its extent and duration; the quintic's coefficients (Eq. 37), or for the
    ``limits`` law the limit that binds it (rsplan.planar.toppra)."""
    out = {"d_linear_m": s.d_linear, "d_angular_deg": _deg(s.d_angular), "duration_s": float(s.profile.duration_s)}
    coef = s.profile.coefficients
    out["coefficients"] = None if coef is None else [float(c) for c in coef]
    binding = getattr(s.profile, "binding", None)
    if binding is not None:
        out["binding"] = dict(binding)
    return out


def joint_travel(tr) -> dict:
    """Each joint's travel along the path (the integral of |theta_dot|, deg) and its extremes."""
    travel = np.sum(np.abs(np.diff(tr.theta, axis=0)), axis=0)
    return {"joint_travel_deg": [_deg(x) for x in travel],
            "joint_range_used_deg": [[_deg(lo), _deg(hi)] for lo, hi in zip(tr.theta.min(axis=0), tr.theta.max(axis=0))]}


def timing_block(p: Plan) -> dict:
    """The timing law, the joint limits known (model and task) and, for ``limits``, which binds."""
    t = p.task.timing
    out = {"law": t.law, "segment_duration_s": None if t.law == "limits" else float(t.segment_duration_s),
           "interval_s": float(t.interval_s),
           "joint_limits": None if p.timing_limits is None else p.timing_limits.report()}
    if p.trajectory is not None and t.law == "limits":
        kinds = [s.profile.binding["limit"] for s in p.trajectory.segments]
        out["binding"] = {k: kinds.count(k) for k in sorted(set(kinds))}
    return out


PATH_SHORTEST = "shortest PGRS path"
PATH_REROUTED = "rerouted by the attitude-aware search"
PATH_HELD = "joint path holding the base (hold planner)"


def _choice_why(p: Plan, path: str | None) -> str:
    if path is None:
        return f"no path: {p.reason}" + (f" ({p.detail})" if p.detail else "")
    if p.task.planner == "paper":
        return "the paper's planner (§III) executes the shortest PGRS path as it is"
    if path == PATH_HELD:
        return p.detail
    if path == PATH_SHORTEST:
        return p.detail or "its predicted base attitude stays inside the practical range"
    if p.task.objective != "length":
        return f"the task's objective is {p.task.objective!r}: the search minimises the base's peak turn"
    return p.detail or ("the shortest PGRS path does not keep the base inside the practical range (or the "
                        "singular-value margin, or the joint ranges)")


def planner_choice(p: Plan) -> dict:
    """Which planner produced the path, and why (the report's ``planner_choice``).

    ``path``: "shortest PGRS path" (the paper planner's answer, or the attitude-aware planner's
    when that path keeps the base inside the practical range), "rerouted by the attitude-aware
    search" (the search ran and its path is the answer: its stage is timed as
    ``attitude_search``), or None with no path. ``peak_change_deg``: the path's largest
    |Psi0(t) - Psi0(0)|, deg; ``limit_margin_deg``: how far its predicted Psi0 stays inside the
    practical range at its closest, deg; ``length_m``: the sum of the segments' d_linear."""
    tr = p.trajectory
    path = None
    if p.realizable and tr is not None:
        path = PATH_REROUTED if p.task.planner == "attitude" and "attitude_search" in p.timings_s else PATH_SHORTEST
        path = PATH_HELD if p.hold is not None else path
    out = {"planner": p.task.planner, "path": path, "why": _choice_why(p, path),
           "peak_change_deg": None, "limit_margin_deg": None, "length_m": None}
    if path is not None:
        out["peak_change_deg"] = _deg(np.max(np.abs(tr.psi0 - tr.psi0[0])))
        if p.practical is not None:
            out["limit_margin_deg"] = _deg(min(tr.psi0.min() - p.practical[0], p.practical[1] - tr.psi0.max()))
        out["length_m"] = float(sum(s.d_linear for s in tr.segments)) if p.hold is None else _ee_length(p.waypoints)
    return out


def _ee_length(poses) -> float:
    return float(np.hypot(*np.diff(np.asarray(poses)[:, :2], axis=0).T).sum())


def hold_block(p: Plan) -> dict | None:
    """What the hold planner tried and, with a path, what the path does (deg, m, rad^2)."""
    if p.hold is None:
        return None
    out = p.hold.report()
    tr = p.trajectory
    if tr is not None and getattr(tr, "path", None) is not None:
        hp = tr.path
        goal_psi = p.task.goal_base_attitude
        final = float(tr.psi0[-1])
        out.update(elbow=int(hp.elbow), energy_rad2=hp.energy, joint_length_deg=_deg(hp.joint_length),
                   ee_path_length_m=hp.ee_length_m, ee_path="free: the end-effector leaves straight lines",
                   peak_change_deg=_deg(hp.peak), min_singular_value=hp.sigma_min,
                   final_base_attitude_deg=_deg(final),
                   final_base_attitude_error_deg=None if goal_psi is None else _deg(abs(final - goal_psi)))
    return out


def plan_report(p: Plan) -> dict:
    """The ``plan`` report as a JSON-ready dict."""
    vm = p.kin.vm
    L = vm.lengths
    out: dict = {
        "name": p.task.name,
        "realizable": bool(p.realizable),
        "reason": p.reason,
        "reason_kind": reason_kind(p.reason),
        "detail": p.detail,
        "planner": p.task.planner,
        "planner_choice": planner_choice(p),
        "redundancy": p.kin.redundancy if p.kin.kind.redundant else None,
        "chain_kind": p.kin.kind.name,
        "model": str(p.task.model_path),
        "model_conversions": [] if p.robot is None else list(p.robot.conversions),
        "robot": None if p.robot is None else {"base_body": p.robot.base, "end_effector_site": p.robot.site},
        "task_source": p.task.source,
        "vm": {"b0_m": float(L[0]), "links_m": [float(x) for x in L[1:]]},
        "start": {"pose": _pose(p.start_pose), "base_attitude_ranges_deg": _ranges(p.start_ranges),
                  "joints_deg": [_deg(x) for x in p.task.start_joints],
                  "base_attitude_deg": _deg(p.task.start_base_attitude)},
        "goal": {"pose": _pose(p.goal_pose), "base_attitude_ranges_deg": _ranges(p.goal_ranges),
                 "base_attitude_deg": None if p.task.goal_base_attitude is None else _deg(p.task.goal_base_attitude),
                 "base_attitude_tol_deg": None if p.task.goal_base_attitude is None else _deg(p.task.goal_base_attitude_tol)},
        "limits": {"base_attitude_deg": [_deg(p.task.limits[0]), _deg(p.task.limits[1])],
                   "base_attitude_tol_deg": _deg(p.task.base_attitude_tol)},
        "practical_range_deg": None if p.practical is None else [_deg(p.practical[0]), _deg(p.practical[1])],
    }
    g = p.task.grid
    cells = {"total": int(g.total)}
    if p.spaces is not None:
        cells.update(mrs=int(p.spaces.mrs.sum()), grs=int(p.spaces.grs.sum()), pgrs=int(p.spaces.pgrs.sum()),
                     pgrs_attitudes=int(len(p.spaces.practical_attitudes)),
                     full_attitudes=int(len(p.spaces.full_attitudes)))
    out["cells"] = cells
    out["grid"] = {"size": [float(g.size[0]), float(g.size[1]), _deg(g.size[2])],
                   "size_units": ["m", "m", "deg"],
                   "cells": [int(c) for c in g.cells], "base_step_deg": _deg(g.base_step),
                   "cell_size": [float(g.cell_size[0]), float(g.cell_size[1]), _deg(g.cell_size[2])]}
    if p.waypoints is not None:
        segs = [] if p.trajectory is None else [_segment(s) for s in p.trajectory.segments]
        if p.hold is not None and segs:  # one curved leg: what the end-effector travels along it
            psi_e = np.unwrap(np.asarray(p.waypoints)[:, 2])
            segs[0].update(d_linear_m=_ee_length(p.waypoints), d_angular_deg=_deg(np.abs(np.diff(psi_e)).sum()))
        out["path"] = {"waypoints": [_pose(w) for w in p.waypoints], "segments": segs,
                       "kind": "straight segments" if p.hold is None else "joint path (hold planner): the end-effector "
                                                                          "on a curve through the waypoints",
                       "search_expanded": int(p.search_expanded)}
        if p.trajectory is not None:
            out["path"].update(duration_s=float(p.trajectory.duration_s), **joint_travel(p.trajectory))
    else:
        out["path"] = None
    if p.trajectory is not None:
        tr = p.trajectory
        pos_err, att_err = final_pose_error(tr)
        out["predicted"] = {
            "base_attitude_deg": {"min": _deg(tr.psi0.min()), "max": _deg(tr.psi0.max())},
            "joints_final_deg": [_deg(x) for x in tr.theta[-1]],
            "min_singular_value": float(tr.sigma_min.min()),
            "duration_s": float(tr.duration_s),
            "samples": int(len(tr.t)),
            "final_position_error_m": pos_err,
            "final_attitude_error_deg": _deg(att_err),
            "joint_rate_deg_s_max": [_deg(x) for x in np.max(np.abs(tr.theta_dot), axis=0)],
        }
    else:
        out["predicted"] = None
    for key in ("constraints", "joint_limits", "cross_check", "eq41"):
        block = getattr(p, key)
        out[key] = None if block is None else block.report()
    out["warnings"] = list(p.warnings)
    out["hold"] = hold_block(p)
    out["collision"] = collision_report(p.collision, p.collision_check, p.collision_reroutes, p.collision_cells_removed)
    out["distribution"] = None if p.distribution is None else p.distribution.report()
    out["timing"] = timing_block(p)
    out["timings_s"] = {k: float(v) for k, v in p.timings_s.items()}
    out["stages_reused"] = list(p.stages_reused)  # taken from the task's earlier plan (rsplan verify), not timed
    return out
