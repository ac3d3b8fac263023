"""The spatial plan's JSON report (``<name>.plan.json``; ``rsplan run`` adds the measured blocks).
Its keys are a contract: add keys, never rename them. Degrees at this edge only.

It has the planar report's leading keys where they mean the same (``name``, ``realizable``,
``reason``, ``reason_kind``, ``detail``, ``planner``, ``model``, ``task_source``, ``predicted``,
``timings_s``) and ``kind`` = "spatial". ``timing`` is the planar report's block (the law, the
joint limits, for ``limits`` what binds); each path segment has its ``duration_s`` (and, for
``limits``, its ``binding``). ``predicted`` holds ``base_rotation_deg_max``,
``final_base_rotation_deg`` and ``base_attitude_rpy_deg`` {min, max} (deg).
"""
from __future__ import annotations

import math

import numpy as np

from rsplan.core import rotation
from rsplan.core.outcome import reason_kind


def _deg(v):
    return [float(x) for x in np.degrees(v)]


def plan_report(p) -> dict:
    """The spatial plan's report (the module docstring)."""
    t = p.task
    path = None
    if p.waypoints is not None:
        segs = [{"from_m": [float(x) for x in a], "to_m": [float(x) for x in b],
                 "d_linear_m": float(np.linalg.norm(b - a))} for a, b in zip(p.waypoints[:-1], p.waypoints[1:])]
        if p.trajectory is not None and len(p.trajectory.segments) == len(segs):
            for out, s in zip(segs, p.trajectory.segments):
                out["duration_s"] = float(s.profile.duration_s)
                binding = getattr(s.profile, "binding", None)
                if binding is not None:  # the limits law: the limit that binds the segment
                    out["binding"] = dict(binding)
        path = {"segments": segs, "cells": int(len(p.cell_path)), "redundancy": p.redundancy,
                "avoid_joint_limits": bool(p.avoid_limits)}
    return {
        "name": t.name, "kind": "spatial", "realizable": p.realizable, "reason": p.reason, "detail": p.detail,
        "reason_kind": reason_kind(p.reason),
        "planner": t.planner, "model": str(t.model_path), "task_source": t.source,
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
                 "orientation_rpy_deg": None if t.goal_quat is None else [float(x) for x in rotation.rpy_deg(t.goal_quat)]},
        "limits": {"base_rotation_deg": math.degrees(t.rotation_limit),
                   **{f"{k}_deg": _deg(v) for k, v in t.axis_limits.items()}},
        "spaces": None if p.grid is None else {
            "method": p.spaces_method, "grid_cells": [int(c) for c in p.grid.cells],
            "cell_m": [float(c) for c in p.grid.cell_size], "pgrs_cells": int(p.pgrs.sum()),
            "practical_base_attitudes": int(len(p.practical_quats)), "dropped_by_eq20": int(p.dropped),
            "ball": {"axes": t.ball_axes, "levels": t.ball_levels, "angle_deg": math.degrees(t.rotation_limit)}},
        "path": path, "timing": timing_block(p), "predicted": p.predicted(),
        "timings_s": {k: float(v) for k, v in p.timings_s.items()},
        "stages_reused": list(p.stages_reused),
    }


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
