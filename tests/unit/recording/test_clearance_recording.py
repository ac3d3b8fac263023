"""The recordings of a run with geom pairs (sim.physics.clearance): the clearance series and the
margin in the Rerun plots, the MCAP topic ``/clearance`` (one message per sample) and the closest
pair marked in 3-D at its closest moment; read back with the mcap reader (the schemas stored in
the file) and Rerun's own ``rrd verify`` / ``rrd stats``. Identical runs write identical MCAP
files, and a run without pairs writes today's.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import mcap.reader as mcap_reader
import numpy as np
import pytest

from clearance_helpers import THROUGH, chain_model, chain_plan, pairs_of, with_collision
from rsplan.model.collision import CollisionSet
from sim.physics.execute import simulate
from sim.physics.measure import measure
from sim.recording.mcapfile import CLEARANCE_TOPICS, write_mcap
from sim.recording.rundata import prepare


def _report(plan, result) -> dict:
    rep = plan.report()
    rep.update(measured=measure(result).report(), verdict="fail")
    return rep


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    from sim.recording.record import record_run

    plan = chain_plan(tmp_path_factory.mktemp("chain"))
    cs = CollisionSet(pairs_of(chain_model(plan), THROUGH), margin_m=0.05)
    p = with_collision(plan, cs)
    result = simulate(p)
    report = _report(p, result)
    paths = record_run(p, result, report, tmp_path_factory.mktemp("logs"))
    return {"plan": p, "bare": plan, "result": result, "report": report, "paths": paths,
            "data": prepare(p, result, report)}


def _messages(path) -> tuple[dict, dict]:
    """({topic: [(log_time, decoded)]}, {topic: channel metadata}), decoded with the file's schemas."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    out, meta, cls = {}, {}, {}
    with open(path, "rb") as fh:
        reader = mcap_reader.make_reader(fh)
        for schema, channel, msg in reader.iter_messages(log_time_order=False):
            if schema.id not in cls:
                pool = descriptor_pool.DescriptorPool()
                for f in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
                    pool.Add(f)
                cls[schema.id] = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
            out.setdefault(channel.topic, []).append((msg.log_time, cls[schema.id].FromString(msg.data)))
            meta[channel.topic] = dict(channel.metadata)
    return out, meta


def test_mcap_has_one_clearance_message_per_sample_with_each_pairs_distance(run):
    msgs, meta = _messages(run["paths"]["mcap"])
    data, cl = run["data"], run["result"].clearance
    got = msgs["/clearance"]
    assert [t for t, _ in got] == [t for t, _ in msgs["/tf"]] == list(data.t_ns)
    dist = np.array([list(m.distance_m) for _, m in got])
    np.testing.assert_array_equal(dist, cl.sample_m[data.indices])
    np.testing.assert_array_equal([m.min_m for _, m in got], dist.min(axis=1))
    assert {m.margin_m for _, m in got} == {0.05}
    assert meta["/clearance"]["pairs"] == "base_box / link2_geom; solar_array / link3_geom"
    # The sample of the smallest clearance is recorded: the recorded minimum is the samples'.
    assert dist.min() == cl.sample_m.min()


def test_mcap_marks_the_closest_pair_at_its_closest_moment(run):
    msgs, _ = _messages(run["paths"]["mcap"])
    cl = run["result"].clearance
    (t, scene), = msgs["/scene/clearance"]
    assert t == round(cl.closest_t_s * 1e9)
    ent, = scene.entities
    assert ent.frame_id == "world"
    kv = {x.key: x.value for x in ent.metadata}
    assert kv["pair"] == "base_box / link2_geom" and float(kv["clearance_m"]) == cl.min_clearance_m
    pts = np.array([[p.x, p.y, p.z] for p in ent.lines[0].points])
    np.testing.assert_array_equal(pts.ravel(), cl.fromto)


def _rerun() -> list[str]:
    return [str(Path(sys.executable).parent / "rerun")]


def test_rrd_plots_each_pair_and_the_margin_and_marks_the_closest_pair(run):
    path = run["paths"]["rrd"]
    ok = subprocess.run(_rerun() + ["rrd", "verify", str(path)], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    out = subprocess.run(_rerun() + ["rrd", "stats", str(path)], capture_output=True, text=True)
    listed = {line.split(":")[0].strip() for line in out.stdout.splitlines() if line.startswith("/")}
    assert {"/plots/clearance/pair0_base_box___link2_geom", "/plots/clearance/pair1_solar_array___link3_geom",
            "/plots/clearance/margin", "/world/clearance/closest"} <= listed


def test_identical_runs_write_identical_mcap_files_and_no_pairs_writes_todays(run, tmp_path):
    p, bare = run["plan"], run["bare"]
    again = simulate(p)
    write_mcap(prepare(p, again, _report(p, again)), tmp_path / "again.mcap")
    write_mcap(run["data"], tmp_path / "first.mcap")
    assert (tmp_path / "again.mcap").read_bytes() == (tmp_path / "first.mcap").read_bytes()
    files, rep = [], None
    for i, cs in enumerate((None, CollisionSet(()), CollisionSet(p.collision.pairs, 0.05, enabled=False))):
        q = with_collision(bare, cs)
        r = simulate(q)
        rep = rep or _report(q, r)  # one report for the three (the plan's own block names its set)
        assert measure(r).report() == rep["measured"]
        write_mcap(prepare(q, r, rep), tmp_path / f"none{i}.mcap")
        files.append((tmp_path / f"none{i}.mcap").read_bytes())
    assert files[0] == files[1] == files[2]
    msgs, _ = _messages(tmp_path / "none0.mcap")
    assert not set(CLEARANCE_TOPICS) & set(msgs)


def test_the_spatial_recordings_carry_the_clearance_too(tmp_path):
    import rsplan
    from rsplan.model.robot import load_robot

    from sim.physics.spatial import build_spatial_plant, execute
    from sim.recording.spatial import write_spatial_mcap, write_spatial_rrd
    from sim_helpers import ROOT

    task = rsplan.load_task(ROOT / "tasks" / "spatial" / "spatial_6dof_reach.toml")
    plan = rsplan.plan(task)
    pairs = pairs_of(load_robot(task.model_path, task.robot).model, [["base_box", "hand/geom0"]])
    r = execute(task.model_path, plan.trajectory, robot=task.robot, collision=CollisionSet(pairs, 0.02))
    plant = build_spatial_plant(task.model_path, plan.chain, robot=task.robot)
    report = {"name": task.name, "verdict": "pass"}
    write_spatial_mcap(tmp_path / "s.mcap", plan, r, plant, report)
    write_spatial_rrd(tmp_path / "s.rrd", plan, r, plant, report)
    msgs, meta = _messages(tmp_path / "s.mcap")
    assert len(msgs["/clearance"]) == len(r.sample_t) and meta["/clearance"]["pairs"] == "base_box / hand/geom0"
    np.testing.assert_array_equal([m.distance_m[0] for _, m in msgs["/clearance"]], r.clearance.sample_m[:, 0])
    assert len(msgs["/scene/clearance"]) == 1
    out = subprocess.run(_rerun() + ["rrd", "stats", str(tmp_path / "s.rrd")], capture_output=True, text=True)
    assert "/plots/clearance/pair0_base_box___hand_geom0" in out.stdout and "/world/clearance/closest" in out.stdout
