"""The recordings of a spatial run: ``OUT/<name>.rrd`` (Rerun, :func:`write_spatial_rrd`) and
``OUT/<name>.mcap`` (Foxglove and Rerun, :func:`write_spatial_mcap`).

**The Rerun recording.** What it holds, over the ``sim_time`` timeline (the run's samples, every 10 ms):

- ``/world/bodies/<body>``: each body's world pose as MuJoCo measured it, with its MJCF geoms
  (capsules, boxes, cylinders, spheres, ellipsoids: sim.recording.rundata's scene, drawn as the planar
  recording draws them), so the 3-D arm and its base turn as they did;
- ``/world/path``: the planned end-effector path (the segments' waypoints), ``/world/ee``: the
  measured end-effector, ``/world/pgrs``: the spatial PGRS's cell centres as points;
- ``/plots/base_rotation_deg/{measured, predicted, limit}``: the base's rotation angle from its
  start attitude, deg, with the task's limit;
- ``/plots/base_rpy_deg/{roll, pitch, yaw}``: the base's roll, pitch and yaw, deg, with the
  bounds the task gives (``roll_min``, ``roll_max``, ...);
- ``/run/report``: the report's JSON as text;
- where the plan declares geom pairs: ``/plots/clearance/{pair<i>_<label>, margin}`` (m) and
  ``/world/clearance/closest``, the closest pair's closest points at its closest moment
  (sim.recording.rrd.log_clearance).

**The MCAP recording**, in the encoding and conventions of the planar one (sim.recording.mcapfile:
Foxglove Protobuf, log time = simulation time in ns from the run's start). Topics:

- ``/tf`` foxglove.FrameTransforms: world -> each body, the measured poses at the samples;
- ``/scene/robot`` foxglove.SceneUpdate: the MJCF's geoms, frame-locked to the bodies;
- ``/scene/path`` foxglove.SceneUpdate: the planned end-effector path in the world frame;
- ``/pgrs`` foxglove.PointCloud: the spatial PGRS's cell centres, world frame (subsampled as the
  Rerun recording's);
- ``/base`` rsplan.SpatialBase: the base's rotation angle measured and predicted, its limit,
  measured - predicted, and roll, pitch, yaw, deg;
- where the plan declares geom pairs, ``/clearance`` and ``/scene/clearance``
  (sim.recording.mcapfile.write_clearance).

Attachments: the task file and the JSON report.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from rsplan.core import rotation
from rsplan.core.jsonio import json_text, without_wall_times

from sim.recording.mcapfile import (cloud_message, foxglove_classes, message_classes, pose_tf, registrar, scene_robot,
    write_clearance)
from sim.recording.rrd import TIMELINE, geom_archetype, log_clearance
from sim.recording.rundata import clearance_info, scene_from_model

PGRS_POINTS_MAX = 20_000  # at most this many PGRS cell centres are drawn (every k-th beyond)


def _series(rr, rec, path, times, values, name, color):
    rec.log(path, rr.SeriesLines(names=name, colors=[color], widths=2.0), static=True)
    rec.send_columns(path, indexes=[times], columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))


def blueprint(clearance: bool = False):
    """The 3-D view beside one plot per unit (the rotation angle with its limit; roll, pitch, yaw;
    with ``clearance``, the geom pairs' clearance) and the report."""
    import rerun.blueprint as rrb

    extra = [rrb.TimeSeriesView(origin="/plots/clearance", name="clearance of the geom pairs, margin (m)")] \
        if clearance else []
    return rrb.Blueprint(rrb.Horizontal(
        rrb.Spatial3DView(origin="/world", name="arm, path and spatial PGRS (m)"),
        rrb.Vertical(rrb.TimeSeriesView(origin="/plots/base_rotation_deg", name="base rotation from the start (deg)"),
                     rrb.TimeSeriesView(origin="/plots/base_rpy_deg", name="base roll, pitch, yaw (deg)"),
                     *extra, rrb.TextDocumentView(origin="/run/report", name="report")),
        column_shares=[3, 2]), rrb.TimePanel(state="collapsed"), collapse_panels=True)


def write_spatial_rrd(path: Path, plan, run, plant, report: dict) -> None:
    """Write the recording of spatial ``run`` (sim.physics.spatial.SpatialRun) of ``plan`` to ``path``."""
    import rerun as rr

    rec = rr.RecordingStream("rsplan", send_properties=True)
    rec.save(str(path), default_blueprint=blueprint(getattr(run, "clearance", None) is not None))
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
    rec.log("/run/report", rr.TextDocument(f"```json\n{json.dumps(without_wall_times(report), indent=2)}\n```",
                                           media_type="text/markdown"),
            static=True)
    cl = getattr(run, "clearance", None)
    if cl is not None:
        log_clearance(rr, rec, times, np.round(run.sample_t * 1e9).astype("int64"), cl.sample_m, clearance_info(cl),
                      root="/world", radius=0.012)


SPATIAL = {"SpatialBase": ["rotation_measured_deg", "rotation_predicted_deg", "rotation_limit_deg",
                           "rotation_diff_from_predicted_deg", "roll_deg", "pitch_deg", "yaw_deg"]}
TOPICS = ("/tf", "/scene/robot", "/scene/path", "/pgrs", "/base")


class _Scene:
    """What sim.recording.mcapfile.scene_robot reads: the geoms and the body (frame) names."""

    def __init__(self, bodies, geoms):
        self.bodies, self.geoms = bodies, geoms


def write_spatial_mcap(path: Path, plan, run, plant, report: dict) -> None:
    """Write the MCAP of spatial ``run`` (sim.physics.spatial.SpatialRun) of ``plan`` to ``path``."""
    from mcap.writer import CompressionType, Writer

    fg = foxglove_classes()
    Base = message_classes("rsplan/spatial.proto", SPATIAL)["SpatialBase"]
    names = list(plant.chain.body_names)
    _, geoms, _, _ = scene_from_model(plant.model, names, plant.chain.site_name)
    with open(path, "wb") as fh:
        w = Writer(fh, compression=CompressionType.ZSTD, enable_crcs=True, enable_data_crcs=True)
        w.start(profile="", library="rsplan sim.recording.spatial")
        channel = registrar(w)
        ch = {"/tf": channel("/tf", fg["FrameTransforms"]), "/scene/robot": channel("/scene/robot", fg["SceneUpdate"]),
              "/scene/path": channel("/scene/path", fg["SceneUpdate"]),
              "/pgrs": channel("/pgrs", fg["PointCloud"], {"frame": "world", "points": "spatial PGRS cell centres"}),
              "/base": channel("/base", Base, {"units": "deg", "rpy": "R = Rz(yaw) Ry(pitch) Rx(roll)"})}
        robot = scene_robot(_Scene(names, geoms), fg["SceneUpdate"])
        del robot.entities[-1]  # the planar recording's representation-space marker
        w.add_message(ch["/scene/robot"], 0, robot.SerializeToString(), 0)
        w.add_message(ch["/scene/path"], 0, _path(plan, fg).SerializeToString(), 0)
        if plan.pgrs is not None and plan.pgrs.any():
            idx = np.flatnonzero(plan.pgrs.ravel())
            pts = plan.grid.centres()[idx[::max(1, math.ceil(len(idx) / PGRS_POINTS_MAX))]]
            cloud = cloud_message(fg["PointCloud"], fg["PackedElementField"], "world", pts,
                                  np.tile([90, 160, 230, 160], (len(pts), 1)))
            w.add_message(ch["/pgrs"], 0, cloud.SerializeToString(), 0)
        _samples(w, ch, run, names, fg, Base, math.degrees(plan.task.rotation_limit))
        cl = getattr(run, "clearance", None)
        if cl is not None:
            write_clearance(w, channel, fg, np.round(run.sample_t * 1e9).astype("int64"), cl.sample_m,
                            clearance_info(cl))
        end = int(round(run.sample_t[-1] * 1e9)) if len(run.sample_t) else 0
        w.add_attachment(create_time=0, log_time=0, name=f"{plan.task.name}.toml", media_type="application/toml",
                         data=plan.task.text.encode("utf-8"))
        w.add_attachment(create_time=0, log_time=end, name=f"{plan.task.name}.json", media_type="application/json",
                         data=json_text(without_wall_times(report)).encode("utf-8"))
        w.add_metadata("rsplan.run", {"kind": "spatial", "verdict": str(report.get("verdict")),
                                      "base_rotation_deg_max": str(run.rotation_deg_max)})
        w.finish()


def _path(plan, fg):
    msg = fg["SceneUpdate"]()
    ent = msg.entities.add(frame_id="world", id="path", frame_locked=True)
    ent.timestamp.FromNanoseconds(0)
    if plan.waypoints is not None and len(plan.waypoints) >= 2:
        ln = ent.lines.add(type=fg["LinePrimitive"].LINE_STRIP, thickness=0.01, scale_invariant=False)
        ln.pose.orientation.w = 1.0
        for p in plan.waypoints:
            q = ln.points.add()
            q.x, q.y, q.z = (float(v) for v in p)
        ln.color.r, ln.color.g, ln.color.b, ln.color.a = 1.0, 0.85, 0.1, 1.0
    return msg


def _samples(w, ch, run, names, fg, Base, limit_deg: float):
    tf = fg["FrameTransforms"]()
    moving = [tf.transforms.add(parent_frame_id="world", child_frame_id=n) for n in names]
    base = Base(rotation_limit_deg=limit_deg)
    pos, quat = run.body_pos.tolist(), rotation.to_xyzw(run.body_quat).tolist()
    for k, t in enumerate(run.sample_t):
        ns = int(round(float(t) * 1e9))
        for tr, p, q in zip(moving, pos[k], quat[k]):
            tr.timestamp.FromNanoseconds(ns)
            pose_tf(tr, p, q)
        w.add_message(ch["/tf"], ns, tf.SerializeToString(), ns)
        base.timestamp.FromNanoseconds(ns)
        base.rotation_measured_deg = float(run.sample_rotation_deg[k])
        base.rotation_predicted_deg = float(run.sample_predicted_deg[k])
        base.rotation_diff_from_predicted_deg = float(run.sample_diff_deg[k])
        base.roll_deg, base.pitch_deg, base.yaw_deg = (float(v) for v in run.sample_rpy_deg[k])
        w.add_message(ch["/base"], ns, base.SerializeToString(), ns)
