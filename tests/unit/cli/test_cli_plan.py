"""`rsplan plan`: exit codes, the one-line bad-input errors, and the JSON report
contract of §10."""
from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rs_helpers import PAPER_MJCF, PAPER_TASK, write
from sim.cli.main import main

DEG = math.pi / 180
PAPER_TEXT = PAPER_TASK.read_text().replace('"../mjcf/ffsm_3dof.xml"', f'"{PAPER_MJCF}"')

SLIDE_MODEL = PAPER_MJCF.read_text().replace(
    '<joint name="joint2" type="hinge" axis="0 0 1" pos="0 0 0"/>',
    '<joint name="joint2" type="slide" axis="1 0 0" pos="0 0 0"/>')


def run_plan(args, capsys, monkeypatch, cwd: Path):
    """Run `rsplan plan ARGS` in-process from ``cwd``; (exit code, stdout, stderr)."""
    monkeypatch.chdir(cwd)
    rc = main(["plan", *args])
    out, err = capsys.readouterr()
    return rc, out, err


def _edit(old, new, text=PAPER_TEXT):
    assert old in text, old
    return text.replace(old, new)


def _model_file(tmp_path, name, text):
    p = write(tmp_path, name, text)
    return _edit(f'"{PAPER_MJCF}"', f'"{p}"')


# (case, task text or a function of tmp_path giving it, the key the error must name, words)
BAD = [
    ("not_toml", "name = 'x'\n[start\n", None, ["not valid TOML"]),
    ("unknown_key", "colour = 'red'\n" + PAPER_TEXT, "colour", ["unknown key"]),
    ("missing_key", _edit("[goal]\npose = [0.0, -4.0, -90.0]", "[goal]"), "goal.pose", ["missing"]),
    ("nan", _edit("base_attitude_deg = 0.0", "base_attitude_deg = nan"), "start.base_attitude_deg", ["finite"]),
    ("infinite", _edit("pose = [0.0, -4.0, -90.0]", "pose = [0.0, -inf, -90.0]"), "goal.pose", ["finite"]),
    ("goal_wrong_length", _edit("pose = [0.0, -4.0, -90.0]", "pose = [0.0, -4.0]"), "goal.pose",
     ["expected 3 values"]),
    ("start_joints_wrong_length", _edit("joints_deg = [30.0, 90.0, -30.0]", "joints_deg = [30.0, 90.0]"),
     "start.joints_deg", ["expected 3 values", "got 2"]),
    ("model_does_not_exist", _edit(f'"{PAPER_MJCF}"', '"no/such/model.xml"'), "model", ["does not exist"]),
    ("model_wrong_shape", lambda tmp: _model_file(tmp, "slide.xml", SLIDE_MODEL), "model",
     ["slide.xml", "joint 2", "slide joint; only hinge joints are supported"]),
    ("model_does_not_compile", lambda tmp: _model_file(tmp, "broken.xml", "<mujoco><worldbody><bogus/>"), "model",
     ["broken.xml", "does not compile"]),
    ("grid_nonpositive_cells", _edit("cells = [80, 80, 80]", "cells = [80, 0, 80]"), "grid.cells", ["positive"]),
    ("goal_outside_grid", _edit("size = [16.0, 16.0, 401.0704]", "size = [6.0, 6.0, 401.0704]"), "grid.size",
     ["outside the grid"]),
]


@pytest.mark.parametrize("case,text,key,words", BAD, ids=[b[0] for b in BAD])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, monkeypatch, case, text, key, words):
    text = text(tmp_path) if callable(text) else text
    task = write(tmp_path, f"{case}.toml", text)
    out_json = tmp_path / "out" / "report.json"
    rc, out, err = run_plan([str(task), "--json", str(out_json)], capsys, monkeypatch, tmp_path)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert "Traceback" not in err
    assert line.startswith("rsplan: error: ")
    assert str(task) in line, line  # names the file ...
    if key is not None:
        assert f": {key}: " in line, line  # ... and the key
    for w in words:
        assert w in line, (w, line)
    assert not out_json.exists() and not out_json.parent.exists()
    assert not (tmp_path / "logs").exists()


def test_missing_task_file(tmp_path, capsys, monkeypatch):
    rc, out, err = run_plan([str(tmp_path / "nope.toml")], capsys, monkeypatch, tmp_path)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "nope.toml" in err
    assert not (tmp_path / "logs").exists()


def test_console_script_bad_input(tmp_path):
    """The installed entry point: its first line (a status line, indented) at once, then exit
    code 2 with one message line, no traceback, nothing written."""
    import time

    exe = shutil.which("rsplan", path=str(Path(sys.executable).parent))
    cmd = [exe] if exe else [sys.executable, "-m", "sim.cli.main"]
    task = write(tmp_path, "bad.toml", _edit("base_attitude_deg = 0.0", "base_attitude_deg = nan"))
    t0 = time.perf_counter()
    proc = subprocess.Popen([*cmd, "plan", str(task), "--json", str(tmp_path / "r.json")], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = proc.stderr.readline()
    first_s = time.perf_counter() - t0
    out, rest = proc.communicate(timeout=120)
    assert proc.returncode == 2
    # Measured 0.07-0.17 s on a loaded 2-core machine; the bound leaves room for a busy test run.
    assert first.startswith(f"  rsplan plan: {task}; loading ") and first_s < 2.0, (first, first_s)
    messages = [ln for ln in (first + rest).splitlines() if ln.strip() and not ln.startswith("  ")]
    assert len(messages) == 1 and "Traceback" not in rest and out == ""
    assert "start.base_attitude_deg" in messages[0] and str(task) in messages[0]
    assert not (tmp_path / "r.json").exists()


HEAVY = ("numpy", "scipy", "mujoco", "numba", "toppra")


def test_the_first_line_comes_before_the_heavy_imports():
    """sim.__main__ prints the first line (sim.cli.console.announce) before it imports anything
    that imports numpy, SciPy, MuJoCo, numba or toppra: those take seconds."""
    code = (
        "import sys\n"
        "import sim.cli.console as c\n"
        "seen = []\n"
        "real = c.announce\n"
        "def spy(argv=None, stream=None):\n"
        f"    seen.extend(m for m in {HEAVY!r} if m in sys.modules)\n"
        "    real(argv, stream)\n"
        "c.announce = spy\n"
        "sys.argv = ['rsplan', 'plan', '--help']\n"
        "import sim.__main__\n"
        "try:\n"
        "    sim.__main__.main()\n"
        "except SystemExit:\n"
        "    pass\n"
        "print('heavy before the first line:', seen, file=sys.stderr)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "heavy before the first line: []" in r.stderr, r.stderr
    assert "usage: rsplan plan" in r.stdout


def test_the_parser_answers_without_the_heavy_imports():
    """``rsplan --help``, ``--version`` and a bad command are answered by the parser alone: the
    CLI's modules load none of SciPy, MuJoCo or numba until a command runs (its ``imports``)."""
    code = ("import sys\nimport sim.cli.main\n"
            f"print('heavy:', [m for m in {('scipy', 'mujoco', 'numba', 'toppra')!r} if m in sys.modules])\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "heavy: []" in r.stdout, r.stdout + r.stderr


def test_first_line_names_the_command_and_its_task():
    from sim.cli.console import first_line

    assert first_line(["plan"]) == "  rsplan plan: the embedded paper example; loading numpy, MuJoCo ..."
    assert first_line(["run", "--out", "x", "--planner", "paper", "t.toml"]).startswith("  rsplan run: t.toml; loading")
    assert first_line(["verify", "--workers", "2"]).startswith("  rsplan verify: the suite in tasks/;")
    assert first_line(["view", "a b.rrd", "--web"]) == "  rsplan view: opening a b.rrd"
    assert first_line(["sweep", "--resume", "s.toml", "--workers", "2"]).startswith("  rsplan sweep: s.toml; loading")
    assert first_line(["--version"]) is None and first_line(["plan", "-h"]) is None and first_line(["bogus"]) is None


# --- good runs ------------------------------------------------------------------------------------

def _no_nan(s):
    raise ValueError(f"non-finite number {s} in the report")


def read_report(path):
    return json.loads(Path(path).read_text(), parse_constant=_no_nan)


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    """`rsplan plan` with no task (the embedded paper example), once for the module."""
    d = tmp_path_factory.mktemp("default")
    mp = pytest.MonkeyPatch()
    mp.chdir(d)
    try:
        import io
        from contextlib import redirect_stderr, redirect_stdout

        o, e = io.StringIO(), io.StringIO()
        argv = ["plan", "--json", str(d / "paper.plan.json")]
        with redirect_stdout(o), redirect_stderr(e):
            rc = main(argv)
    finally:
        mp.undo()
    return rc, o.getvalue(), e.getvalue(), read_report(d / "paper.plan.json"), argv


def test_default_plan_exits_0(default_run):
    rc, out, err, rep, _ = default_run
    assert rc == 0
    assert err == ""  # called from Python, not the console: no status lines
    assert "REALIZABLE" in out and "UNREALIZABLE" not in out
    assert rep["name"] == "paper-3dof" and rep["realizable"] is True
    # Which planner, which path and why, in the report and on the console; it ends with the
    # verdict, the file and what to run next.
    choice = rep["planner_choice"]
    assert choice["planner"] == "attitude" and choice["path"] == "shortest PGRS path"
    pb = rep["predicted"]["base_attitude_deg"]
    assert choice["peak_change_deg"] == pytest.approx(max(abs(pb["min"]), abs(pb["max"])))  # the start is 0 deg
    assert choice["limit_margin_deg"] == pytest.approx(min(pb["min"] + 20.0, 20.0 - pb["max"]))
    assert out.startswith("task paper-3dof: REALIZABLE (shortest PGRS path, attitude-aware planner)\n  why: ")
    assert out.splitlines()[-3:] == ["  verdict: REALIZABLE", "  report: " + str(Path(rep_source(default_run))),
                                     "  next: rsplan run  (simulates it; writes the recordings)"]


def rep_source(default_run):
    """Where default_run wrote its report (its --json)."""
    return next(Path(a) for a in default_run[4] if a.endswith(".plan.json"))


def test_default_json_path(tmp_path, capsys, monkeypatch):
    """Without --json the report goes to logs/<name>.plan.json under the working directory."""
    rc, out, err = run_plan([str(write(tmp_path, "t.toml", PAPER_TEXT.replace("[path]\nvia = [[2.1, 0.7, -12.5363]]\n", "")))],
                            capsys, monkeypatch, tmp_path)
    assert rc == 0
    rep = read_report(tmp_path / "logs" / "paper-3dof.plan.json")
    assert rep["realizable"] is True
    assert "logs/paper-3dof.plan.json" in out


def _is_num(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _pose(p):
    assert isinstance(p, list) and len(p) == 3 and all(_is_num(v) for v in p)


def _ranges(rs):
    assert isinstance(rs, list)
    for r in rs:
        assert isinstance(r, list) and len(r) == 2 and all(_is_num(v) for v in r) and -180 <= r[0] <= r[1] <= 180


def check_contract(rep, realizable: bool):
    for k in ("name", "realizable", "reason", "vm", "start", "goal", "practical_range_deg", "cells", "path",
              "predicted", "timings_s"):
        assert k in rep, k
    assert isinstance(rep["name"], str) and rep["realizable"] is realizable and isinstance(rep["reason"], str)
    assert _is_num(rep["vm"]["b0_m"]) and all(_is_num(x) for x in rep["vm"]["links_m"])
    for k in ("start", "goal"):
        _pose(rep[k]["pose"])
        _ranges(rep[k]["base_attitude_ranges_deg"])
    pr = rep["practical_range_deg"]
    assert pr is None or (len(pr) == 2 and all(_is_num(v) for v in pr) and pr[0] < pr[1])
    c = rep["cells"]
    assert isinstance(c["total"], int)
    for k in ("mrs", "grs", "pgrs"):
        assert isinstance(c[k], int) and 0 <= c[k] <= c["total"]
    assert c["grs"] <= c["pgrs"] <= c["mrs"] or pr is None
    t = rep["timings_s"]
    assert isinstance(t, dict) and t and all(_is_num(v) and v >= 0 for v in t.values())
    assert {"model", "ranges", "spaces"} <= set(t)
    choice = rep["planner_choice"]  # which planner, which path, why
    assert set(choice) >= {"planner", "path", "why", "peak_change_deg", "limit_margin_deg", "length_m"}
    assert choice["planner"] == rep["planner"] and (choice["path"] is None) is (not realizable)
    if realizable:
        path = rep["path"]
        assert len(path["waypoints"]) >= 2
        for w in path["waypoints"]:
            _pose(w)
        assert len(path["segments"]) == len(path["waypoints"]) - 1
        for s in path["segments"]:
            assert all(_is_num(s[k]) for k in ("d_linear_m", "d_angular_deg", "duration_s"))
            assert len(s["coefficients"]) == 6 and all(_is_num(a) for a in s["coefficients"])
        p = rep["predicted"]
        assert _is_num(p["base_attitude_deg"]["min"]) and _is_num(p["base_attitude_deg"]["max"])
        assert p["base_attitude_deg"]["min"] <= p["base_attitude_deg"]["max"]
        assert len(p["joints_final_deg"]) == len(rep["vm"]["links_m"])
        assert _is_num(p["min_singular_value"]) and p["min_singular_value"] > 0
        assert pr[0] <= p["base_attitude_deg"]["min"] and p["base_attitude_deg"]["max"] <= pr[1]


def test_report_contract_and_paper_values(default_run):
    rep = default_run[3]
    check_contract(rep, True)
    assert rep["vm"]["b0_m"] == pytest.approx(10 / 7, abs=1e-12)
    assert rep["vm"]["links_m"] == pytest.approx([122 / 63, 122 / 63, 125 / 63], abs=1e-12)
    assert rep["start"]["pose"] == pytest.approx([2.137383, 4.629446, 90.0], abs=1e-6)
    assert rep["goal"]["base_attitude_ranges_deg"] == [[-180.0, 180.0]]
    assert rep["practical_range_deg"] == pytest.approx([-20.0, 20.0], abs=1e-12)
    assert rep["cells"]["total"] == 512000
    assert (rep["cells"]["mrs"], rep["cells"]["grs"], rep["cells"]["pgrs"]) == (158912, 33738, 71174)
    wp = rep["path"]["waypoints"]
    assert len(wp) == 3 and wp[1] == pytest.approx([2.1, 0.7, -12.5363], abs=1e-12)
    assert wp[2] == pytest.approx([0.0, -4.0, -90.0], abs=1e-12)
    assert [round(s["d_linear_m"], 4) for s in rep["path"]["segments"]] == [3.9296, 5.1478]
    assert max(abs(rep["predicted"]["base_attitude_deg"]["min"]), abs(rep["predicted"]["base_attitude_deg"]["max"])) < 3


@pytest.mark.parametrize("case,edit,reason", [
    ("goal_outside_mrs", ("pose = [0.0, -4.0, -90.0]", "pose = [7.5, 0.0, 0.0]"), "goal outside MRS"),
    ("start_attitude_excluded", ("base_attitude_deg = [-20.0, 20.0]", "base_attitude_deg = [5.0, 20.0]"),
     "empty practical range"),
])
def test_unrealizable_exits_3(tmp_path, capsys, monkeypatch, case, edit, reason):
    text = _edit(*edit).replace("[path]\nvia = [[2.1, 0.7, -12.5363]]\n", "")
    task = write(tmp_path, f"{case}.toml", text)
    out_json = tmp_path / f"{case}.json"
    rc, out, err = run_plan([str(task), "--json", str(out_json)], capsys, monkeypatch, tmp_path)
    assert rc == 3, err
    assert err == ""
    assert "UNREALIZABLE" in out and reason in out
    rep = read_report(out_json)
    check_contract(rep, False)
    assert rep["reason"].startswith(reason)
    assert rep["path"] is None and rep["predicted"] is None
    assert rep["planner_choice"]["path"] is None and rep["planner_choice"]["why"].startswith(f"no path: {reason}")


@pytest.mark.parametrize("user_gl, loaded", [(None, False), ("glfw", True)])
def test_the_cli_loads_no_opengl_backend_unless_asked(tmp_path, user_gl, loaded):
    """No command renders with MuJoCo: `import mujoco` in the CLI skips GLFW (MUJOCO_GL=disable),
    unless the user's MUJOCO_GL asks for one, which stays."""
    import os

    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    if user_gl is not None:
        env["MUJOCO_GL"] = user_gl
    r = subprocess.run([sys.executable, "-X", "importtime", "-m", "sim", "plan", str(PAPER_TASK), "--json", str(tmp_path / "p.json")],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-500:]
    modules = {line.rsplit("|", 1)[-1].strip() for line in r.stderr.splitlines() if line.startswith("import time:")}
    assert "mujoco._functions" in modules  # MuJoCo itself is imported
    assert ("glfw" in modules) == loaded
    # nor what a planar task without [sweep] does not use: the spatial task reader, the sweep
    # reader, numpy.polynomial, OpenSSL behind hashlib
    assert not modules & {"rsplan.tasks.spatial", "rsplan.tasks.sweep", "numpy.polynomial", "_hashlib"}, modules
