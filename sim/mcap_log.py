"""The MCAP recording of a run, for Foxglove (and Rerun, which reads Foxglove Protobuf from MCAP).

Encoding: Protobuf. Foxglove reads its well-known schemas in JSON and Protobuf alike, but Rerun's
MCAP importer decodes Foxglove *Protobuf* messages (FrameTransforms -> Transform3D, PointCloud ->
Points3D) and reflects any other Protobuf schema into typed fields, while JSON channels reach
Rerun only as raw bytes. Protobuf is also several times smaller than JSON for these numeric
streams. The cost is one dependency, ``foxglove-schemas-protobuf`` (Foxglove's own generated
classes, so the schema names and fields are exactly Foxglove's), which brings ``protobuf``.

Topics (log time = simulation time in ns from the start of the run):

- ``/tf`` foxglove.FrameTransforms: world -> base -> link ... -> end_effector, plus world -> rs
  (the representation-space frame, offset beside the robot) and rs -> ee_rs (the measured
  end-effector pose (x, y, Psi_e) drawn in that space);
- ``/scene/robot`` foxglove.SceneUpdate: each body's geoms from the MJCF (boxes, cylinders,
  spheres; a capsule is a cylinder and two spheres), frame-locked to the body frames;
- ``/scene/path`` foxglove.SceneUpdate: the planned path, in the world plane and in the rs frame;
- ``/pgrs`` foxglove.PointCloud: PGRS cell centres in the rs frame (x m, y m, z = Psi_e rad),
  subsampled when large (the channel metadata says how);
- ``/base_attitude``, ``/momentum``, ``/joints``, ``/tracking``: rsplan.* Protobuf messages with
  one field per plotted number (units in the field names; joint order in channel metadata).

Attachments: the task file (``<name>.toml``) and the JSON report (``<name>.json``). Metadata:
``rsplan.recording`` (rates, decimation, conventions) and ``rsplan.run`` (verdict and extremes).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from rsplan import rotation

from rsplan.jsonio import json_text as report_json

from .rundata import ordinal

PROTO_PACKAGE = "rsplan"
TOPICS = ("/tf", "/scene/robot", "/scene/path", "/pgrs", "/base_attitude", "/momentum", "/joints",
          "/tracking")

_telemetry = None


def _telemetry_classes():
    """rsplan.* message classes, built at run time from a FileDescriptorProto (no protoc step)."""
    global _telemetry
    if _telemetry is not None:
        return _telemetry
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory, timestamp_pb2

    F = descriptor_pb2.FieldDescriptorProto
    fp = descriptor_pb2.FileDescriptorProto(name="rsplan/telemetry.proto", package=PROTO_PACKAGE,
                                            syntax="proto3")
    fp.dependency.append("google/protobuf/timestamp.proto")
    specs = {
        "BaseAttitude": ["measured_deg", "predicted_deg", "diff_from_predicted_deg", "tilt_deg",
                         "limit_lo_deg", "limit_hi_deg", "practical_lo_deg", "practical_hi_deg"],
        "Momentum": ["linear_x_kg_m_s", "linear_y_kg_m_s", "linear_z_kg_m_s", "linear_norm_kg_m_s",
                     "angular_x_kg_m2_s", "angular_y_kg_m2_s", "angular_z_kg_m2_s", "angular_norm_kg_m2_s",
                     "com_drift_m"],
        "Joints": ["*angle_deg", "*rate_deg_s", "*ref_angle_deg", "*ref_rate_deg_s", "*torque_nm"],
        "TrackingErrors": ["*joint_error_deg", "ee_position_error_m", "ee_attitude_error_deg",
                           "base_attitude_diff_deg"],
    }
    for name, fields in specs.items():
        m = fp.message_type.add(name=name)
        m.field.add(name="timestamp", number=1, type=F.TYPE_MESSAGE, label=F.LABEL_OPTIONAL,
                    type_name=".google.protobuf.Timestamp")
        for i, f in enumerate(fields):
            rep = f.startswith("*")
            m.field.add(name=f.lstrip("*"), number=i + 2, type=F.TYPE_DOUBLE,
                        label=F.LABEL_REPEATED if rep else F.LABEL_OPTIONAL)
    pool = descriptor_pool.DescriptorPool()
    ts = descriptor_pb2.FileDescriptorProto()
    timestamp_pb2.DESCRIPTOR.CopyToProto(ts)
    pool.Add(ts)
    pool.Add(fp)
    _telemetry = {name: message_factory.GetMessageClass(pool.FindMessageTypeByName(f"{PROTO_PACKAGE}.{name}"))
                  for name in specs}
    return _telemetry


def _file_descriptor_set(cls) -> bytes:
    """The schema data MCAP wants for Protobuf: a FileDescriptorSet with every dependency."""
    from google.protobuf import descriptor_pb2

    out = descriptor_pb2.FileDescriptorSet()
    seen: set[str] = set()

    def add(fd):
        for dep in fd.dependencies:
            if dep.name not in seen:
                seen.add(dep.name)
                add(dep)
        fd.CopyToProto(out.file.add())

    add(cls.DESCRIPTOR.file)
    return out.SerializeToString()


def _color(msg, rgba):
    msg.r, msg.g, msg.b, msg.a = (float(c) for c in rgba)


def _pose(msg, pos, quat_xyzw):
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in pos)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = (float(v) for v in quat_xyzw)


def rs_offset(data) -> np.ndarray:
    """Where the rs frame sits in the world frame: beside the robot, clear of the grid."""
    grid = data.report.get("grid") or {}
    sx = float((grid.get("size") or [16.0])[0])
    return np.array([sx + 4.0, 0.0, 0.0])


def _scene_robot(data, SceneUpdate):
    msg = SceneUpdate()
    for g in data.geoms:
        ent = msg.entities.add(frame_id=data.bodies[g.body], id=f"geom/{g.name}", frame_locked=True)
        ent.timestamp.FromNanoseconds(0)
        kv = ent.metadata.add()
        kv.key, kv.value = "mjcf_geom", f"{g.name} ({g.kind})"
        s = g.size
        if g.kind == "box":
            c = ent.cubes.add()
            _pose(c.pose, g.pos, g.quat)
            c.size.x, c.size.y, c.size.z = (2 * float(v) for v in s[:3])
            _color(c.color, g.rgba)
        elif g.kind in ("cylinder", "capsule"):
            c = ent.cylinders.add(bottom_scale=1.0, top_scale=1.0)
            _pose(c.pose, g.pos, g.quat)
            c.size.x = c.size.y = 2 * float(s[0])
            c.size.z = 2 * float(s[1])
            _color(c.color, g.rgba)
            if g.kind == "capsule":
                axis = rotation.rotate(g.quat_wxyz, [0.0, 0.0, float(s[1])])
                for sign in (-1.0, 1.0):
                    sp = ent.spheres.add()
                    _pose(sp.pose, g.pos + sign * axis, g.quat)
                    sp.size.x = sp.size.y = sp.size.z = 2 * float(s[0])
                    _color(sp.color, g.rgba)
        else:  # sphere, ellipsoid
            sp = ent.spheres.add()
            _pose(sp.pose, g.pos, g.quat)
            r = s[:3] if g.kind == "ellipsoid" else [s[0]] * 3
            sp.size.x, sp.size.y, sp.size.z = (2 * float(v) for v in r)
            _color(sp.color, g.rgba)
    ent = msg.entities.add(frame_id="ee_rs", id="ee_rs", frame_locked=True)
    ent.timestamp.FromNanoseconds(0)
    sp = ent.spheres.add()
    _pose(sp.pose, [0, 0, 0], [0, 0, 0, 1])
    sp.size.x = sp.size.y = sp.size.z = 0.3
    _color(sp.color, [1.0, 0.1, 0.1, 1.0])
    return msg


def _scene_path(data, SceneUpdate, LinePrimitive):
    msg = SceneUpdate()
    w = data.waypoints
    for frame, pts, rgba in (("world", np.c_[w[:, :2], np.zeros(len(w))], [1.0, 0.85, 0.1, 1.0]),
                             ("rs", w, [1.0, 0.85, 0.1, 1.0])):
        ent = msg.entities.add(frame_id=frame, id=f"path/{frame}", frame_locked=True)
        ent.timestamp.FromNanoseconds(0)
        if len(pts) >= 2:
            ln = ent.lines.add(type=LinePrimitive.LINE_STRIP, thickness=0.05, scale_invariant=False)
            _pose(ln.pose, [0, 0, 0], [0, 0, 0, 1])
            for p in pts:
                q = ln.points.add()
                q.x, q.y, q.z = (float(v) for v in p)
            _color(ln.color, rgba)
        for p in pts:
            sp = ent.spheres.add()
            _pose(sp.pose, p, [0, 0, 0, 1])
            sp.size.x = sp.size.y = sp.size.z = 0.15
            _color(sp.color, rgba)
    return msg


def _pgrs_cloud(data, PointCloud, PackedElementField):
    msg = PointCloud(frame_id="rs", point_stride=12)
    msg.timestamp.FromNanoseconds(0)
    _pose(msg.pose, [0, 0, 0], [0, 0, 0, 1])
    for i, name in enumerate("xyz"):
        msg.fields.add(name=name, offset=4 * i, type=PackedElementField.FLOAT32)
    msg.data = np.ascontiguousarray(data.pgrs_points, dtype="<f4").tobytes()
    return msg


def _foxglove():
    """Foxglove's generated message classes, by name (imported when a file is written)."""
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
    from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
    from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
    from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    return {"FrameTransforms": FrameTransforms, "LinePrimitive": LinePrimitive,
            "PackedElementField": PackedElementField, "PointCloud": PointCloud, "SceneUpdate": SceneUpdate}


def _channels(w, data, fg, tel) -> dict:
    """Register every topic (schema, channel metadata) with the writer; topic -> channel id."""
    schemas: dict[str, int] = {}

    def channel(topic, cls, meta=None):
        name = cls.DESCRIPTOR.full_name
        if name not in schemas:
            schemas[name] = w.register_schema(name=name, encoding="protobuf", data=_file_descriptor_set(cls))
        return w.register_channel(topic=topic, message_encoding="protobuf", schema_id=schemas[name],
                                  metadata={k: str(v) for k, v in (meta or {}).items()})

    rec = data.metadata()
    off = rs_offset(data)
    jn = ",".join(data.joint_names)
    return {
        "/tf": channel("/tf", fg["FrameTransforms"], {
            "frames": "world -> " + " -> ".join(data.bodies) + f" -> {data.ee_name}; world -> rs -> ee_rs",
            "world": "MuJoCo world frame; the system CoM starts at its origin",
            "rs": (f"representation space drawn at world + ({off[0]:g}, {off[1]:g}, {off[2]:g}) m: "
                   "x m, y m, z = Psi_e in rad"),
            "rate_hz": rec["rate_hz"], "decimation": rec["decimation"]}),
        "/scene/robot": channel("/scene/robot", fg["SceneUpdate"], {
            "source": "geoms of the compiled MjModel (type, size, pose in body, rgba)",
            "capsules": "drawn as a cylinder and two spheres",
            "skipped_geoms": rec["skipped_geoms"]}),
        "/scene/path": channel("/scene/path", fg["SceneUpdate"], {
            "content": "planned path corners, straight between: in the world plane (z = 0) and in rs"}),
        "/pgrs": channel("/pgrs", fg["PointCloud"], {
            "content": "PGRS cell centres (x m, y m, z = Psi_e rad) in the rs frame",
            "cells_total": data.pgrs_total, "cells_shown": len(data.pgrs_points),
            "subsampled": "true" if data.pgrs_every > 1 else "false",
            "subsample_rule": (f"every {ordinal(data.pgrs_every)} cell along x, y and Psi_e" if data.pgrs_every > 1
                               else "all cells"),
            "cell_size": ", ".join(f"{c:g}" for c in data.pgrs_cell) + " (m, m, rad)"}),
        "/base_attitude": channel("/base_attitude", tel["BaseAttitude"], {
            "limits_deg": f"{data.limits_deg[0]:g}, {data.limits_deg[1]:g}",
            "practical_deg": ("none" if data.practical_deg is None else
                              f"{data.practical_deg[0]:g}, {data.practical_deg[1]:g}")}),
        "/momentum": channel("/momentum", tel["Momentum"], {"frame": "world; angular momentum about the CoM"}),
        "/joints": channel("/joints", tel["Joints"], {"joint_names": jn}),
        "/tracking": channel("/tracking", tel["TrackingErrors"], {
            "joint_names": jn, "frame": "end-effector errors in the CoM frame against the planned path"}),
    }


def _transform_template(data, FrameTransforms):
    """The /tf message with the fixed frames set once, and the transforms that move per sample
    (one per body, then rs -> ee_rs)."""
    tf = FrameTransforms()
    names = ["world"] + list(data.bodies)
    moving = [tf.transforms.add(parent_frame_id=names[par + 1], child_frame_id=data.bodies[i])
              for i, par in enumerate(data.parents)]
    ee = tf.transforms.add(parent_frame_id=data.bodies[data.ee_body], child_frame_id=data.ee_name)
    _pose_tf(ee, data.ee_pos, data.ee_quat)
    rs = tf.transforms.add(parent_frame_id="world", child_frame_id="rs")
    _pose_tf(rs, rs_offset(data), [0, 0, 0, 1])
    ee_rs = tf.transforms.add(parent_frame_id="rs", child_frame_id="ee_rs")
    ee_rs.rotation.w = 1.0
    return tf, moving, ee_rs


def _write_samples(w, ch: dict, data, fg, tel):
    """Every sample's transforms and telemetry (one message per topic and sample)."""
    s = data.series
    t_ns = data.t_ns
    tf, moving, ee_rs = _transform_template(data, fg["FrameTransforms"])
    att = tel["BaseAttitude"]()
    att.limit_lo_deg, att.limit_hi_deg = data.limits_deg
    att.practical_lo_deg, att.practical_hi_deg = data.practical_deg or (float("nan"), float("nan"))
    mom = tel["Momentum"]()
    Joints, Tracking = tel["Joints"], tel["TrackingErrors"]

    # Plain Python lists: per-sample access to numpy scalars costs more than the encoding.
    pos, quat = data.rel_pos.tolist(), data.rel_quat.tolist()
    ba, pred, diff, tilt = (s[k].tolist() for k in ("base_attitude_deg", "predicted_deg",
                                                    "diff_from_predicted_deg", "tilt_deg"))
    lin, ang = s["linear_momentum"].tolist(), s["angular_momentum"].tolist()
    ln, an, cd = (s[k].tolist() for k in ("linear_momentum_norm", "angular_momentum_norm", "com_drift_m"))
    th, thd, thr, thdr, tau, je = (s[k].tolist() for k in ("theta_deg", "theta_dot_deg_s", "theta_ref_deg",
                                                         "theta_dot_ref_deg_s", "torque_nm", "joint_error_deg"))
    pe, ae = s["ee_position_error_m"].tolist(), s["ee_attitude_error_deg"].tolist()
    ers = data.ee_rs.tolist()
    stamps = [x.timestamp for x in tf.transforms] + [att.timestamp, mom.timestamp]
    for k in range(len(t_ns)):
        ns = int(t_ns[k])
        sec, nanos = divmod(ns, 1_000_000_000)
        for st in stamps:
            st.seconds, st.nanos = sec, nanos
        for tr, p, q in zip(moving, pos[k], quat[k]):
            tv, rv = tr.translation, tr.rotation
            tv.x, tv.y, tv.z = p
            rv.x, rv.y, rv.z, rv.w = q
        tv = ee_rs.translation
        tv.x, tv.y, tv.z = ers[k]
        w.add_message(ch["/tf"], ns, tf.SerializeToString(), ns)

        att.measured_deg, att.predicted_deg = ba[k], pred[k]
        att.diff_from_predicted_deg, att.tilt_deg = diff[k], tilt[k]
        w.add_message(ch["/base_attitude"], ns, att.SerializeToString(), ns)

        mom.linear_x_kg_m_s, mom.linear_y_kg_m_s, mom.linear_z_kg_m_s = lin[k]
        mom.angular_x_kg_m2_s, mom.angular_y_kg_m2_s, mom.angular_z_kg_m2_s = ang[k]
        mom.linear_norm_kg_m_s, mom.angular_norm_kg_m2_s, mom.com_drift_m = ln[k], an[k], cd[k]
        w.add_message(ch["/momentum"], ns, mom.SerializeToString(), ns)

        jm = Joints(angle_deg=th[k], rate_deg_s=thd[k], ref_angle_deg=thr[k], ref_rate_deg_s=thdr[k],
                    torque_nm=tau[k])
        jm.timestamp.seconds, jm.timestamp.nanos = sec, nanos
        w.add_message(ch["/joints"], ns, jm.SerializeToString(), ns)

        te = Tracking(joint_error_deg=je[k], ee_position_error_m=pe[k], ee_attitude_error_deg=ae[k],
                      base_attitude_diff_deg=diff[k])
        te.timestamp.seconds, te.timestamp.nanos = sec, nanos
        w.add_message(ch["/tracking"], ns, te.SerializeToString(), ns)


def write_mcap(data, path: Path) -> None:
    """Write the MCAP for ``data`` (a :class:`sim.rundata.RunData`) to ``path``."""
    from mcap.writer import CompressionType, Writer

    fg, tel = _foxglove(), _telemetry_classes()
    with open(path, "wb") as fh:
        w = Writer(fh, compression=CompressionType.ZSTD, enable_crcs=True, enable_data_crcs=True)
        w.start(profile="", library="rsplan sim.mcap_log")
        ch = _channels(w, data, fg, tel)
        w.add_message(ch["/scene/robot"], 0, _scene_robot(data, fg["SceneUpdate"]).SerializeToString(), 0)
        w.add_message(ch["/scene/path"], 0,
                      _scene_path(data, fg["SceneUpdate"], fg["LinePrimitive"]).SerializeToString(), 0)
        w.add_message(ch["/pgrs"], 0,
                      _pgrs_cloud(data, fg["PointCloud"], fg["PackedElementField"]).SerializeToString(), 0)
        _write_samples(w, ch, data, fg, tel)
        end = int(data.t_ns[-1]) if len(data.t_ns) else 0
        w.add_attachment(create_time=0, log_time=0, name=f"{data.name}.toml", media_type="application/toml",
                         data=data.task_text.encode("utf-8"))
        w.add_attachment(create_time=0, log_time=end, name=f"{data.name}.json", media_type="application/json",
                         data=report_json(data.report).encode("utf-8"))
        w.add_metadata("rsplan.recording", data.metadata())
        w.add_metadata("rsplan.run", _run_summary(data.report))
        w.finish()


def _pose_tf(tr, pos, quat_xyzw):
    tr.translation.x, tr.translation.y, tr.translation.z = (float(v) for v in pos)
    tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w = (float(v) for v in quat_xyzw)


def _run_summary(report: dict) -> dict[str, str]:
    out = {"name": str(report.get("name", "")), "verdict": str(report.get("verdict", "")),
           "realizable": str(report.get("realizable", ""))}
    meas = report.get("measured") or {}
    ba = meas.get("base_attitude_deg") or {}
    if ba:
        out["base_attitude_min_deg"] = repr(float(ba["min"]))
        out["base_attitude_max_deg"] = repr(float(ba["max"]))
    fails = report.get("failures")
    if fails:
        out["failures"] = "; ".join(str(f) for f in fails)
    return out

