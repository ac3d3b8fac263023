"""``rsplan run``: exit codes, the JSON report's blocks, the gate failing, and bad input.

Runs the CLI in-process (sim.cli.main.main) on task files written to tmp_path.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from sim.cli.main import main
from sim.physics.measure import measure
from sim_helpers import model_variant, paper_run, perturbed_base_mass, write_task

MEASURED_KEYS = {"base_attitude_deg", "tilt_deg_max", "diff_from_predicted_deg_max", "linear_momentum_max",
                 "angular_momentum_max", "com_drift_m_max", "joint_error_deg_max", "ee_position_error_m_max",
                 "ee_attitude_error_deg_max"}
SIM_KEYS = {"integrator", "timestep_s", "steps", "wall_s", "real_time_factor"}


def _report(folder, name="paper-3dof"):
    return json.loads((folder / f"{name}.json").read_text())


def _error_lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("rsplan: error:")]


def test_paper_run_passes_with_the_default_out_dir(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--no-record"], status=True) == 0
    out, err = capsys.readouterr()
    rep = _report(tmp_path / "logs")
    # The plan report, plus the run's blocks.
    for key in ("name", "realizable", "reason", "vm", "start", "goal", "practical_range_deg", "cells", "path",
                "predicted", "timings_s"):
        assert key in rep, key
    assert rep["verdict"] == "pass" and rep["failures"] == []
    assert MEASURED_KEYS <= set(rep["measured"])
    assert set(rep["measured"]["base_attitude_deg"]) == {"min", "max"}
    assert SIM_KEYS <= set(rep["sim"])
    assert rep["sim"]["integrator"] == "RK4" and rep["sim"]["timestep_s"] == 0.001 and rep["sim"]["steps"] == 40000
    assert rep["sim"]["real_time_factor"] > 0
    m, pred = rep["measured"], rep["predicted"]["base_attitude_deg"]
    assert abs(m["base_attitude_deg"]["min"] - pred["min"]) < 1e-3
    assert abs(m["base_attitude_deg"]["max"] - pred["max"]) < 1e-3
    assert max(abs(m["base_attitude_deg"]["min"]), abs(m["base_attitude_deg"]["max"])) <= 3.0  # Fig. 45
    assert m["linear_momentum_max"] < 1e-6 and m["angular_momentum_max"] < 1e-6
    assert m["tilt_deg_max"] < 1e-6 and m["ee_position_error_m_max"] < 1e-4
    assert "verdict: PASS" in out and "real time" in out
    assert "simulating" in err and "100.0%" in err
    assert [p.name for p in (tmp_path / "logs").iterdir()] == ["paper-3dof.json"]
    # Status lines (stderr, indented): each stage as it starts, in order.
    stages = ["  planning: paper-3dof, attitude-aware planner", "  planning: reading the model ffsm_3dof.xml",
              "  planning: MRS, GRS and PGRS on 512000 cells", "  simulating:   0.0% (0.00 of 40.00 s simulated, "]
    at = [err.find(s) for s in stages]
    assert all(i >= 0 for i in at) and at == sorted(at), err
    assert all(line.startswith("  ") for line in err.splitlines()), err
    # "wall" means one thing: seconds since the simulation started, in the progress and the summary.
    last = [ln for ln in err.splitlines() if "simulating: 100.0%" in ln][-1]
    progress_wall = float(last.split("simulated, ")[1].split(" s wall")[0])
    assert 0.0 <= rep["sim"]["wall_s"] - progress_wall < 0.5, (last, rep["sim"]["wall_s"])
    assert f"40.00 s simulated in {rep['sim']['wall_s']:.2f} s wall" in out
    # The verdict, then the file; without recordings there is nothing to view.
    assert out.splitlines()[-2:] == ["  verdict: PASS", f"  report: {Path('logs') / 'paper-3dof.json'}"]


def test_limit_tighter_than_the_drift_fails_with_exit_1(tmp_path):
    """[-1, 20] deg keeps the start (0 deg) inside and the task realizable, but the path's drift of
    about -2.1 deg leaves it: reported from the prediction first, then measured by physics too."""
    task = write_task(tmp_path, limits=(-1.0, 20.0))
    assert main(["run", str(task), "--out", str(tmp_path / "out"), "--no-record"]) == 1
    rep = _report(tmp_path / "out")
    assert rep["realizable"] is True and rep["verdict"] == "fail"
    assert rep["predicted_leaves_limits"] is True
    assert "predicted base attitude min" in rep["failures"][0]
    assert "allowed deflection [-1.0000, 20.0000] deg" in rep["failures"][0]
    # The simulation still ran, and physics shows the same violation.
    assert rep["simulated"] is True and rep["measured"]["base_attitude_deg"]["min"] < -1.0
    assert any(f.startswith("measured base attitude min") for f in rep["failures"][1:])


def test_perturbed_model_shows_a_prediction_error_that_fails_the_gate(tmp_path):
    """The plan assumes a 600 kg base; the executed MJCF has 300 kg. Under a lower limit the
    prediction keeps (-2.1157 deg) but the physics does not (about -2.138 deg), the report
    exposes the difference and the gate fails (exit 1)."""
    model = perturbed_base_mass(tmp_path, 300.0)
    task = write_task(tmp_path, limits=(-2.125, 20.0), sim={"model": model})
    assert main(["run", str(task), "--out", str(tmp_path / "out"), "--no-record"]) == 1
    rep = _report(tmp_path / "out")
    assert rep["simulated"] is True and rep["sim"]["model"] == str(model)
    diff = rep["measured"]["diff_from_predicted_deg_max"]
    paper_diff = math.degrees(measure(paper_run()).diff_from_predicted_max)
    assert diff > 1e-2 and diff > 1e4 * paper_diff
    assert rep["predicted"]["base_attitude_deg"]["min"] > -2.125 > rep["measured"]["base_attitude_deg"]["min"]
    assert any(f.startswith("measured base attitude min") for f in rep["failures"])
    assert any(f.startswith("end-effector position error max") for f in rep["failures"])
    # Physics still conserves momentum: the model differs, the base is still free.
    assert rep["measured"]["angular_momentum_max"] < 1e-6


def test_unrealizable_task_exits_3(tmp_path):
    task = write_task(tmp_path, goal=(7.5, 7.5, 0.0), planner=None)
    assert main(["run", str(task), "--out", str(tmp_path / "out"), "--no-record"]) == 3
    rep = _report(tmp_path / "out")
    assert rep["verdict"] == "unrealizable" and rep["realizable"] is False and rep["measured"] is None


def test_another_planner_writes_its_own_files(tmp_path, capsys):
    """--planner paper: DIR/<name>.paper.*, beside (not over) the default planner's DIR/<name>.*."""
    task = write_task(tmp_path, goal=(7.5, 7.5, 0.0), planner=None)
    out_dir = tmp_path / "out"
    (out_dir).mkdir()
    (out_dir / "paper-3dof.json").write_text("{}")  # the default planner's run, left alone
    assert main(["run", str(task), "--out", str(out_dir), "--no-record", "--planner", "paper"]) == 3
    out = capsys.readouterr().out
    assert sorted(p.name for p in out_dir.iterdir()) == ["paper-3dof.json", "paper-3dof.paper.json"]
    assert (out_dir / "paper-3dof.json").read_text() == "{}"
    rep = _report(out_dir, "paper-3dof.paper")
    assert rep["name"] == "paper-3dof" and rep["planner"] == "paper"
    assert rep["planner_choice"]["planner"] == "paper" and rep["planner_choice"]["path"] is None
    assert "task paper-3dof: UNREALIZABLE (goal outside MRS" in out
    assert out.splitlines()[-1] == f"  report: {out_dir / 'paper-3dof.paper.json'}"


@pytest.mark.parametrize("sim, text", [
    ({"integrator": "Verlet"}, "sim.integrator"),
    ({"timestep_s": 0.0}, "sim.timestep_s"),
    ({"timestep_s": -0.001}, "sim.timestep_s"),
    ({"kp": 1e9}, "sim.kp"),  # kp timestep_s^2 = 1000: refused before the simulation diverges
    ({"timestep_s": 2.0}, "sim.timestep_s"),  # longer than the trajectory's sample interval
    ("damped_arm", "diverged at t = 0.0"),  # what the task file cannot see: the executed model's damping
    ("renamed", "do not match the plan's"),
    ("limited_base", "has a range"),
])
def test_bad_input_exits_2_with_one_line_and_no_report(tmp_path, capsys, sim, text):
    if sim == "renamed":
        sim = {"model": model_variant(tmp_path, "renamed.xml", 'name="joint2"', 'name="elbow"')}
    elif sim == "damped_arm":
        sim = {"model": model_variant(tmp_path, "damped.xml", '<joint damping="0"', '<joint damping="1e9"')}
    elif sim == "limited_base":
        planar = ('<joint name="bx" type="slide" axis="1 0 0" limited="true" range="-0.1 0.1"/>'
                  '<joint name="by" type="slide" axis="0 1 0"/><joint name="bz" type="hinge" axis="0 0 1"/>')
        path = model_variant(tmp_path, "limited_base.xml", '<freejoint name="base_free"/>', planar)
        xml = path.read_text(encoding="utf-8")
        i = xml.index("<keyframe>")
        path.write_text(xml[:i] + xml[xml.index("</keyframe>") + len("</keyframe>"):], encoding="utf-8")
        sim = {"model": path}
    task = write_task(tmp_path, sim=sim)
    out_dir = tmp_path / "out"
    assert main(["run", str(task), "--out", str(out_dir), "--no-record"]) == 2
    err = capsys.readouterr().err
    lines = _error_lines(err)
    assert len(lines) == 1 and text in lines[0]
    assert "Traceback" not in err
    assert not out_dir.exists() or list(out_dir.iterdir()) == []


def test_recordings_are_written_before_the_report(tmp_path, capsys):
    assert main(["run", "--out", str(tmp_path)], status=True) == 0
    out, err = capsys.readouterr()
    rep = _report(tmp_path)
    # The recordings say what they do; the run ends with the files and the command to view them.
    assert "  recordings: writing paper-3dof.mcap" in err
    assert out.splitlines()[-4:] == [f"  report: {tmp_path / 'paper-3dof.json'}", f"  rrd: {rep['logs']['rrd']}",
                                     f"  mcap: {rep['logs']['mcap']}", f"  view: rsplan view {rep['logs']['rrd']}"]
    assert set(rep["logs"]) >= {"mcap", "rrd"}
    for path in rep["logs"].values():
        assert Path(path).is_file() and Path(path).parent == tmp_path
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["paper-3dof.json", "paper-3dof.mcap", "paper-3dof.rrd"]


def test_a_final_name_taken_by_a_folder_is_refused_before_any_work(tmp_path, capsys):
    """The MCAP's final name is taken by a folder: the run says so before planning (one line,
    exit 2) and writes nothing."""
    out_dir = tmp_path / "out"
    (out_dir / "paper-3dof.mcap").mkdir(parents=True)
    assert main(["run", "--out", str(out_dir)]) == 2
    out, err = capsys.readouterr()
    assert "Traceback" not in err and len(_error_lines(err)) == 1 and "is not a file" in err
    assert out == ""  # nothing planned
    assert sorted(p.name for p in out_dir.iterdir()) == ["paper-3dof.mcap"]
