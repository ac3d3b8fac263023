"""Task files (TOML): parsing, units, defaults, and one-line errors naming file and key (§10-11)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from rs_helpers import PAPER_MJCF, PAPER_TASK, write
from rsplan.core.errors import TaskError
from rsplan.tasks.examples import EMBEDDED, PAPER_MODEL, paper_task
from rsplan.core.grid import GridSpec
from rsplan.tasks.planar import load_task, parse_task

DEG = math.pi / 180

MINIMAL = f"""
name = "t"
model = "{PAPER_MJCF}"
[start]
joints_deg = [30.0, 90.0, -30.0]
base_attitude_deg = 0.0
[goal]
pose = [0.0, -4.0, -90.0]
[limits]
base_attitude_deg = [-20.0, 20.0]
"""


def test_paper_task_file():
    t = load_task(PAPER_TASK)
    assert t.name == "paper-3dof"
    assert t.model_path == PAPER_MJCF.resolve()  # relative to the task file
    np.testing.assert_allclose(t.start_joints, np.radians([30, 90, -30]), atol=1e-15)
    assert t.start_base_attitude == 0.0
    np.testing.assert_allclose(t.goal_pose, [0.0, -4.0, -90 * DEG], atol=1e-15)
    np.testing.assert_allclose(t.limits, (-20 * DEG, 20 * DEG), atol=1e-15)
    assert len(t.via) == 1
    np.testing.assert_allclose(t.via[0], [2.1, 0.7, -12.5363 * DEG], atol=1e-15)
    # The paper's grid, spelled out in the file (401.0704 deg = 7 rad to 7 digits).
    assert t.grid.cells == (80, 80, 80) and t.grid.base_step == pytest.approx(DEG, abs=1e-15)
    np.testing.assert_allclose(t.grid.size, (16.0, 16.0, 7.0), rtol=2e-7)
    assert (t.timing.segment_duration_s, t.timing.interval_s, t.timing.a5) == (20.0, 0.05, 0.0)
    assert t.text == PAPER_TASK.read_text()


def test_embedded_paper_task_names_itself_and_the_repository_model():
    """With no task file, plan and run use the embedded example: it says so in ``source`` and its
    model resolves to the repository's MJCF, wherever the command runs from."""
    e = paper_task()
    assert e.source == EMBEDDED and e.text == PAPER_TASK.read_text()
    assert e.model_path == PAPER_MODEL.resolve() and e.model_path.is_file()


def test_minimal_task_gets_defaults(tmp_path):
    t = parse_task(MINIMAL, "mini.toml", tmp_path)
    assert t.via == () and t.grid == GridSpec()
    assert (t.timing.segment_duration_s, t.timing.interval_s, t.timing.a5) == (20.0, 0.05, 0.0)


def test_relative_model_path(tmp_path):
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "x.xml").write_text(PAPER_MJCF.read_text())
    t = parse_task(MINIMAL.replace(str(PAPER_MJCF), "m/x.xml"), "t.toml", tmp_path)
    assert t.model_path == (tmp_path / "m" / "x.xml").resolve()


def _edit(text, old, new):
    assert old in text, old
    return text.replace(old, new)


# (case, edited text, the key the message must name, words it must contain)
BAD = [
    ("not_toml", "name = \n[[[", None, ["not valid TOML"]),
    ("unknown_top_key", "colour = 1\n" + MINIMAL, "colour", ["unknown key"]),
    ("unknown_table_key", MINIMAL + "[limits2]\nx = 1\n", "limits2", ["unknown key"]),
    ("unknown_nested_key", _edit(MINIMAL, "base_attitude_deg = 0.0", "base_attitude_deg = 0.0\nspeed = 1"),
     "start.speed", ["unknown key"]),
    ("missing_name", _edit(MINIMAL, 'name = "t"', ""), "name", ["missing"]),
    ("missing_goal_pose", _edit(MINIMAL, "pose = [0.0, -4.0, -90.0]", ""), "goal.pose", ["missing"]),
    ("missing_table", _edit(MINIMAL, "[limits]\nbase_attitude_deg = [-20.0, 20.0]", ""), "limits", ["missing"]),
    ("nan", _edit(MINIMAL, "base_attitude_deg = 0.0", "base_attitude_deg = nan"), "start.base_attitude_deg",
     ["finite"]),
    ("nan_in_vector", _edit(MINIMAL, "[30.0, 90.0, -30.0]", "[30.0, nan, -30.0]"), "start.joints_deg", ["finite"]),
    ("inf", _edit(MINIMAL, "[0.0, -4.0, -90.0]", "[0.0, inf, -90.0]"), "goal.pose", ["finite"]),
    ("minus_inf_limit", _edit(MINIMAL, "[-20.0, 20.0]", "[-inf, 20.0]"), "limits.base_attitude_deg", ["finite"]),
    ("goal_too_short", _edit(MINIMAL, "[0.0, -4.0, -90.0]", "[0.0, -4.0]"), "goal.pose", ["3 values", "got 2"]),
    ("goal_not_numbers", _edit(MINIMAL, "[0.0, -4.0, -90.0]", '[0.0, "x", -90.0]'), "goal.pose", ["number"]),
    ("goal_psi_out_of_band", _edit(MINIMAL, "[0.0, -4.0, -90.0]", "[0.0, -4.0, 190.0]"), "goal.pose", ["[-180, 180]"]),
    ("limits_reversed", _edit(MINIMAL, "[-20.0, 20.0]", "[20.0, -20.0]"), "limits.base_attitude_deg", ["lo < hi"]),
    ("model_missing", _edit(MINIMAL, str(PAPER_MJCF), "nope.xml"), "model", ["does not exist"]),
    ("grid_zero_cells", MINIMAL + "[grid]\ncells = [0, 80, 80]\n", "grid.cells", ["positive"]),
    ("grid_negative_cells", MINIMAL + "[grid]\ncells = [80, -1, 80]\n", "grid.cells", ["positive"]),
    ("grid_float_cells", MINIMAL + "[grid]\ncells = [80, 80.5, 80]\n", "grid.cells", ["integer"]),
    ("grid_zero_size", MINIMAL + "[grid]\nsize = [16.0, 0.0, 400.0]\n", "grid.size", ["positive"]),
    ("grid_step", MINIMAL + "[grid]\nbase_step_deg = 0\n", "grid.base_step_deg", ["positive"]),
    ("timing_not_whole", MINIMAL + "[timing]\nsegment_duration_s = 20.0\ninterval_s = 0.03\n", "timing.interval_s",
     ["whole number"]),
    ("via_short", MINIMAL + "[path]\nvia = [[2.1, 0.7]]\n", "path.via", ["3 values"]),
    ("via_nan", MINIMAL + "[path]\nvia = [[2.1, nan, 0.0]]\n", "path.via", ["finite"]),
    ("name_with_slash", _edit(MINIMAL, 'name = "t"', 'name = "../t"'), "name", ["file-name-safe"]),
    ("start_not_table", _edit(MINIMAL, "[start]\njoints_deg = [30.0, 90.0, -30.0]\nbase_attitude_deg = 0.0\n", "")
     .replace('name = "t"', 'name = "t"\nstart = 5'), "start", ["table"]),
    ("empty_joints", _edit(MINIMAL, "[30.0, 90.0, -30.0]", "[]"), "start.joints_deg", ["at least one"]),
    ("grid_too_many_cells", MINIMAL + "[grid]\ncells = [1000000, 1000000, 80]\n", "grid.cells", ["more than"]),
    ("timing_too_long", MINIMAL + "[timing]\nsegment_duration_s = 1e300\ninterval_s = 1e299\n",
     "timing.segment_duration_s", ["at most"]),
    ("timing_too_many_intervals", MINIMAL + "[timing]\nsegment_duration_s = 1e5\ninterval_s = 1e-5\n",
     "timing.interval_s", ["over the budget"]),
    ("expect_bad_verdict", MINIMAL + "[expect]\nverdict = 5\n", "expect.verdict", ["one of"]),
    ("expect_bad_failures", MINIMAL + "[expect]\nfailures_paper = [1]\n", "expect.failures_paper", ["list"]),
]


@pytest.mark.parametrize("case,text,key,words", BAD, ids=[b[0] for b in BAD])
def test_bad_task_is_one_line_naming_file_and_key(tmp_path, case, text, key, words):
    path = write(tmp_path, f"{case}.toml", text)
    with pytest.raises(TaskError) as ei:
        load_task(path)
    msg = str(ei.value)
    assert "\n" not in msg, msg
    assert msg.startswith(f"{path}: "), msg
    if key is not None:
        assert msg.startswith(f"{path}: {key}: "), msg
    for w in words:
        assert w in msg, (w, msg)


def test_task_file_missing_or_unreadable(tmp_path):
    with pytest.raises(TaskError, match="does not exist"):
        load_task(tmp_path / "nope.toml")
    p = tmp_path / "latin1.toml"
    p.write_bytes(b'name = "\xe9"\n')
    with pytest.raises(TaskError) as ei:
        load_task(p)
    assert str(p) in str(ei.value) and "\n" not in str(ei.value)
