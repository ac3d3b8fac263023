"""The pytest plugin (sim/pytest_plugin.py): task files as test items, run as a user's CI would
(`pytest tasks/ --junitxml ...` in a child process, the plugin found by its entry point)."""
from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

from rs_helpers import ROOT


def _copy(name, folder, **edits):
    text = (ROOT / "tasks" / name).read_text().replace("../mjcf", (ROOT / "mjcf").as_posix())
    for old, new in edits.items():
        assert old in text
        text = text.replace(old, new)
    (folder / name).write_text(text)


def test_tasks_are_items_with_junit_and_messages(tmp_path):
    _copy("goal_outside_mrs.toml", tmp_path, **{'verdict = "unrealizable"\nreason': 'verdict = "pass"\nreason'})
    _copy("empty_practical_range.toml", tmp_path)
    (tmp_path / "notes.toml").write_text('title = "not a task: no [expect]"\n')
    (tmp_path / "broken.toml").write_text('name = "broken"\nmodel = "nowhere.xml"\n[expect]\nverdict = "pass"\n')
    junit = tmp_path / "junit.xml"
    r = subprocess.run([sys.executable, "-m", "pytest", str(tmp_path), "-q", "-p", "no:cacheprovider",
                        "--rootdir", str(tmp_path), f"--junitxml={junit}"], capture_output=True, text=True,
                       cwd=tmp_path, timeout=300)
    assert r.returncode == 1, r.stdout + r.stderr
    cases = {(tc.get("classname").split(".")[0], tc.get("name")): [c.tag for c in tc]
             for tc in ET.parse(junit).getroot().iter("testcase")}
    assert cases == {("goal_outside_mrs", "attitude"): ["failure"], ("goal_outside_mrs", "paper"): [],
                     ("empty_practical_range", "attitude"): [], ("empty_practical_range", "paper"): [],
                     ("broken", "load"): ["failure"]}
    assert "verdict 'unrealizable', expected 'pass' (the task is not realizable: goal outside MRS" in r.stdout
    assert "broken.toml: goal: missing" in r.stdout  # a file that does not load: its one-line error
    # -k selects by task and planner, as for any test.
    r = subprocess.run([sys.executable, "-m", "pytest", str(tmp_path), "-q", "-p", "no:cacheprovider",
                        "--rootdir", str(tmp_path), "-k", "empty_practical_range and paper"],
                       capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0 and "1 passed" in r.stdout, r.stdout


def test_version_help_and_plan_planner(tmp_path):
    import json

    def cli(*argv):
        r = subprocess.run([sys.executable, "-m", "sim", *argv], capture_output=True, text=True, cwd=tmp_path,
                           timeout=120)
        cli.stderr = r.stderr
        return r.returncode, r.stdout

    rc, out = cli("--version")
    assert rc == 0 and out.startswith("rsplan ")
    rc, out = cli("--help")
    assert rc == 0 and "exit codes: 0 realizable / pass, 1 fail, 2 bad input, 3 not realizable" in out and "tasks/" in out
    assert cli.stderr == ""  # --help and --version: no status line
    rc, out = cli("plan", str(ROOT / "tasks" / "paper_3dof.toml"), "--planner", "paper")
    assert rc == 0 and "  planner: the paper's, quintic timing" in out
    # Another planner than the task's own: its own file name, beside the default planner's.
    assert [p.name for p in (tmp_path / "logs").iterdir()] == ["paper-3dof.paper.plan.json"]
    rep = json.loads((tmp_path / "logs" / "paper-3dof.paper.plan.json").read_text())
    assert rep["planner"] == "paper" and rep["planner_choice"]["path"] == "shortest PGRS path"
    assert "REALIZABLE (shortest PGRS path, the paper's planner)" in out
    # The console's first line and the planning stages, on stderr.
    assert cli.stderr.startswith(f"  rsplan plan: {ROOT / 'tasks' / 'paper_3dof.toml'}; loading ")
    assert "  planning: paper-3dof, the paper's planner\n" in cli.stderr
    assert "  planning: MRS, GRS and PGRS on 512000 cells\n" in cli.stderr
