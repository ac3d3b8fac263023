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
  one field per plotted number (units in the field names; joint order in channel metadata);
- where the plan declares geom pairs (:data:`CLEARANCE_TOPICS`, :func:`write_clearance`, planar and
  spatial runs alike): ``/clearance`` rsplan.Clearance, one message per sample, each pair's
  distance (pair order in the channel metadata), their minimum and the margin, m; and
  ``/scene/clearance`` foxglove.SceneUpdate at the moment of the smallest clearance: the closest
  pair's closest points and the line between them, world frame.

Attachments: the task file (``<name>.toml``) and the JSON report (``<name>.json``). Metadata:
``rsplan.recording`` (rates, decimation, conventions) and ``rsplan.run`` (verdict and extremes).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from rsplan.core import rotation

from rsplan.core.jsonio import json_text as report_json
from rsplan.core.jsonio import without_wall_times

from sim.recording.rundata import ordinal, psi_colors

PROTO_PACKAGE = "rsplan"
TOPICS = ("/tf", "/scene/robot", "/scene/path", "/pgrs", "/base_attitude", "/momentum", "/joints",
          "/tracking")

# The planar run's rsplan.* messages: name -> fields (units in the names; "*": repeated).
TELEMETRY = {
    "BaseAttitude": ["measured_deg", "predicted_deg", "diff_from_predicted_deg", "tilt_deg",
                     "limit_lo_deg", "limit_hi_deg", "practical_lo_deg", "practical_hi_deg"],
    "Momentum": ["linear_x_kg_m_s", "linear_y_kg_m_s", "linear_z_kg_m_s", "linear_norm_kg_m_s",
                 "angular_x_kg_m2_s", "angular_y_kg_m2_s", "angular_z_kg_m2_s", "angular_norm_kg_m2_s",
                 "com_drift_m"],
    "Joints": ["*angle_deg", "*rate_deg_s", "*ref_angle_deg", "*ref_rate_deg_s", "*torque_nm"],
    "TrackingErrors": ["*joint_error_deg", "ee_position_error_m", "ee_attitude_error_deg",
                       "base_attitude_diff_deg"],
}

# The clearance of a plan's geom pairs (its own proto file: the planar telemetry's schemas, and
# so a run's bytes without pairs, stay as they are).
CLEARANCE = {"Clearance": ["*distance_m", "min_m", "margin_m"]}
CLEARANCE_TOPICS = ("/clearance", "/scene/clearance")

_telemetry = None


def _telemetry_classes():
    """rsplan.* message classes of the planar run (:func:`message_classes`)."""
    global _telemetry
    if _telemetry is None:
        _telemetry = message_classes("rsplan/telemetry.proto", TELEMETRY)
    return _telemetry


def message_classes(file_name: str, specs: dict) -> dict:
    """rsplan.* message classes, built at run time from a FileDescriptorProto (no protoc step):
    ``specs`` maps a message name to its fields, doubles ("*name": repeated), each message with
    a google.protobuf.Timestamp ``timestamp`` first."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory, timestamp_pb2

    F = descriptor_pb2.FieldDescriptorProto
    fp = descriptor_pb2.FileDescriptorProto(name=file_name, package=PROTO_PACKAGE, syntax="proto3")
    fp.dependency.append("google/protobuf/timestamp.proto")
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
    return {name: message_factory.GetMessageClass(pool.FindMessageTypeByName(f"{PROTO_PACKAGE}.{name}"))
            for name in specs}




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


def cloud_message(PointCloud, PackedElementField, frame_id: str, xyz, rgba):
    """A foxglove.PointCloud in ``frame_id``: float32 x, y, z and uint8 red, green, blue, alpha
    (Foxglove's "RGBA (separate fields)" colour mode, and the fields Rerun's importer turns into
    Points3D colours), 16 bytes a point."""
    msg = PointCloud(frame_id=frame_id, point_stride=16)
    msg.timestamp.FromNanoseconds(0)
    _pose(msg.pose, [0, 0, 0], [0, 0, 0, 1])
    for i, name in enumerate("xyz"):
        msg.fields.add(name=name, offset=4 * i, type=PackedElementField.FLOAT32)
    for i, name in enumerate(("red", "green", "blue", "alpha")):
        msg.fields.add(name=name, offset=12 + i, type=PackedElementField.UINT8)
    rows = np.zeros(len(xyz), dtype=[("xyz", "<f4", 3), ("rgba", "u1", 4)])
    rows["xyz"] = np.asarray(xyz, dtype=float).reshape(-1, 3)
    rows["rgba"] = np.asarray(rgba, dtype=np.uint8).reshape(-1, 4)
    msg.data = rows.tobytes()
    return msg


def _pgrs_cloud(data, PointCloud, PackedElementField):
    pts = np.asarray(data.pgrs_points, dtype=float).reshape(-1, 3)
    return cloud_message(PointCloud, PackedElementField, "rs", pts, psi_colors(pts[:, 2], alpha=160))


def _sphere_dirs(n: int) -> np.ndarray:
    """(n, 3) nearly even unit vectors (a Fibonacci sphere)."""
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5 ** 0.5) * k
    r = np.sqrt(1 - z * z)
    return np.c_[r * np.cos(phi), r * np.sin(phi), z]


def geom_surface_points(g, spacing_m: float = 0.05, max_points: int = 4000) -> np.ndarray:
    """(k, 3) points on the surface of geom ``g`` (a sim.recording.rundata.Geom), in its body's frame, about
    ``spacing_m`` apart (coarser where that would exceed ``max_points``)."""
    s = np.asarray(g.size, dtype=float)
    if g.kind == "box":
        h = s[:3]
        area = 8 * (h[0] * h[1] + h[1] * h[2] + h[0] * h[2])
        step = max(spacing_m, np.sqrt(area / max_points))
        faces = []
        for ax in range(3):
            u, v = [i for i in range(3) if i != ax]
            gu = np.linspace(-h[u], h[u], max(2, int(2 * h[u] / step) + 1))
            gv = np.linspace(-h[v], h[v], max(2, int(2 * h[v] / step) + 1))
            uu, vv = np.meshgrid(gu, gv)
            for sign in (-1.0, 1.0):
                f = np.zeros((uu.size, 3))
                f[:, u], f[:, v], f[:, ax] = uu.ravel(), vv.ravel(), sign * h[ax]
                faces.append(f)
        local = np.vstack(faces)
    elif g.kind in ("cylinder", "capsule"):
        r, half = s[0], s[1]
        step = max(spacing_m, np.sqrt(4 * np.pi * r * (half + r) / max_points))
        th = np.linspace(0, 2 * np.pi, max(8, int(2 * np.pi * r / step)), endpoint=False)
        zs = np.linspace(-half, half, max(2, int(2 * half / step) + 1))
        tt, zz = np.meshgrid(th, zs)
        local = np.c_[r * np.cos(tt.ravel()), r * np.sin(tt.ravel()), zz.ravel()]
        n_cap = max(8, int(2 * np.pi * r * r / step ** 2))
        d = _sphere_dirs(2 * n_cap) * r
        if g.kind == "capsule":  # two half spheres
            caps = np.vstack([d[d[:, 2] > 0] + [0, 0, half], d[d[:, 2] <= 0] - [0, 0, half]])
        else:  # two discs
            rr = r * np.sqrt(np.linspace(0, 1, n_cap))
            ang = np.pi * (1 + 5 ** 0.5) * np.arange(n_cap)
            disc = np.c_[rr * np.cos(ang), rr * np.sin(ang)]
            caps = np.vstack([np.c_[disc, np.full(n_cap, half)], np.c_[disc, np.full(n_cap, -half)]])
        local = np.vstack([local, caps])
    else:  # sphere, ellipsoid
        h = s[:3] if g.kind == "ellipsoid" else np.full(3, s[0])
        n = int(min(max_points, max(32, 4 * np.pi * float(np.mean(h)) ** 2 / spacing_m ** 2)))
        local = _sphere_dirs(n) * h
    return np.asarray(g.pos, dtype=float) + rotation.rotate(g.quat_wxyz, local)


def robot_clouds(data) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Body name -> (points (k, 3) in the body frame, colours (k, 4) uint8) from its geoms."""
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for g in data.geoms:
        pts = geom_surface_points(g)
        rgba = np.tile(np.round(255 * np.clip(np.asarray(g.rgba, dtype=float), 0, 1)).astype(np.uint8), (len(pts), 1))
        rgba[:, 3] = 255
        name = data.bodies[g.body]
        if name in out:
            pts, rgba = np.vstack([out[name][0], pts]), np.vstack([out[name][1], rgba])
        out[name] = (pts, rgba)
    return out


def path_samples(corners, spacing: float = 0.05) -> np.ndarray:
    """(k, d) points along the straight pieces between ``corners`` (w, d), about ``spacing`` apart."""
    c = np.asarray(corners, dtype=float)
    if len(c) < 2:
        return c
    pieces = []
    for a, b in zip(c[:-1], c[1:]):
        n = max(2, int(np.linalg.norm(b - a) / spacing) + 1)
        pieces.append(a + np.linspace(0, 1, n)[:, None] * (b - a))
    return np.vstack(pieces)


PATH_RGBA = (250, 210, 30, 255)


def preload() -> None:
    """Import what :func:`write_mcap` uses: mcap's writer, Foxglove's and Google's Protobuf
    modules (0.1 s in a fresh process), so that a run can do it beside its rollout
    (sim.physics.beside) instead of after it."""
    import mcap.records  # noqa: F401
    import mcap.writer  # noqa: F401
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory, timestamp_pb2  # noqa: F401

    _foxglove()


def _foxglove():
    """Foxglove's generated message classes, by name (imported when a file is written)."""
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
    from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
    from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
    from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    return {"FrameTransforms": FrameTransforms, "LinePrimitive": LinePrimitive,
            "PackedElementField": PackedElementField, "PointCloud": PointCloud, "SceneUpdate": SceneUpdate}


def _registrar(w):
    """``channel(topic, cls, meta)``: registers a channel, and its schema once per message type."""
    schemas: dict[str, int] = {}

    def channel(topic, cls, meta=None):
        name = cls.DESCRIPTOR.full_name
        if name not in schemas:
            schemas[name] = w.register_schema(name=name, encoding="protobuf", data=_file_descriptor_set(cls))
        return w.register_channel(topic=topic, message_encoding="protobuf", schema_id=schemas[name],
                                  metadata={k: str(v) for k, v in (meta or {}).items()})

    return channel


def _channels(channel, data, fg, tel) -> dict:
    """Register every topic (schema, channel metadata) with the writer; topic -> channel id."""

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
            "colour": "red, green, blue, alpha fields: Psi_e from -180 deg (blue) to 180 deg (red), as in the .rrd",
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


def _point_channels(channel, data, fg) -> dict:
    """The point-cloud topics that Rerun's MCAP importer draws (it does not decode SceneUpdate):
    one a body (``/robot/<body>``, in the body's frame, so the /tf tree moves it) and the path
    (``/path/world``, ``/path/rs``)."""
    pc = fg["PointCloud"]
    out = {f"/robot/{b}": channel(f"/robot/{b}", pc, {
        "content": f"points on the surfaces of {b}'s MJCF geoms, in frame {b}, coloured as the geoms",
        "why": "for Rerun, which draws PointCloud but not SceneUpdate; in Foxglove /scene/robot draws the robot"})
        for b in robot_clouds(data)}
    for frame in ("world", "rs"):
        out[f"/path/{frame}"] = channel(f"/path/{frame}", pc, {
            "content": f"the planned path sampled every 5 cm between its corners, in frame {frame}",
            "why": "for Rerun, which draws PointCloud but not SceneUpdate (/scene/path)"})
    return out


def _write_points(w, ch: dict, data, fg):
    """The static point clouds, at log time 0: bodies, path, PGRS."""
    PC, PEF = fg["PointCloud"], fg["PackedElementField"]
    for body, (pts, rgba) in robot_clouds(data).items():
        w.add_message(ch[f"/robot/{body}"], 0, cloud_message(PC, PEF, body, pts, rgba).SerializeToString(), 0)
    wp = np.asarray(data.waypoints, dtype=float).reshape(-1, 3)
    for frame, corners in (("world", np.c_[wp[:, :2], np.zeros(len(wp))]), ("rs", wp)):
        pts = path_samples(corners)
        msg = cloud_message(PC, PEF, frame, pts, np.tile(PATH_RGBA, (len(pts), 1)))
        w.add_message(ch[f"/path/{frame}"], 0, msg.SerializeToString(), 0)
    w.add_message(ch["/pgrs"], 0, _pgrs_cloud(data, PC, PEF).SerializeToString(), 0)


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


def fast_writer_class():
    """mcap's Writer with its add_message done in one struct.pack: the same bytes (the record,
    the chunk's message index, the statistics; tests/unit/recording compares the files), about a
    tenth of the time. The library's add_message builds a Message and writes it field by field
    through a BytesIO with a seek back for the length: 30 us a message, 5000 messages a paper
    run, the largest part of writing the MCAP. Where the Writer's internals are not as expected
    (another mcap version), the library's own add_message is used."""
    import struct

    from mcap.records import MessageIndex
    from mcap.writer import Writer

    head = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, log and publish time

    class FastWriter(Writer):
        def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0):
            cb, st = getattr(self, "_Writer__chunk_builder", None), getattr(self, "_Writer__statistics", None)
            buf = getattr(getattr(cb, "record_writer", None), "_buffer", None)
            if buf is None or st is None or not hasattr(cb, "message_indices"):
                return super().add_message(channel_id, log_time, data, publish_time, sequence)
            st.message_start_time = log_time if st.message_count == 0 else min(log_time, st.message_start_time)
            st.message_end_time = max(log_time, st.message_end_time)
            st.channel_message_counts[channel_id] += 1
            st.message_count += 1
            cb.message_start_time = log_time if cb.num_messages == 0 else min(cb.message_start_time, log_time)
            cb.message_end_time = max(cb.message_end_time, log_time)
            index = cb.message_indices.get(channel_id)
            if not index:
                index = cb.message_indices[channel_id] = MessageIndex(channel_id=channel_id, records=[])
            index.records.append((log_time, buf.tell()))
            cb.num_messages += 1
            buf.write(head.pack(5, 22 + len(data), channel_id, sequence, log_time, publish_time))  # 5: MESSAGE
            buf.write(data)
            if buf.tell() > self._Writer__chunk_size:
                self._Writer__finalize_chunk()

    return FastWriter


def write_mcap(data, path: Path, *, writer_class=None) -> None:
    """Write the MCAP for ``data`` (a :class:`sim.recording.rundata.RunData`) to ``path``
    (``writer_class``: mcap's Writer or a subclass; default :func:`fast_writer_class`)."""
    from mcap.writer import CompressionType

    Writer = writer_class or fast_writer_class()
    fg, tel = _foxglove(), _telemetry_classes()
    with open(path, "wb") as fh:
        w = Writer(fh, compression=CompressionType.ZSTD, enable_crcs=True, enable_data_crcs=True)
        w.start(profile="", library="rsplan sim.recording.mcapfile")
        channel = _registrar(w)
        ch = _channels(channel, data, fg, tel)
        ch.update(_point_channels(channel, data, fg))
        w.add_message(ch["/scene/robot"], 0, _scene_robot(data, fg["SceneUpdate"]).SerializeToString(), 0)
        w.add_message(ch["/scene/path"], 0,
                      _scene_path(data, fg["SceneUpdate"], fg["LinePrimitive"]).SerializeToString(), 0)
        _write_points(w, ch, data, fg)
        _write_samples(w, ch, data, fg, tel)
        if data.clearance is not None:
            write_clearance(w, channel, fg, data.t_ns, data.series["clearance_m"], data.clearance)
        end = int(data.t_ns[-1]) if len(data.t_ns) else 0
        w.add_attachment(create_time=0, log_time=0, name=f"{data.name}.toml", media_type="application/toml",
                         data=data.task_text.encode("utf-8"))
        w.add_attachment(create_time=0, log_time=end, name=f"{data.name}.json", media_type="application/json",
                         data=report_json(without_wall_times(data.report)).encode("utf-8"))
        w.add_metadata("rsplan.recording", data.metadata())
        w.add_metadata("rsplan.run", _run_summary(data.report))
        w.finish()


def write_clearance(w, channel, fg, t_ns, distances, info: dict) -> None:
    """The :data:`CLEARANCE_TOPICS` of a run with geom pairs: ``distances`` (m, npairs) at log
    times ``t_ns`` (m,), and the closest moment of ``info`` (sim.recording.rundata.clearance_info);
    ``channel``: :func:`registrar`'s, ``fg``: :func:`foxglove_classes`."""
    Msg = message_classes("rsplan/clearance.proto", CLEARANCE)["Clearance"]
    labels, margin = list(info["labels"]), float(info["margin_m"])
    ch = channel("/clearance", Msg, {
        "pairs": "; ".join(labels), "margin_m": f"{margin:g}",
        "units": "m; distance_m in the order of pairs, negative: the depth of a penetration",
        "source": "MuJoCo's geom distance sensor of each pair (the report's extremes are over every physics step)"})
    scene = channel("/scene/clearance", fg["SceneUpdate"], {
        "content": "the closest pair's closest points at the moment of the smallest clearance, world frame"})
    rows = np.asarray(distances, dtype=float).reshape(len(t_ns), len(labels)).tolist()
    msg = Msg(margin_m=margin)
    for ns, row in zip((int(x) for x in t_ns), rows):
        del msg.distance_m[:]
        msg.distance_m.extend(row)
        msg.min_m = min(row) if row else float("nan")
        msg.timestamp.seconds, msg.timestamp.nanos = divmod(ns, 1_000_000_000)
        w.add_message(ch, ns, msg.SerializeToString(), ns)
    ns = int(round(float(info["t_s"]) * 1e9))
    w.add_message(scene, ns, _closest_scene(fg, info, ns).SerializeToString(), ns)


def _closest_scene(fg, info: dict, ns: int):
    msg = fg["SceneUpdate"]()
    ent = msg.entities.add(frame_id="world", id="clearance/closest", frame_locked=False)
    ent.timestamp.FromNanoseconds(ns)
    for key, value in (("pair", info["closest"]), ("clearance_m", repr(float(info["min_m"]))),
                       ("t_s", repr(float(info["t_s"])))):
        kv = ent.metadata.add()
        kv.key, kv.value = key, value
    ends = np.asarray(info["fromto"], dtype=float).reshape(2, 3)
    ln = ent.lines.add(type=fg["LinePrimitive"].LINE_STRIP, thickness=0.02, scale_invariant=False)
    _pose(ln.pose, [0, 0, 0], [0, 0, 0, 1])
    for end in ends:
        q = ln.points.add()
        q.x, q.y, q.z = (float(v) for v in end)
        sp = ent.spheres.add()
        _pose(sp.pose, end, [0, 0, 0, 1])
        sp.size.x = sp.size.y = sp.size.z = 0.05
        _color(sp.color, [0.9, 0.12, 0.12, 1.0])
    _color(ln.color, [0.9, 0.12, 0.12, 1.0])
    return msg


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
    cl = meas.get("min_clearance_m")
    if cl:  # the plan's geom pairs
        out["min_clearance_m"] = repr(float(cl["value"]))
        out["min_clearance_pair"] = str(cl["pair"])
    fails = report.get("failures")
    if fails:
        out["failures"] = "; ".join(str(f) for f in fails)
    return out


# What the spatial recording (sim.recording.spatial) shares with this one.
scene_robot = _scene_robot
registrar = _registrar
foxglove_classes = _foxglove
pose_tf = _pose_tf
