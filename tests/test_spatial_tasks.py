"""Spatial task files (rsplan.tasks.spatial), the spatial planner (rsplan.planners.spatial) and
``rsplan plan`` / ``rsplan run`` of a spatial task (sim.runs.spatial): keys, one-line errors, the
suite's outcomes, and the run's report against MuJoCo."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from rsplan.core import rotation
from rsplan.core.errors import TaskError
from rsplan.tasks.load import load_task as load_any_task
from rsplan.tasks.spatial import parse_spatial_task

ROOT = Path(__file__).resolve().parents[1]
SUITE = ROOT / "tasks" / "spatial"
REACH = (SUITE / "spatial_6dof_reach.toml").read_text().replace('model = "../../mjcf/', f'model = "{ROOT}/mjcf/')


def _parse(text, origin="s.toml"):
    return parse_spatial_task(text, origin, ROOT)


def test_the_keys_parse_into_radians_and_unit_quaternions():
    t = _parse(REACH.replace("base_attitude_rpy_deg = [0.0, 0.0, 0.0]", "base_attitude_rpy_deg = [10.0, -20.0, 30.0]")
               + "\n")
    assert np.allclose(rotation.rpy_deg(t.start_quat), [10.0, -20.0, 30.0])
    assert math.isclose(t.rotation_limit, math.radians(2.0)) and t.cells == 32 and t.planner == "attitude"
    assert np.allclose(np.degrees(t.start_joints), [20.0, 40.0, -70.0, 30.0, 25.0, 15.0])
    q = _parse(REACH.replace("base_attitude_rpy_deg = [0.0, 0.0, 0.0]", "base_attitude_quat = [0.0, 0.0, 0.0, 1.0]"))
    assert np.allclose(q.start_quat, [0, 0, 0, 1])
    free = _parse(REACH.replace("orientation_rpy_deg = [-59.903, 25.3567, 95.6401]", 'orientation = "free"'))
    assert free.goal_quat is None
    axes = _parse(REACH.replace("base_rotation_deg = 2.0", "base_rotation_deg = 2.0\nyaw_deg = [-1.0, 1.0]"))
    assert axes.axis_limits == {"yaw": (math.radians(-1.0), math.radians(1.0))}


def test_rpy_round_trips():
    rng = np.random.default_rng(4)
    rpy = np.column_stack([rng.uniform(-179, 179, 50), rng.uniform(-89, 89, 50), rng.uniform(-179, 179, 50)])
    for r in rpy:
        assert np.allclose(rotation.rpy_deg(rotation.from_rpy_deg(r)), r, atol=1e-9)


@pytest.mark.parametrize("old, new, key", [
    ("base_rotation_deg = 2.0", "base_rotation_deg = 0.0", "limits.base_rotation_deg"),
    ("base_rotation_deg = 2.0", "base_rotation_deg = -1.0", "limits.base_rotation_deg"),
    ("orientation_rpy_deg = [-59.903, 25.3567, 95.6401]", "orientation_rpy_deg = [1.0, 2.0]", "goal.orientation_rpy_deg"),
    ("orientation_rpy_deg = [-59.903, 25.3567, 95.6401]", 'orientation = "fixed"', "goal.orientation"),
    ("base_attitude_rpy_deg = [0.0, 0.0, 0.0]", "base_attitude_quat = [1.0, 0.1, 0.0, 0.0]", "start.base_attitude_quat"),
    ("base_attitude_rpy_deg = [0.0, 0.0, 0.0]", "base_attitude_quat = [1.0, 0.0, 0.0]", "start.base_attitude_quat"),
    ("position_m = [0.60, 0.32, 2.85]", "position_m = [0.60, 0.32]", "goal.position_m"),
    ("base_rotation_deg = 2.0", "base_rotation_deg = 2.0\nroll_deg = [1.0, -1.0]", "limits.roll_deg"),
    ("cells = 32", "cells = 32\nsize = 4", "grid.size"),
    ("[timing]", "[timing]\nredundancy = \"hold\"", "timing.redundancy"),
    ("segment_duration_s = 10.0", "segment_duration_s = 1e7", "timing.interval_s"),
    ("[timing]", "[sim]\ntimestep_s = 1e-7\n[timing]", "sim.timestep_s"),
])
def test_bad_spatial_keys_are_one_line_naming_the_key(old, new, key):
    assert old in REACH
    with pytest.raises(TaskError) as e:
        _parse(REACH.replace(old, new, 1), "bad.toml")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"bad.toml: {key}:"), msg


@pytest.mark.parametrize("model, words", [
    ("ffsm_3dof.xml", "is a planar chain"),
    ("spatial_7dof.xml", "7 joints"),
])
def test_a_spatial_task_on_a_model_it_does_not_fit_is_one_line_exit_2(tmp_path, capsys, model, words):
    from sim.cli.main import main

    path = tmp_path / "t.toml"
    path.write_text(REACH.replace("spatial_6dof.xml", model))
    assert main(["plan", str(path), "--json", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rsplan: error: ") and words in err[0], err
    assert not (tmp_path / "p.json").exists()


def test_a_planar_task_on_a_spatial_model_says_which_keys_to_give(tmp_path, capsys):
    from sim.cli.main import main

    path = tmp_path / "p.toml"
    path.write_text((ROOT / "tasks" / "paper_3dof.toml").read_text().replace(
        'model = "../mjcf/ffsm_3dof.xml"', f'model = "{ROOT}/mjcf/spatial_6dof.xml"'))
    assert main(["plan", str(path), "--json", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "a spatial task gives [goal] position_m" in err[0], err


@pytest.mark.parametrize("old, new, words", [
    ("position_m = [0.60, 0.32, 2.85]", "position_m = [0.48328951, 0.40389645, 2.77192545]", "nothing to plan"),
    ("[timing]", "[timing]\nredundancy = \"min_base_rotation\"", "needs joints to spare"),
])
def test_plans_that_cannot_be_made_are_one_line_exit_2(tmp_path, capsys, old, new, words):
    from sim.cli.main import main

    path = tmp_path / "t.toml"
    path.write_text(REACH.replace(old, new, 1))
    assert main(["plan", str(path), "--json", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err


def test_a_pure_turn_is_planned_and_followed():
    """The goal at the start's position, its attitude turned 5 deg about z: one segment, a turn."""
    from rsplan.planners.spatial import plan_spatial

    text = REACH.replace("position_m = [0.60, 0.32, 2.85]", "position_m = [0.48328951, 0.40389645, 2.77192545]")
    text = text.replace("orientation_rpy_deg = [-59.903, 25.3567, 95.6401]", "orientation_rpy_deg = [-59.903, 25.3567, 100.6401]")
    p = plan_spatial(_parse(text))
    assert p.realizable, (p.reason, p.detail)
    assert len(p.waypoints) == 2 and np.allclose(rotation.rpy_deg(p.waypoint_quats[-1]), [-59.903, 25.3567, 100.6401])
    assert np.abs(p.trajectory.ee_pos - p.start_position).max() < 1e-8


def test_the_planar_loader_names_a_spatial_file_and_hold_is_refused(tmp_path, capsys):
    from rsplan.tasks.planar import load_task
    from sim.cli.main import main

    with pytest.raises(TaskError, match="goal.position_m: a spatial task"):
        load_task(SUITE / "spatial_6dof_reach.toml")
    assert main(["run", str(SUITE / "spatial_6dof_reach.toml"), "--planner", "hold", "--out", str(tmp_path)]) == 2
    assert "planned by attitude or paper" in capsys.readouterr().err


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

    from sim.recording.mcapfile import message_classes
    from sim.recording.spatial import SPATIAL, TOPICS

    Base = message_classes("rsplan/spatial.proto", SPATIAL)["SpatialBase"]
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        msgs = [(ch.topic, schema.name, m.data) for schema, ch, m in reader.iter_messages()]
    counts = Counter(t for t, _, _ in msgs)
    assert set(counts) == set(TOPICS) and counts["/tf"] == counts["/base"] == 1000
    assert {n for t, n, _ in msgs if t == "/tf"} == {"foxglove.FrameTransforms"}
    base = [Base.FromString(d) for t, _, d in msgs if t == "/base"]
    assert abs(max(b.rotation_measured_deg for b in base) - report["measured"]["base_rotation_deg_max"]) < 1e-3
    assert max(b.rotation_diff_from_predicted_deg for b in base) < 1e-3
    assert all(b.rotation_limit_deg == 2.0 for b in base)


def test_axis_bounds_narrow_the_practical_set():
    """A yaw bound keeps only the ball's samples within it (the practical set, Eq. 20), and the
    start attitude, inside it, stays."""
    from rsplan.spatial import spaces as ss
    from rsplan.planners.spatial import within_axis_limits

    t = _parse(REACH.replace("base_rotation_deg = 2.0", "base_rotation_deg = 2.0\nyaw_deg = [-0.5, 0.5]"))
    ball = ss.rotation_ball(t.start_quat, t.rotation_limit, axes=t.ball_axes, levels=t.ball_levels)
    kept = within_axis_limits(t, ball)
    yaw = rotation.rpy_deg(kept.quats)[:, 2]
    assert 1 < len(kept.quats) < len(ball.quats) and np.all(np.abs(yaw) <= 0.5)
    assert np.abs(rotation.rpy_deg(ball.quats)[:, 2]).max() > 1.0  # the ball itself reaches past the bound
    assert np.allclose(kept.quats[0], t.start_quat)
