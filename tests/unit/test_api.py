"""The Python API: rsplan.load_task, rsplan.plan (the Plan protocol), sim.run, sim.sweep, and the
README's Python example, run as written."""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import rsplan
import sim
from rsplan.core.errors import RsplanError, TaskError

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "tasks" / "paper_3dof.toml"
SPATIAL = ROOT / "tasks" / "spatial" / "spatial_6dof_reach.toml"


def test_load_task_reads_both_kinds():
    planar, spatial = rsplan.load_task(PAPER), rsplan.load_task(SPATIAL)
    assert isinstance(planar, rsplan.Task) and isinstance(spatial, rsplan.SpatialTask)
    assert rsplan.pipeline_of(planar).name == "planar" and rsplan.pipeline_of(spatial).name == "spatial"


def test_load_task_errors_are_the_projects_own_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nmodel = "nowhere.xml"\n')
    with pytest.raises(TaskError) as e:
        rsplan.load_task(bad)
    assert isinstance(e.value, RsplanError) and "\n" not in str(e.value) and str(e.value).endswith("goal: missing")
    with pytest.raises(TaskError, match="does not exist"):
        rsplan.load_task(tmp_path / "missing.toml")


@pytest.mark.parametrize("path, pipeline", [(PAPER, "planar"), (SPATIAL, "spatial")])
def test_plan_satisfies_the_plan_protocol(path, pipeline):
    p = rsplan.plan(rsplan.load_task(path))
    assert p.pipeline == pipeline and p.realizable and p.reason == "realizable" and p.reason_kind is None
    assert p.trajectory is not None and p.trajectory.theta.shape[1] == len(p.task.start_joints)
    r = p.report()
    assert r["realizable"] is True and r["reason_kind"] is None and r["name"] == p.task.name


def test_plan_with_another_planner_and_a_refusal():
    task = rsplan.load_task(ROOT / "tasks" / "tight_limit.toml")
    paper = rsplan.plan(task, planner="paper")
    assert paper.task.planner == "paper" and task.planner == "attitude"  # the task itself is unchanged
    refused = rsplan.plan(rsplan.load_task(ROOT / "tasks" / "goal_outside_mrs.toml"))
    assert not refused.realizable and refused.reason == "goal outside MRS" and refused.reason_kind == "proof"
    with pytest.raises(TaskError, match="a spatial task is planned by attitude or paper or hold"):
        rsplan.plan(rsplan.load_task(SPATIAL), planner="holding")
    with pytest.raises(TaskError, match="--planner paper: .* the paper planner cannot aim"):
        rsplan.plan(rsplan.load_task(ROOT / "tasks" / "arms" / "ur5e_bus60_turn10deg.toml"), planner="paper")


def test_sim_run_of_a_task_and_of_its_plan(tmp_path):
    task = rsplan.load_task(PAPER)
    r = sim.run(task, out=tmp_path / "a", record=False)
    assert r.verdict == "pass" and r.passed and r.realizable and r.failures == ()
    assert Path(r.files["json"]).is_file() and r.report()["measured"]["linear_momentum_max"] < 1e-6
    p = rsplan.plan(task)
    again = sim.run(p, out=tmp_path / "b", record=False)
    strip = lambda rep: {k: v for k, v in rep.items() if k not in ("timings_s", "sim", "logs")}  # noqa: E731
    assert strip(again.report()) == strip(r.report())
    with pytest.raises(TaskError):
        sim.run(p, planner="paper")
    with pytest.raises(TaskError, match="planned by"):
        sim.run(rsplan.load_task(SPATIAL), out=tmp_path / "c", planner="holding", record=False)
    assert not (tmp_path / "c").exists() or not any((tmp_path / "c").iterdir())


def test_sim_run_of_a_spatial_task_and_an_unrealizable_one(tmp_path):
    r = sim.run(rsplan.load_task(SPATIAL), out=tmp_path, record=False)
    assert r.passed and r.report()["kind"] == "spatial" and r.report()["measured"]["base_rotation_deg_max"] < 2.0
    u = sim.run(rsplan.load_task(ROOT / "tasks" / "goal_outside_mrs.toml"), out=tmp_path, record=False)
    assert u.verdict == "unrealizable" and not u.realizable and not u.passed and u.report()["measured"] is None


def test_sim_sweep(tmp_path):
    s = sim.sweep(rsplan.load_task(ROOT / "tasks" / "sweeps" / "paper_3dof_sweep.toml"), samples=2, workers=1,
                  out=tmp_path)
    assert s.verdict in ("pass", "fail") and s.pass_rate in (0.0, 0.5, 1.0)
    assert s.report()["samples"] == 2 and Path(s.files[".sweep.json"]).is_file()


def _readme_python() -> str:
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(encoding="utf-8"), re.S)
    assert blocks, "the README has no ```python example"
    return blocks[0]


def test_the_readme_python_example_runs_as_written(tmp_path):
    """The README's first Python block, run from the repository root in a fresh process (it names
    task files relative to the root), with its output folder moved under tmp_path."""
    code = _readme_python().replace('"logs"', repr(str(tmp_path / "logs")))
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert "pass" in done.stdout and (tmp_path / "logs").is_dir()
