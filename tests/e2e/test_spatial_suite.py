"""The spatial suite end to end (tasks/spatial/): each task plans as its file says, the
null-space plan of the tight task is kept and MuJoCo agrees, and ``rsplan run`` writes its
report and recordings (sim.runs.spatial)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from rsplan.tasks.load import load_task as load_any_task

ROOT = Path(__file__).resolve().parents[2]
SUITE = ROOT / "tasks" / "spatial"
REACH = (SUITE / "spatial_6dof_reach.toml").read_text().replace('model = "../../mjcf/', f'model = "{ROOT}/mjcf/')


@pytest.mark.parametrize("name, planner, reason", [
    ("spatial_6dof_goal_outside_pgrs", "attitude", "goal outside the spatial PGRS"),
    ("spatial_6dof_singular", "attitude", "dynamic singularity on the path"),
    ("spatial_7dof_singular", "attitude", "dynamic singularity on the path"),
    ("spatial_6dof_tight_limit", "paper", "realizable"),
])
def test_the_suite_tasks_plan_as_their_files_say(name, planner, reason):
    import dataclasses

    from rsplan.planners.spatial import plan_spatial

    task = dataclasses.replace(load_any_task(SUITE / f"{name}.toml"), planner=planner)
    p = plan_spatial(task)
    assert p.reason == reason, p.detail
    if reason == "realizable":  # the plain path leaves the 1 deg limit: the paper planner returns it
        assert p.predicted()["base_rotation_deg_max"] > math.degrees(task.rotation_limit)


def test_the_tight_task_is_kept_by_the_null_space_and_mujoco_agrees(tmp_path):
    from sim.runs.spatial import run as run_spatial

    task = load_any_task(SUITE / "spatial_6dof_tight_limit.toml")
    r = run_spatial(task, tmp_path, record=False)
    assert r["verdict"] == "pass" and r["path"]["redundancy"] == "min_base_rotation"
    m, p = r["measured"], r["predicted"]
    assert m["base_rotation_deg_max"] < 1.0 and abs(m["base_rotation_deg_max"] - p["base_rotation_deg_max"]) < 1e-3
    assert m["base_rotation_diff_from_predicted_deg_max"] < 1e-3
    assert m["linear_momentum_max"] < 1e-6 and m["angular_momentum_max"] < 1e-6 and m["ee_position_error_m_max"] < 1e-4
    assert set(m["base_attitude_rpy_deg"]) == {"min", "max"} and len(m["base_attitude_rpy_deg"]["max"]) == 3
    on_disk = json.loads((tmp_path / "spatial-6dof-tight-limit.json").read_text())
    assert on_disk["kind"] == "spatial" and on_disk["measured"] == json.loads(json.dumps(m))


def test_rsplan_run_of_the_reach_passes_and_writes_its_report(tmp_path, capsys):
    from sim.cli.main import main

    assert main(["run", str(SUITE / "spatial_6dof_reach.toml"), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "verdict: PASS" in out and "measured - predicted" in out
    r = json.loads((tmp_path / "spatial-6dof-reach.json").read_text())
    assert r["verdict"] == "pass" and r["spaces"]["method"] == "exact" and r["spaces"]["pgrs_cells"] > 0
    assert r["chain_kind"] == "spatial, spherical wrist: exact with a held attitude" and r["chain"]["spare_joints"] == 0
    assert r["measured"]["base_rotation_deg_max"] > 0.5  # the base turns, and stays within 2 deg
    assert r["logs"]["rrd"] == str(tmp_path / "spatial-6dof-reach.rrd")
    from rerun.chunk import RrdReader

    chunks = RrdReader(r["logs"]["rrd"]).stream().to_chunks()
    paths = {c.entity_path for c in chunks}
    for e in ("/world/bodies/base", "/world/bodies/hand", "/world/path", "/world/ee", "/world/pgrs",
              "/plots/base_rotation_deg/measured", "/plots/base_rotation_deg/predicted",
              "/plots/base_rotation_deg/limit", "/plots/base_rpy_deg/roll", "/plots/base_rpy_deg/yaw", "/run/report"):
        assert e in paths, e
    assert any(e.startswith("/world/bodies/forearm/geoms/") for e in paths)  # the MJCF's geometry
    measured = []
    for c in chunks:
        if c.entity_path == "/plots/base_rotation_deg/measured" and not c.is_static:
            rb = c.to_record_batch()
            col = next(n for n in rb.schema.names if n.endswith("scalars"))
            measured += [v[0] for v in rb.column(col).to_pylist()]
    assert len(measured) == 1000 and abs(max(measured) - r["measured"]["base_rotation_deg_max"]) < 1e-3
    _check_mcap(Path(r["logs"]["mcap"]), r)


def _check_mcap(path: Path, report: dict):
    from collections import Counter

    from mcap.reader import make_reader

    from sim.recording.mcapfile import CLEARANCE_TOPICS, message_classes
    from sim.recording.spatial import SPATIAL, TOPICS

    Base = message_classes("rsplan/spatial.proto", SPATIAL)["SpatialBase"]
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        msgs = [(ch.topic, schema.name, m.data) for schema, ch, m in reader.iter_messages()]
    counts = Counter(t for t, _, _ in msgs)
    # The model's geoms collide (mjcf/spatial_6dof.xml), so the run measures its pairs and records them.
    assert set(counts) == set(TOPICS) | set(CLEARANCE_TOPICS) and counts["/tf"] == counts["/base"] == 1000
    assert counts["/clearance"] == 1000 and counts["/scene/clearance"] == 1
    assert {n for t, n, _ in msgs if t == "/tf"} == {"foxglove.FrameTransforms"}
    base = [Base.FromString(d) for t, _, d in msgs if t == "/base"]
    assert abs(max(b.rotation_measured_deg for b in base) - report["measured"]["base_rotation_deg_max"]) < 1e-3
    assert max(b.rotation_diff_from_predicted_deg for b in base) < 1e-3
    assert all(b.rotation_limit_deg == 2.0 for b in base)
