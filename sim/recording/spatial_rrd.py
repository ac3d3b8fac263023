"""The Rerun recording of a spatial run (issue 14, item 6): ``OUT/<name>.rrd``.

What it holds, over the ``sim_time`` timeline (the run's samples, every 10 ms):

- ``/world/bodies/<body>``: each body's world pose as MuJoCo measured it, with its MJCF geoms
  (capsules, boxes, cylinders, spheres, ellipsoids: sim.recording.rundata's scene, drawn as the planar
  recording draws them), so the 3-D arm and its base turn as they did;
- ``/world/path``: the planned end-effector path (the segments' waypoints), ``/world/ee``: the
  measured end-effector, ``/world/pgrs``: the spatial PGRS's cell centres as points;
- ``/plots/base_rotation_deg/{measured, predicted, limit}``: the base's rotation angle from its
  start attitude, deg, with the task's limit;
- ``/plots/base_rpy_deg/{roll, pitch, yaw}``: the base's roll, pitch and yaw, deg, with the
  bounds the task gives (``roll_min``, ``roll_max``, ...);
- ``/run/report``: the report's JSON as text.

The MCAP of the same run: sim.recording.spatial_mcap.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from rsplan.core import rotation

from sim.recording.rrd import TIMELINE, geom_archetype
from sim.recording.rundata import scene_from_model

PGRS_POINTS_MAX = 20_000  # at most this many PGRS cell centres are drawn (every k-th beyond)


def _series(rr, rec, path, times, values, name, color):
    rec.log(path, rr.SeriesLines(names=name, colors=[color], widths=2.0), static=True)
    rec.send_columns(path, indexes=[times], columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))


def blueprint():
    """The 3-D view beside one plot per unit (the rotation angle with its limit; roll, pitch, yaw)
    and the report."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(rrb.Horizontal(
        rrb.Spatial3DView(origin="/world", name="arm, path and spatial PGRS (m)"),
        rrb.Vertical(rrb.TimeSeriesView(origin="/plots/base_rotation_deg", name="base rotation from the start (deg)"),
                     rrb.TimeSeriesView(origin="/plots/base_rpy_deg", name="base roll, pitch, yaw (deg)"),
                     rrb.TextDocumentView(origin="/run/report", name="report")),
        column_shares=[3, 2]), rrb.TimePanel(state="collapsed"), collapse_panels=True)


def write_spatial_rrd(path: Path, plan, run, plant, report: dict) -> None:
    """Write the recording of spatial ``run`` (sim.physics.spatial.SpatialRun) of ``plan`` to ``path``."""
    import rerun as rr

    rec = rr.RecordingStream("rsplan", send_properties=True)
    rec.save(str(path), default_blueprint=blueprint())
    try:
        _log(rr, rec, plan, run, plant, report)
        rec.flush()
    finally:
        rec.disconnect()


def _log(rr, rec, plan, run, plant, report):
    rec.send_recording_name(plan.task.name)
    times = rr.TimeColumn(TIMELINE, duration=np.round(run.sample_t * 1e9).astype("int64").astype("timedelta64[ns]"))
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    names = list(plant.chain.body_names)
    _, geoms, _, _ = scene_from_model(plant.model, names, plant.chain.site_name)
    for i, name in enumerate(names):
        p = f"/world/bodies/{name}"
        rec.send_columns(p, indexes=[times], columns=rr.Transform3D.columns(
            translation=run.body_pos[:, i], quaternion=rotation.to_xyzw(run.body_quat[:, i])))
    for g in geoms:
        gp = f"/world/bodies/{names[g.body]}/geoms/{g.name}"
        rec.log(gp, rr.Transform3D(translation=g.pos, quaternion=g.quat), static=True)
        rec.log(gp, geom_archetype(rr, g), static=True)
    if plan.waypoints is not None:
        w = np.asarray(plan.waypoints, dtype=float)
        labels = ["start"] + [""] * (len(w) - 2) + ["goal"]
        rec.log("/world/path", rr.LineStrips3D([w], radii=[0.008], colors=[(250, 210, 30)]),
                rr.Points3D(w, radii=[0.02], colors=[(250, 210, 30)], labels=labels, show_labels=True), static=True)
    rec.send_columns("/world/ee", indexes=[times], columns=rr.Points3D.columns(
        positions=run.ee_pos, radii=np.full(len(run.sample_t), 0.015)))
    if plan.pgrs is not None and plan.pgrs.any():
        idx = np.flatnonzero(plan.pgrs.ravel())
        idx = idx[::max(1, math.ceil(len(idx) / PGRS_POINTS_MAX))]
        pts = plan.grid.centres()[idx]
        rec.log("/world/pgrs", rr.Points3D(pts, radii=[float(np.min(plan.grid.cell_size)) * 0.06],
                                           colors=[(90, 160, 230, 90)]), static=True)
    lim = math.degrees(plan.task.rotation_limit)
    _series(rr, rec, "/plots/base_rotation_deg/measured", times, run.sample_rotation_deg, "measured (MuJoCo)",
            (30, 120, 220))
    _series(rr, rec, "/plots/base_rotation_deg/predicted", times, run.sample_predicted_deg, "predicted", (240, 150, 30))
    _series(rr, rec, "/plots/base_rotation_deg/limit", times, np.full(len(run.sample_t), lim), "limit", (200, 40, 40))
    colors = {"roll": (220, 60, 60), "pitch": (60, 170, 60), "yaw": (60, 90, 220)}
    for i, axis in enumerate(("roll", "pitch", "yaw")):
        _series(rr, rec, f"/plots/base_rpy_deg/{axis}", times, run.sample_rpy_deg[:, i], axis, colors[axis])
        if axis in plan.task.axis_limits:
            for side, v in zip(("min", "max"), plan.task.axis_limits[axis]):
                _series(rr, rec, f"/plots/base_rpy_deg/{axis}_{side}", times, np.full(len(run.sample_t), math.degrees(v)),
                        f"{axis} {side}", (150, 150, 150))
    rec.log("/run/report", rr.TextDocument(f"```json\n{json.dumps(report, indent=2)}\n```", media_type="text/markdown"),
            static=True)
