"""Recordings: the MCAP and RRD files of a paper run, read back with the mcap reader and Rerun's tools.

These tests read the files, not the code that wrote them: schemas and messages are decoded with
the schema data stored in the MCAP itself, and the RRD is checked with ``rerun rrd verify``,
``rerun rrd stats`` and Rerun's chunk reader.
"""
from __future__ import annotations

import contextlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from _record_fixture import report_for, simulate_plan  # noqa: E402

import mcap.reader as mcap_reader  # noqa: E402

from sim.recording.rundata import DEFAULT_RATE_HZ

NUMERIC = ("/base_attitude", "/momentum", "/joints", "/tracking")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    from rsplan.tasks.examples import paper_task
    from rsplan.planners.planar import plan

    from sim.recording.record import record_run

    p = plan(paper_task())
    result = simulate_plan(p)
    report = report_for(p, result)
    out = tmp_path_factory.mktemp("logs")
    paths = record_run(p, result, report, out)
    return {"plan": p, "result": result, "report": report, "paths": paths, "out": out}


def _rerun():
    return [str(Path(sys.executable).parent / "rerun")]


def _classes_from_schema(schema):
    """A message class for ``schema``, built from the FileDescriptorSet stored in the file."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def _read_all(path):
    """{topic: [(log_time, decoded message)]} in file order, plus the summary."""
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f)
        summary = reader.get_summary()
        out: dict[str, list] = {}
        cls = {}
        for schema, channel, msg in reader.iter_messages(log_time_order=False):
            if schema.id not in cls:
                cls[schema.id] = _classes_from_schema(schema)
            out.setdefault(channel.topic, []).append((msg.log_time, cls[schema.id].FromString(msg.data)))
        attachments = {a.name: a for a in reader.iter_attachments()}
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    return out, summary, attachments, metadata


@pytest.fixture(scope="module")
def mcap_data(run):
    return _read_all(run["paths"]["mcap"])


# --------------------------------------------------------------------------------------- MCAP

def test_files_exist_under_final_names_only(run):
    name = run["plan"].task.name
    assert run["paths"]["mcap"] == run["out"] / f"{name}.mcap"
    assert run["paths"]["rrd"] == run["out"] / f"{name}.rrd"
    assert sorted(p.name for p in run["out"].iterdir()) == sorted([f"{name}.mcap", f"{name}.rrd"])


def test_mcap_schemas_have_foxglove_names(mcap_data):
    _, summary, _, _ = mcap_data
    names = {s.name: s.encoding for s in summary.schemas.values()}
    for n in ("foxglove.FrameTransforms", "foxglove.SceneUpdate", "foxglove.PointCloud"):
        assert names.get(n) == "protobuf"
    topic_schema = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert topic_schema["/tf"] == "foxglove.FrameTransforms"
    assert topic_schema["/scene/robot"] == "foxglove.SceneUpdate"
    assert topic_schema["/scene/path"] == "foxglove.SceneUpdate"
    assert topic_schema["/pgrs"] == "foxglove.PointCloud"
    assert all(c.message_encoding == "protobuf" for c in summary.channels.values())


def test_mcap_topics_and_message_counts(run, mcap_data):
    msgs, summary, _, meta = mcap_data
    k = len(run["result"].t)
    m = int(meta["rsplan.recording"]["samples"])
    stride = int(meta["rsplan.recording"]["stride"])
    assert k // stride <= m <= k // stride + 12  # the 25 Hz grid plus a few extreme samples
    counts = summary.statistics.channel_message_counts
    by_topic = {c.topic: counts[cid] for cid, c in summary.channels.items()}
    robot = {t: n for t, n in by_topic.items() if t.startswith("/robot/")}
    assert set(robot) == {"/robot/base", "/robot/link1", "/robot/link2", "/robot/link3"}  # the paper arm
    assert set(robot.values()) == {1}
    assert by_topic == {"/tf": m, "/scene/robot": 1, "/scene/path": 1, "/pgrs": 1, "/path/world": 1, "/path/rs": 1,
                        **robot, **{t: m for t in NUMERIC}}
    assert {t: len(v) for t, v in msgs.items()} == by_topic
    dt = np.diff([lt for lt, _ in msgs["/base_attitude"]]) / 1e9
    assert np.median(dt) == pytest.approx(1 / DEFAULT_RATE_HZ, rel=1e-6)  # 25 Hz of simulation time


def test_mcap_timestamps_are_simulation_time_and_monotonic(run, mcap_data):
    msgs, summary, _, _ = mcap_data
    t = run["result"].t
    for topic in ("/tf", *NUMERIC):
        lt = np.array([x for x, _ in msgs[topic]])
        assert np.all(np.diff(lt) > 0), topic
        assert lt[0] == 0 and lt[-1] == round(t[-1] * 1e9)
        if topic == "/tf":  # every transform in a FrameTransforms carries the message's time
            assert all({x.timestamp.ToNanoseconds() for x in m.transforms} == {lt_} for lt_, m in msgs[topic])
        else:
            stamps = np.array([msg.timestamp.ToNanoseconds() for _, msg in msgs[topic]])
            assert np.array_equal(stamps, lt), topic
    assert summary.statistics.message_start_time == 0
    # the file as a whole is in time order (no overlapping chunks)
    with open(run["paths"]["mcap"], "rb") as f:
        times = [msg.log_time for _, _, msg in mcap_reader.make_reader(f).iter_messages(log_time_order=False)]
    assert times == sorted(times)


def test_mcap_base_attitude_extremes_equal_the_report(run, mcap_data):
    msgs, _, att, _ = mcap_data
    name = run["plan"].task.name
    report = json.loads(att[f"{name}.json"].data)
    measured = np.array([m.measured_deg for _, m in msgs["/base_attitude"]])
    assert measured.min() == pytest.approx(report["measured"]["base_attitude_deg"]["min"], abs=1e-12)
    assert measured.max() == pytest.approx(report["measured"]["base_attitude_deg"]["max"], abs=1e-12)
    lo, hi = report["limits"]["base_attitude_deg"]
    first = msgs["/base_attitude"][0][1]
    assert (first.limit_lo_deg, first.limit_hi_deg) == pytest.approx((lo, hi))
    predicted = np.array([m.predicted_deg for _, m in msgs["/base_attitude"]])
    assert predicted.min() == pytest.approx(report["predicted"]["base_attitude_deg"]["min"], abs=1e-3)


def test_mcap_passes_crc_validation(run):
    from mcap.stream_reader import StreamReader

    path = run["paths"]["mcap"]
    with open(path, "rb") as f:  # every chunk CRC and the data-section CRC are checked
        records = list(StreamReader(f, validate_crcs=True).records)
    assert any(type(r).__name__ == "DataEnd" and r.data_section_crc != 0 for r in records)
    with open(path, "rb") as f:
        chunks = [r for r in StreamReader(f, emit_chunks=True).records if type(r).__name__ == "Chunk"]
    assert chunks and all(c.uncompressed_crc != 0 for c in chunks)
    with open(path, "rb") as f:
        assert sum(1 for _ in mcap_reader.make_reader(f, validate_crcs=True).iter_messages()) > 0


def test_mcap_crc_validation_catches_a_flipped_byte(run, tmp_path):
    from mcap.stream_reader import CRCValidationError, StreamReader

    raw = bytearray(run["paths"]["mcap"].read_bytes())
    at = raw.find(run["plan"].task.text.encode()[:40])  # inside the task-file attachment
    assert at > 0
    raw[at] ^= 0x01
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(raw))
    with open(bad, "rb") as f, pytest.raises(CRCValidationError):
        list(StreamReader(f, validate_crcs=True).records)


def test_mcap_holds_the_task_file_and_report(run, mcap_data):
    _, _, att, meta = mcap_data
    name = run["plan"].task.name
    assert att[f"{name}.toml"].data.decode() == run["plan"].task.text
    assert att[f"{name}.toml"].media_type == "application/toml"
    from rsplan.core.jsonio import without_wall_times

    attached = json.loads(att[f"{name}.json"].data)
    assert attached == json.loads(json.dumps(without_wall_times(run["report"])))  # the report, less its wall times
    assert "timings_s" not in attached and "wall_s" not in attached.get("sim", {}) and "timings_s" in run["report"]
    assert meta["rsplan.run"]["name"] == name
    assert "decimation" in meta["rsplan.recording"]


def test_mcap_scene_geometry_comes_from_the_mjcf(run, mcap_data):
    import mujoco

    msgs, _, _, _ = mcap_data
    model = mujoco.MjModel.from_xml_path(str(run["plan"].task.model_path))
    scene = msgs["/scene/robot"][0][1]
    ents = {e.id: e for e in scene.entities}
    box = ents["geom/base_box"]
    assert box.frame_id == "base" and box.frame_locked
    size = model.geom_size[model.geom("base_box").id]
    assert [box.cubes[0].size.x, box.cubes[0].size.y, box.cubes[0].size.z] == pytest.approx(2 * size)
    link = ents["geom/link2_geom"]
    gid = model.geom("link2_geom").id
    assert link.frame_id == "link2"
    assert link.cylinders[0].size.z == pytest.approx(2 * model.geom_size[gid][1])
    assert link.cylinders[0].size.x == pytest.approx(2 * model.geom_size[gid][0])
    assert len(link.spheres) == 2  # the capsule's caps
    p = link.cylinders[0].pose
    assert [p.position.x, p.position.y, p.position.z] == pytest.approx(model.geom_pos[gid])
    # MuJoCo wxyz -> Foxglove xyzw
    w, x, y, z = model.geom_quat[gid]
    assert [p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w] == pytest.approx([x, y, z, w])


def _compose(chain, frames):
    """World pose of the last frame in ``chain`` from FrameTransform messages (xyzw quaternions)."""
    from scipy.spatial.transform import Rotation

    R = Rotation.identity()
    p = np.zeros(3)
    for child in chain:
        tr = frames[child]
        q = [tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w]
        p = p + R.apply([tr.translation.x, tr.translation.y, tr.translation.z])
        R = R * Rotation.from_quat(q)
    return p, R


def test_mcap_transform_tree_reproduces_the_measured_end_effector(run, mcap_data):
    msgs, _, _, _ = mcap_data
    res = run["result"]
    for which in (0, len(msgs["/tf"]) // 2, -1):
        lt, tf = msgs["/tf"][which]
        frames = {x.child_frame_id: x for x in tf.transforms}
        parents = {x.child_frame_id: x.parent_frame_id for x in tf.transforms}
        chain, f = [], "end_effector"
        while f != "world":
            chain.insert(0, f)
            f = parents[f]
        assert chain == ["base", "link1", "link2", "link3", "end_effector"]
        p, _ = _compose(chain, frames)
        k = int(np.argmin(np.abs(res.t - lt / 1e9)))
        assert p == pytest.approx(res.site_pos[k], abs=1e-9)
        pb, Rb = _compose(["base"], frames)
        assert Rb.as_euler("xyz")[2] == pytest.approx(np.angle(np.exp(1j * res.base_attitude[k])), abs=1e-9)


def test_mcap_path_and_pgrs(run, mcap_data):
    msgs, summary, _, _ = mcap_data
    report = run["report"]
    path = msgs["/scene/path"][0][1]
    rs = [e for e in path.entities if e.frame_id == "rs"][0]
    pts = [[q.x, q.y, q.z] for q in rs.lines[0].points]
    wp = np.array(report["path"]["waypoints"])
    wp[:, 2] = np.radians(wp[:, 2])
    assert np.array(pts) == pytest.approx(wp)
    cloud = msgs["/pgrs"][0][1]
    assert cloud.frame_id == "rs" and cloud.point_stride == 16  # x, y, z float32 and RGBA bytes
    rows = _cloud_rows(cloud)
    xyz = np.c_[rows["x"], rows["y"], rows["z"]]
    ch = [c for c in summary.channels.values() if c.topic == "/pgrs"][0]
    assert int(ch.metadata["cells_total"]) == report["cells"]["pgrs"]
    assert int(ch.metadata["cells_shown"]) == len(xyz) < report["cells"]["pgrs"]
    assert ch.metadata["subsampled"] == "true"
    g = run["plan"].task.grid
    assert np.all(np.abs(xyz) <= np.asarray(g.size) / 2 + 1e-6)


def _cloud_rows(msg):
    """A foxglove.PointCloud's points as {field: array}, decoded from its own field table."""
    kinds = {7: "<f4", 1: "u1"}  # PackedElementField FLOAT32, UINT8
    dt = np.dtype({"names": [f.name for f in msg.fields], "formats": [kinds[f.type] for f in msg.fields],
                   "offsets": [f.offset for f in msg.fields], "itemsize": msg.point_stride})
    return np.frombuffer(msg.data, dtype=dt)


def test_mcap_point_clouds_have_colour_fields_and_draw_robot_and_path(run, mcap_data):
    """What Rerun's importer draws (it decodes PointCloud and FrameTransforms, not SceneUpdate):
    every cloud carries red, green, blue, alpha; the robot's bodies each in their own frame."""
    msgs = mcap_data[0]
    for topic, (_, msg) in ((t, v[0]) for t, v in msgs.items() if t == "/pgrs" or t.startswith(("/robot/", "/path/"))):
        assert [f.name for f in msg.fields] == ["x", "y", "z", "red", "green", "blue", "alpha"], topic
        rows = _cloud_rows(msg)
        assert len(rows) > 10, topic
        if topic.startswith("/robot/"):
            assert msg.frame_id == topic.split("/")[-1]
        if topic.startswith("/path/"):
            assert {tuple(c) for c in np.c_[rows["red"], rows["green"], rows["blue"]]} == {(250, 210, 30)}
    pgrs = _cloud_rows(msgs["/pgrs"][0][1])
    hot, cold = pgrs["z"] > 2.5, pgrs["z"] < -2.5  # Psi_e near +180 deg is red, near -180 deg blue
    assert hot.any() and cold.any()
    assert (pgrs["red"][hot] > pgrs["blue"][hot]).all() and (pgrs["blue"][cold] > pgrs["red"][cold]).all()
    tf_children = {t.child_frame_id for t in msgs["/tf"][0][1].transforms}
    assert {t.split("/")[-1] for t in msgs if t.startswith("/robot/")} <= tf_children  # /tf moves them
    w = run["plan"].waypoints
    path = _cloud_rows(msgs["/path/rs"][0][1])
    assert np.allclose([path["x"][0], path["y"][0], path["z"][0]], w[0], atol=1e-5)
    assert np.allclose([path["x"][-1], path["y"][-1], path["z"][-1]], w[-1], atol=1e-5)


# ---------------------------------------------------------------------------------------- RRD

def test_rrd_verifies(run):
    out = subprocess.run(_rerun() + ["rrd", "verify", str(run["paths"]["rrd"])], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


EXPECTED_ENTITIES = ("/world/base", "/world/base/link1", "/world/base/link1/link2",
                     "/world/base/link1/link2/link3", "/world/base/link1/link2/link3/end_effector",
                     "/world/base/geoms/base_box", "/world/path", "/rs/pgrs", "/rs/path", "/rs/ee",
                     "/plots/base_attitude/measured", "/plots/base_attitude/predicted",
                     "/plots/base_attitude/limit_lo", "/plots/base_attitude/limit_hi",
                     "/plots/momentum/linear", "/plots/momentum/angular", "/plots/tracking/ee_position",
                     "/plots/tracking/joint1", "/run/task", "/run/report")


def test_rrd_stats_lists_the_expected_entities(run):
    out = subprocess.run(_rerun() + ["rrd", "stats", str(run["paths"]["rrd"])], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    listed = {line.split(":")[0].strip() for line in out.stdout.splitlines() if line.startswith("/")}
    for e in EXPECTED_ENTITIES:
        assert e in listed, e


@pytest.fixture(scope="module")
def rrd_chunks(run):
    from rerun.chunk import RrdReader

    reader = RrdReader(run["paths"]["rrd"])
    return reader, reader.stream().to_chunks()


def _column(chunks, entity, component):
    vals = []
    for c in chunks:
        if c.entity_path == entity and not c.is_static:
            rb = c.to_record_batch()
            if component in rb.schema.names:
                vals.extend(rb.column(component).to_pylist())
    return vals


def test_rrd_base_attitude_samples(run, mcap_data, rrd_chunks):
    _, chunks = rrd_chunks
    msgs = mcap_data[0]
    rows = [c for c in chunks if c.entity_path == "/plots/base_attitude/measured" and not c.is_static]
    assert all(c.timeline_names == ["sim_time"] for c in rows)
    values = np.array([v[0] for v in _column(chunks, "/plots/base_attitude/measured", "Scalars:scalars")])
    assert len(values) == len(msgs["/base_attitude"])
    ba = run["report"]["measured"]["base_attitude_deg"]
    assert values.min() == pytest.approx(ba["min"], abs=1e-12)
    assert values.max() == pytest.approx(ba["max"], abs=1e-12)
    import pyarrow as pa

    ns = []
    for c in rows:
        ns.extend(c.to_record_batch().column("sim_time").cast(pa.int64()).to_pylist())
    assert sorted(ns) == [lt for lt, _ in msgs["/base_attitude"]]  # same samples, same times (ns)
    # the robot is animated at the same samples
    assert len(_column(chunks, "/world/base/link1/link2", "Transform3D:quaternion")) == len(values)


def test_rrd_has_a_default_blueprint_and_the_record(rrd_chunks):
    reader, chunks = rrd_chunks
    assert reader.blueprints(), "no blueprint in the .rrd"
    static = {c.entity_path for c in chunks if c.is_static}
    assert {"/run/task", "/run/report", "/rs/pgrs", "/world/base/geoms/base_box"} <= static


# ------------------------------------------------------------------------- reliability

def _only_finals(out: Path):
    return sorted(p.name for p in out.iterdir())


def test_failed_rrd_write_leaves_no_file(run, tmp_path, monkeypatch):
    import sim.recording.rrd as rl
    from sim.recording.record import record_run

    calls = {"n": 0}
    real = rl._series

    def boom(*a, **k):
        calls["n"] += 1
        if calls["n"] == 5:
            raise RuntimeError("disk gone midway")
        return real(*a, **k)

    monkeypatch.setattr(rl, "_series", boom)
    from sim.errors import SimError

    with pytest.raises(SimError, match="midway"):  # one line for the CLI, not a traceback
        record_run(run["plan"], run["result"], run["report"], tmp_path)
    assert calls["n"] == 5
    assert _only_finals(tmp_path) == []  # neither final file, nor a temporary


def test_interrupted_mcap_write_leaves_no_file_and_keeps_an_old_one(run, tmp_path, monkeypatch):
    import mcap.writer

    from sim.recording.record import record_run

    name = run["plan"].task.name
    old = tmp_path / f"{name}.mcap"
    old.write_bytes(b"previous complete recording")

    def interrupted(self):
        raise KeyboardInterrupt

    monkeypatch.setattr(mcap.writer.Writer, "finish", interrupted)
    with pytest.raises(KeyboardInterrupt):
        record_run(run["plan"], run["result"], run["report"], tmp_path)
    assert _only_finals(tmp_path) == [f"{name}.mcap"]
    assert old.read_bytes() == b"previous complete recording"


def test_decimation_keeps_the_extremes(run):
    from sim.recording.rundata import sample_indices

    res = run["result"]
    idx, stride = sample_indices(res, 25.0)
    assert np.argmin(res.base_attitude) in idx and np.argmax(res.base_attitude) in idx
    assert idx[0] == 0 and idx[-1] == len(res.t) - 1
    assert np.all(np.diff(idx) > 0)
    idx_all, s1 = sample_indices(res, 1e9)
    assert s1 == 1 and len(idx_all) == len(res.t)


# --------------------------------------------------------------------------------- view

def test_view_without_display_says_so_and_exits_0(run, monkeypatch, capsys):
    from sim.cli.main import main

    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(run["paths"]["rrd"])]) == 0
    err = capsys.readouterr().err
    assert "no display" in err and f"rerun {run['paths']['rrd'].resolve()}" in err
    # an .mcap: the command converts it with durations first (plain `rerun x.mcap` shows 1970 dates)
    assert main(["view", str(run["paths"]["mcap"])]) == 0
    err = capsys.readouterr().err
    stem = run["paths"]["mcap"].stem
    assert f"rerun mcap convert --timeline-type duration {run['paths']['mcap'].resolve()} -o {stem}.from-mcap.rrd" in err
    assert f"&& rerun {stem}.from-mcap.rrd" in err


def test_view_opens_the_viewer_on_rrd_and_mcap(run, monkeypatch):
    """An .rrd opens as it is; an .mcap is converted first with its log times as durations
    (simulation time), so Rerun's timeline does not read 1970-01-01."""
    import sim.cli.view as view
    from sim.cli.main import main

    seen = []

    def fake_call(cmd):
        seen.append(cmd)
        if cmd[-1].endswith(".rrd") and "rsplan-view-" in cmd[-1]:  # the converted MCAP, while it exists
            from rerun.chunk import RrdReader

            chunks = RrdReader(cmd[-1]).stream().to_chunks()
            seen.append({tl for c in chunks for tl in c.timeline_names})
        return 0

    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(view.subprocess, "call", fake_call)
    for key in ("rrd", "mcap"):
        assert main(["view", str(run["paths"][key])]) == 0
    assert seen[0][-1] == str(run["paths"]["rrd"].resolve())
    converted = Path(seen[1][-1])
    assert converted.name == run["paths"]["mcap"].stem + ".rrd" and not converted.exists()  # removed after
    assert "message_log_time" in seen[2]
    assert all(Path(c[0]).name.startswith(("rerun", "python")) for c in seen if isinstance(c, list))


def test_view_converted_mcap_has_a_duration_timeline(run, tmp_path):
    import pyarrow as pa
    from rerun.chunk import RrdReader

    from sim.cli.view import mcap_as_rrd

    out = mcap_as_rrd(run["paths"]["mcap"], tmp_path)
    for c in RrdReader(out).stream().to_chunks():
        if c.entity_path == "/base_attitude" and not c.is_static:
            col = c.to_record_batch().column("message_log_time")
            assert pa.types.is_duration(col.type), col.type
            assert col.cast(pa.int64()).to_pylist()[0] == 0
            return
    raise AssertionError("no /base_attitude rows in the converted MCAP")


def test_view_bad_input_exits_2(tmp_path, capsys):
    from sim.cli.main import main

    assert main(["view", str(tmp_path / "missing.rrd")]) == 2
    (tmp_path / "x.txt").write_text("x")
    assert main(["view", str(tmp_path / "x.txt")]) == 2
    err = capsys.readouterr().err
    assert "no such recording" in err and "not a recording" in err


def test_rrd_written_by_the_worker_process_is_the_same_file(run, tmp_path):
    """`rsplan run` writes the .rrd in a helper process that imported Rerun while the task was
    planned and simulated: the result must verify and hold the same entities and samples."""
    from sim.recording.record import record_run
    from sim.recording.rrd_worker import RrdWorker

    worker = RrdWorker()
    try:
        paths = record_run(run["plan"], run["result"], run["report"], tmp_path, worker=worker)
    finally:
        worker.close()
    assert _only_finals(tmp_path) == sorted(p.name for p in paths.values())
    out = subprocess.run(_rerun() + ["rrd", "stats", str(paths["rrd"])], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    listed = {line.split(":")[0].strip() for line in out.stdout.splitlines() if line.startswith("/")}
    assert set(EXPECTED_ENTITIES) <= listed
    ref = subprocess.run(_rerun() + ["rrd", "stats", str(run["paths"]["rrd"])], capture_output=True, text=True)
    # Data entities and their counts (blueprint containers carry fresh ids in every file).
    rows = lambda txt: sorted(l for l in txt.splitlines()  # noqa: E731
                              if l.startswith(("/world", "/rs", "/plots", "/run")))
    assert rows(out.stdout) == rows(ref.stdout)


def test_failed_worker_write_leaves_no_file(run, tmp_path):
    from sim.recording.record import record_run
    from sim.recording.rrd_worker import RrdWorker

    worker = RrdWorker()
    try:
        bad_report = dict(run["report"], not_json=object())  # the worker cannot serialize it
        with pytest.raises(Exception):
            record_run(run["plan"], run["result"], bad_report, tmp_path, worker=worker)
    finally:
        worker.close()
    assert _only_finals(tmp_path) == []


@pytest.mark.parametrize("kind, cut, words", [
    ("rrd", 0.4, "not a whole Rerun recording"),
    ("mcap", 0.5, "not a whole MCAP file (cut short: no footer)"),
    ("mcap", None, "not a whole MCAP file (no MCAP header)"),
])
def test_view_refuses_a_recording_that_is_not_whole(run, tmp_path, capsys, kind, cut, words):
    """A truncated or garbage recording is one line and exit 2, with or without a display, and
    with --web it is not served."""
    from sim.cli.main import main

    data = run["paths"][kind].read_bytes()
    bad = tmp_path / f"bad.{kind}"
    bad.write_bytes(data[: int(len(data) * cut)] if cut else bytes(range(256)) * 8)
    for extra in ([], ["--web"]):
        assert main(["view", str(bad), *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err


def test_view_option_errors_are_one_line(run, capsys):
    from sim.cli.main import main

    for args, words in ((["--port", "70000"], "argument --port: port out of range (0 to 65535): 70000"),
                        (["--web", "--bind", "not-an-ip"], "--bind 'not-an-ip': not an address this machine can")):
        with pytest.raises(SystemExit) if "--port" in args else contextlib.nullcontext():
            rc = main(["view", str(run["paths"]["rrd"]), *args])
            assert rc == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err


def test_the_fast_mcap_writer_writes_the_library_writers_bytes(run, tmp_path):
    """sim.recording.mcapfile's Writer subclass (its add_message packed at once) against mcap's
    own Writer: the same recording, byte for byte, over several chunks (a small chunk size)."""
    from mcap.writer import Writer

    from sim.recording import mcapfile
    from sim.recording.rundata import prepare

    data = prepare(run["plan"], run["result"], run["report"])
    fast = mcapfile.fast_writer_class()

    def small(cls):
        class Small(cls):
            def __init__(self, *a, **k):
                super().__init__(*a, chunk_size=64 * 1024, **k)
        return Small

    for make in (lambda c: c, small):
        mcapfile.write_mcap(data, tmp_path / "lib.mcap", writer_class=make(Writer))
        mcapfile.write_mcap(data, tmp_path / "fast.mcap", writer_class=make(fast))
        lib, ours = (tmp_path / "lib.mcap").read_bytes(), (tmp_path / "fast.mcap").read_bytes()
        assert len(lib) > 50_000 and lib == ours
