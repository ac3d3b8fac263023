"""``rsplan plan`` and ``rsplan run`` of a spatial task (issue 14): rsplan.planners.spatial plans it,
sim.physics.spatial executes the plan in MuJoCo, and the report says what was predicted, what was
measured and whether the base stayed within its rotation limit.

The report (``OUT/<name>.json``, ``<name>.<planner>.json`` for ``--planner``, or
``<name>.plan.json`` for plan) has the planar report's leading keys where they mean the same
(``name``, ``realizable``, ``reason``, ``detail``, ``planner``, ``model``, ``task_source``,
``predicted``, ``measured``, ``verdict``, ``failures``, ``timings_s``, ``sim``) and ``kind`` =
"spatial". ``predicted`` and ``measured`` hold ``base_rotation_deg_max``,
``final_base_rotation_deg`` and ``base_attitude_rpy_deg`` {min, max} (deg); ``measured`` also
``base_rotation_diff_from_predicted_deg_max`` (the angle between the measured and the predicted
base attitude), ``linear_momentum_max`` (kg m/s), ``angular_momentum_max`` (kg m^2/s) and
``ee_position_error_m_max``. ``rsplan run`` also writes the recordings ``<name>.rrd``
(sim.recording.spatial_rrd) and ``<name>.mcap`` (sim.recording.spatial_mcap); ``--no-record``: not.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from rsplan.core import rotation
from rsplan.core.errors import TaskError

FAIL, PASS, UNREALIZABLE = "fail", "pass", "unrealizable"


def is_spatial_task(task) -> bool:
    from rsplan.tasks.spatial import SpatialTask

    return isinstance(task, SpatialTask)


def spatial_planner(task, planner):
    """``task`` with ``planner`` (a spatial task has the attitude-aware and the paper planner)."""
    import dataclasses

    from rsplan.tasks.spatial import PLANNERS as SPATIAL

    if planner is not None and planner not in SPATIAL:
        raise TaskError(f"--planner {planner}: a spatial task is planned by {' or '.join(SPATIAL)}")
    return task if planner is None else dataclasses.replace(task, planner=planner)


def _deg(v):
    return [float(x) for x in np.degrees(v)]


def plan_report(p) -> dict:
    """The spatial plan's report (the module docstring)."""
    t = p.task
    path = None
    if p.waypoints is not None:
        segs = [{"from_m": [float(x) for x in a], "to_m": [float(x) for x in b],
                 "d_linear_m": float(np.linalg.norm(b - a))} for a, b in zip(p.waypoints[:-1], p.waypoints[1:])]
        path = {"segments": segs, "cells": int(len(p.cell_path)), "redundancy": p.redundancy}
    return {
        "name": t.name, "kind": "spatial", "realizable": p.realizable, "reason": p.reason, "detail": p.detail,
        "planner": t.planner, "model": str(t.model_path), "task_source": t.source,
        "chain_kind": p.kind.name,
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
        "path": path, "predicted": p.predicted(), "timings_s": {k: float(v) for k, v in p.timings_s.items()},
        "stages_reused": list(p.stages_reused),
    }


def measured_of(r) -> dict:
    """The report's ``measured`` block of a sim.physics.spatial.SpatialRun (``rsplan run`` and each
    sample of ``rsplan sweep``)."""
    return {"base_rotation_deg_max": r.rotation_deg_max, "final_base_rotation_deg": r.final_rotation_deg,
            "base_attitude_rpy_deg": r.base_rpy_deg, "base_rotation_diff_from_predicted_deg_max": r.diff_deg_max,
            "linear_momentum_max": r.linear_momentum_max, "angular_momentum_max": r.angular_momentum_max,
            "ee_position_error_m_max": r.ee_position_error_m_max}


def judge(p, measured: dict) -> list[str]:
    """The failures of a measured run (empty: pass): the base limits, measured = predicted, momentum,
    the end-effector's error (the task's [sim] tolerances)."""
    from rsplan.planners.spatial import limit_problems

    t, sim = p.task, p.task.sim
    out = limit_problems(t, measured)
    checks = [("base rotation measured - predicted", measured["base_rotation_diff_from_predicted_deg_max"],
               sim.rotation_tol_deg, "deg"),
              ("linear momentum", measured["linear_momentum_max"], sim.linear_momentum_tol, "kg m/s"),
              ("angular momentum", measured["angular_momentum_max"], sim.angular_momentum_tol, "kg m^2/s"),
              ("end-effector position error", measured["ee_position_error_m_max"], sim.ee_position_tol_m, "m")]
    out += [f"{what} {value:.3g} {unit} > {limit:g} {unit}" for what, value, limit, unit in checks if value > limit]
    return out


def run_spatial(task, out_dir, *, planner: str | None = None, progress=None, simulate: bool = True,
                record: bool = False, shared=None) -> dict:
    """Plan (and with ``simulate``, execute and judge) a spatial task; write and return its report
    (``record``: and the recordings ``<name>.rrd`` and ``.mcap``), as one set of files."""
    from rsplan.core.jsonio import json_text
    from rsplan.planners.spatial import plan_spatial

    from sim.recording.files import RunFiles, run_name
    from sim.physics.spatial import execute

    name = run_name(task, planner) if simulate else f"{run_name(task, planner)}.plan"
    files = RunFiles(out_dir, name)
    files.check()
    if planner is not None:
        task = dataclasses.replace(task, planner=planner)
    try:
        p = plan_spatial(task, progress=progress, shared=shared)
        report = plan_report(p)
        report.update(measured=None, verdict=UNREALIZABLE if not p.realizable else None, failures=[], sim=None)
        if simulate and p.trajectory is not None:
            if progress is not None:
                progress(f"simulating: {p.trajectory.duration_s:g} s in MuJoCo, {task.sim.integrator} at "
                         f"{task.sim.timestep_s * 1e3:g} ms")
            sim = task.sim
            r = execute(task.model_path, p.trajectory, integrator=sim.integrator, timestep_s=sim.timestep_s,
                        kp=sim.kp, kd=sim.kd, controller_path=sim.controller_model, changes=sim.perturb,
                        joint_offsets_deg=sim.start_joints_offset_deg)
            measured = measured_of(r)
            failures = judge(p, measured)
            report.update(measured=measured, failures=failures, verdict=FAIL if failures else PASS,
                          sim={"integrator": sim.integrator, "timestep_s": r.timestep_s, "steps": r.steps,
                               "wall_s": r.wall_s, "real_time_factor": r.steps * r.timestep_s / r.wall_s,
                               "controller_model": None if sim.controller_model is None else str(sim.controller_model),
                               "perturb": {label: list(v) for label, v in sim.perturb},
                               "start_joints_offset_deg": (None if sim.start_joints_offset_deg is None
                                                           else list(sim.start_joints_offset_deg))})
        if record and report["measured"] is not None:
            from sim.physics.spatial import build_spatial_plant
            from sim.recording.spatial_mcap import write_spatial_mcap
            from sim.recording.spatial_rrd import write_spatial_rrd

            if progress is not None:
                progress("recording: the Rerun and MCAP files")
            report["logs"] = {"mcap": str(files.finals["mcap"]), "rrd": str(files.finals["rrd"])}
            plant = build_spatial_plant(task.model_path, p.chain)
            write_spatial_rrd(files.temp("rrd"), p, r, plant, report)
            write_spatial_mcap(files.temp("mcap"), p, r, plant, report)
        with open(files.temp("json"), "w", encoding="utf-8") as fh:
            fh.write(json_text(report))
        files.commit()
    except BaseException:
        files.discard()  # nothing half-written stays (the previous set of this name is kept)
        raise
    report["report"] = str(files.finals["json"])
    return report


def summary(report: dict) -> str:
    """The console's lines for a spatial report."""
    lines = [f"{report['name']}: spatial task, {report['planner']} planner: {report['reason']}"
             + (f" ({report['detail']})" if report.get("detail") else "")]
    sp = report.get("spaces")
    if sp:
        lines.append(f"  spatial PGRS: {sp['pgrs_cells']} of {np.prod(sp['grid_cells'])} cells ({sp['method']}), "
                     f"{sp['practical_base_attitudes']} base attitudes within {sp['ball']['angle_deg']:g} deg")
    if report.get("path"):
        segs = report["path"]["segments"]
        lines.append(f"  path: {len(segs)} segment{'s' if len(segs) != 1 else ''}, "
                     f"{sum(s['d_linear_m'] for s in segs):.4f} m, joint rates by {report['path']['redundancy']}")
    for key in ("predicted", "measured"):
        b = report.get(key)
        if b:
            lines.append(f"  {key}: peak base rotation {b['base_rotation_deg_max']:.4f} deg (limit "
                         f"{report['limits']['base_rotation_deg']:g} deg)")
    m = report.get("measured")
    if m:
        lines.append(f"  measured - predicted {m['base_rotation_diff_from_predicted_deg_max']:.2e} deg, momentum "
                     f"{m['linear_momentum_max']:.1e} kg m/s, {m['angular_momentum_max']:.1e} kg m^2/s, "
                     f"end-effector error {m['ee_position_error_m_max']:.1e} m")
    for f in report.get("failures") or []:
        lines.append(f"  failed: {f}")
    return "\n".join(lines)
