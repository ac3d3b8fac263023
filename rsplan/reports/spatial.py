"""The spatial plan's JSON report (``<name>.plan.json``; ``rsplan run`` adds the measured blocks).
Its keys are a contract: add keys, never rename them. Degrees at this edge only.

It has the planar report's leading keys where they mean the same (``name``, ``realizable``,
``reason``, ``reason_kind``, ``detail``, ``planner``, ``model``, ``task_source``, ``predicted``,
``timings_s``) and ``kind`` = "spatial". ``timing`` is the planar report's block (the law, the
joint limits, for ``limits`` what binds); each path segment has its ``duration_s`` (and, for
``limits``, its ``binding``). ``predicted`` holds ``base_rotation_deg_max``,
``final_base_rotation_deg`` and ``base_attitude_rpy_deg`` {min, max} (deg). ``path.kind`` says
what the path is: "straight segments" (the PGRS path, Eq. 35-41) or "joint path holding the base"
(the hold planner, rsplan.hold.spatial_stage: one segment from the start to the goal whose
end-effector leaves the straight line, with ``ee_path_length_m``); ``planner_choice`` says which
planner gave the path and why; ``hold`` what the hold planner tried, when it ran.
"""
from __future__ import annotations

import math

import numpy as np

from rsplan.reports.collision import collision_report
from rsplan.core import rotation
from rsplan.core.outcome import reason_kind


def _deg(v):
    return [float(x) for x in np.degrees(v)]


def plan_report(p) -> dict:
    """The spatial plan's report (the module docstring)."""
    t = p.task
    path = None
    held_path = p.trajectory is not None and getattr(p.trajectory, "path", None) is not None
    if held_path:
        hp = p.trajectory.path
        seg = p.trajectory.segments[0]
        path = {"kind": "joint path holding the base",
                "segments": [{"from_m": [float(x) for x in seg.p_a], "to_m": [float(x) for x in seg.p_b],
                              "d_linear_m": float(np.linalg.norm(seg.p_b - seg.p_a)),
                              "duration_s": float(seg.profile.duration_s),
                              **({"binding": dict(seg.profile.binding)} if getattr(seg.profile, "binding", None)
                                 else {})}],
                "cells": 0, "redundancy": "hold", "avoid_joint_limits": False,
                "ee_path_length_m": hp.ee_length_m, "joint_length_deg": math.degrees(hp.joint_length)}
    elif p.waypoints is not None:
        segs = [{"from_m": [float(x) for x in a], "to_m": [float(x) for x in b],
                 "d_linear_m": float(np.linalg.norm(b - a))} for a, b in zip(p.waypoints[:-1], p.waypoints[1:])]
        if p.trajectory is not None and len(p.trajectory.segments) == len(segs):
            for out, s in zip(segs, p.trajectory.segments):
                out["duration_s"] = float(s.profile.duration_s)
                binding = getattr(s.profile, "binding", None)
                if binding is not None:  # the limits law: the limit that binds the segment
                    out["binding"] = dict(binding)
        path = {"kind": "straight segments", "segments": segs, "cells": int(len(p.cell_path)), "redundancy": p.redundancy,
                "avoid_joint_limits": bool(p.avoid_limits)}
    return {
        "name": t.name, "kind": "spatial", "realizable": p.realizable, "reason": p.reason, "detail": p.detail,
        "reason_kind": reason_kind(p.reason),
        "planner": t.planner, "planner_choice": planner_choice(p), "model": str(t.model_path), "task_source": t.source,
        "chain_kind": p.kind.name,
        "model_conversions": list(p.robot.conversions) if p.robot is not None else [],
        "robot": None if p.robot is None else {"base_body": p.robot.base, "end_effector_site": p.robot.site},
        "chain": {"joints": p.chain.n, "spare_joints": p.kind.spare_joints(p.chain.n, t.goal_quat is not None),
                  "singular_margin_rule": p.kind.margin_rule(p.chain.n),
                  "joint_limits_rule": p.kind.limits_rule(p.chain.n)},
        "start": {"joints_deg": _deg(t.start_joints), "base_attitude_quat": [float(x) for x in t.start_quat],
                  "base_attitude_rpy_deg": [float(x) for x in rotation.rpy_deg(t.start_quat)],
                  "ee_position_m": [float(x) for x in p.start_position],
                  "ee_orientation_rpy_deg": [float(x) for x in rotation.rpy_deg(p.start_ee_quat)]},
        "goal": {"position_m": [float(x) for x in t.goal_position],
                 "orientation": "free" if t.goal_quat is None else "held",
                 "orientation_rpy_deg": None if t.goal_quat is None else [float(x) for x in rotation.rpy_deg(t.goal_quat)],
                 "base_attitude_rpy_deg": None if t.goal_base_quat is None else
                 [float(x) for x in rotation.rpy_deg(t.goal_base_quat)],
                 "base_attitude_tol_deg": None if t.goal_base_quat is None else math.degrees(t.goal_base_tol)},
        "limits": {"base_rotation_deg": math.degrees(t.rotation_limit),
                   **{f"{k}_deg": _deg(v) for k, v in t.axis_limits.items()}},
        "spaces": None if p.grid is None else {
            "method": p.spaces_method, "grid_cells": [int(c) for c in p.grid.cells],
            "cell_m": [float(c) for c in p.grid.cell_size], "pgrs_cells": int(p.pgrs.sum()),
            "practical_base_attitudes": int(len(p.practical_quats)), "dropped_by_eq20": int(p.dropped),
            "ball": {"axes": t.ball_axes, "levels": t.ball_levels, "angle_deg": math.degrees(t.rotation_limit)}},
        "path": path, "hold": hold_block(p), "timing": timing_block(p), "predicted": p.predicted(),
        "collision": collision_report(getattr(p, "collision", None), getattr(p, "collision_check", None),
                                      getattr(p, "collision_reroutes", 0)),
        "timings_s": {k: float(v) for k, v in p.timings_s.items()},
        "stages_reused": list(p.stages_reused),
    }


def planner_choice(p) -> dict:
    """Which planner gave the path, and why (the planar report's ``planner_choice``): ``path`` is
    rsplan.planners.spatial's PATH_* words, or None with no path."""
    path = p.choice if p.realizable and p.trajectory is not None else None
    why = p.choice_why if path is not None else f"no path: {p.reason}" + (f" ({p.detail})" if p.detail else "")
    out = {"planner": p.task.planner, "path": path, "why": why, "peak_rotation_deg": None, "limit_margin_deg": None,
           "length_m": None}
    if path is not None:
        pred = p.predicted()
        out["peak_rotation_deg"] = pred["base_rotation_deg_max"]
        out["limit_margin_deg"] = math.degrees(p.task.rotation_limit) - pred["base_rotation_deg_max"]
        ee = p.trajectory.ee_pos
        out["length_m"] = float(np.linalg.norm(np.diff(ee, axis=0), axis=1).sum())
    return out


def hold_block(p) -> dict | None:
    """What the hold planner tried and, with its path, what the path does (deg, m, rad^2)."""
    if getattr(p, "hold", None) is None:
        return None
    out = p.hold.report()
    tr = p.trajectory
    hp = getattr(tr, "path", None) if tr is not None else None
    if hp is not None:
        goal = p.task.goal_base_quat
        final = tr.quat[-1]
        err = None if goal is None else math.degrees(float(np.linalg.norm(rotation.log(rotation.mul(final, rotation.conj(goal))))))
        out.update(goal=int(hp.goal), energy_rad2=hp.energy, joint_length_deg=math.degrees(hp.joint_length),
                   ee_path_length_m=hp.ee_length_m, ee_path="free: the end-effector leaves straight lines",
                   peak_rotation_deg=math.degrees(hp.peak), min_singular_value=hp.sigma_min,
                   ee_final_error_m=hp.ee_final_error_m,
                   final_base_attitude_rpy_deg=[float(x) for x in rotation.rpy_deg(final)],
                   final_base_attitude_error_deg=err)
    return out


def timing_block(p) -> dict:
    """The timing law, the joint limits known (model and task) and, for ``limits``, how many
    segments each kind of limit binds (the planar report's ``timing`` block)."""
    t = p.task
    lim = getattr(p, "timing_limits", None)
    out = {"law": t.law, "segment_duration_s": None if t.law == "limits" else float(t.segment_duration_s),
           "interval_s": float(t.interval_s), "joint_limits": None if lim is None else lim.report()}
    if p.trajectory is not None and t.law == "limits":
        kinds = [s.profile.binding["limit"] for s in p.trajectory.segments]
        out["binding"] = {k: kinds.count(k) for k in sorted(set(kinds))}
    return out
