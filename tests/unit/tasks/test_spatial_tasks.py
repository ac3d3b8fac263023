"""Spatial task files (rsplan.tasks.spatial) and the spatial planner's refusals of bad input:
the keys, one-line errors with exit 2, a pure turn, the axis bounds. The suite's outcomes and
the run against MuJoCo are in tests/e2e/test_spatial_suite.py."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rsplan.core import rotation
from rsplan.core.errors import TaskError
from rsplan.tasks.spatial import parse_spatial_task

ROOT = Path(__file__).resolve().parents[3]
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
    ("cells = 32", "cells = 32\nball_axes = 3", "grid.ball_axes"),
    ("base_rotation_deg = 2.0", "base_rotation_deg = 2.0\nyaw_deg = [1.0, 2.0]", "limits.yaw_deg"),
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


def test_the_planar_loader_names_a_spatial_file_and_an_unknown_planner_is_refused(tmp_path, capsys):
    from rsplan.tasks.planar import load_task
    from sim.cli.main import main

    with pytest.raises(TaskError, match="goal.position_m: a spatial task"):
        load_task(SUITE / "spatial_6dof_reach.toml")
    with pytest.raises(SystemExit) as ei:
        main(["run", str(SUITE / "spatial_6dof_reach.toml"), "--planner", "nope", "--out", str(tmp_path)])
    assert ei.value.code == 2 and "invalid choice: 'nope'" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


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


@pytest.mark.parametrize("old, new, words", [
    ("cells = 32", "cells = 4\nball_axes = 4096\nball_levels = 64", "grid.ball_axes: the rotation ball's attitudes"),
    ("cells = 32", "cells = 96\nball_axes = 2048\nball_levels = 8", "grid.cells: membership tests (cells^3 x ball"),
    ("cells = 32", "cells = 32\nsamples = 2000000", "grid.samples: sampled membership tests (samples x ball"),
])
def test_spatial_work_past_its_budget_is_one_line_before_the_work(tmp_path, capsys, old, new, words):
    import time

    from sim.cli.main import main

    path = tmp_path / "t.toml"
    text = REACH.replace(old, new, 1)
    if "samples = 2000000" in new:  # sampled membership: the end-effector's attitude free
        text = text.replace("orientation_rpy_deg = [-59.903, 25.3567, 95.6401]", 'orientation = "free"')
    path.write_text(text)
    t0 = time.perf_counter()
    assert main(["plan", str(path), "--json", str(tmp_path / "p.json")]) == 2
    assert time.perf_counter() - t0 < 10  # refused before the spaces are built
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0] and "is over the budget of" in err[0], err
