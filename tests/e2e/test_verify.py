"""``rsplan verify [DIR]`` runs a task suite in MuJoCo and checks each task's
expected outcome (sim.campaign.verify).

The whole suite under tasks/ is run once per module (about 20 s); its verdicts are checked
against the task files read here with tomllib, and each pass is re-judged from the measured
figures in its run report.
"""
from __future__ import annotations

import contextlib
import io
import json
import math
import tomllib

import pytest

from sim.cli.main import main
from sim.campaign.verify import check_one

from rs_helpers import ROOT

TASKS = ROOT / "tasks"
SUFFIXES = (("attitude", ""), ("paper", "_paper"), ("hold", "_hold"))  # [expect] keys per planner
OTHERS = tuple(sx for _, sx in SUFFIXES if sx)


def run_cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def expectations(folder):
    """(file name, planner) -> the [expect] entries for that planner, read from the TOML."""
    want = {}
    for path in sorted(folder.glob("*.toml")):
        exp = tomllib.loads(path.read_text(encoding="utf-8")).get("expect", {})
        for planner, suffix in SUFFIXES:
            if "verdict" + suffix in exp:
                want[(path.name, planner)] = {k[: len(k) - len(suffix)] if suffix else k: v
                                              for k, v in exp.items()
                                              if (k.endswith(suffix) if suffix else not k.endswith(OTHERS))}
    return want


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    out = tmp_path_factory.mktemp("verify")
    rc, stdout, stderr = run_cli(["verify", str(TASKS), "--out", str(out)])
    summary = json.loads((out / "verify.json").read_text())
    return rc, stdout, stderr, summary, out


def test_the_suite_verifies(suite):
    rc, stdout, stderr, summary, _ = suite
    assert rc == 0, stderr
    assert summary["ok"] is True
    assert all(r["problems"] == [] for r in summary["rows"])
    assert stderr == ""
    assert f"verify: {len(summary['rows'])} as expected, 0 differ" in stdout


def test_every_expectation_has_a_row_with_the_expected_verdict(suite):
    _, stdout, _, summary, _ = suite
    want = expectations(TASKS)
    width = max(len(p.name) for p in TASKS.glob("*.toml"))
    # The table keeps its columns whatever the names' lengths (the longest is over 28 characters).
    lines = stdout.splitlines()
    header = lines[0]
    assert header.startswith("task ") and header.rstrip().endswith(" ok  reason")
    for line in lines[1:1 + len(summary["rows"])]:
        assert line[width] == " " and line[width + 1:].split()[0] in dict(SUFFIXES), line
        ok = header.index(" ok ") + 1
        assert line[ok:ok + 4] in ("yes ", "NO  "), line
    rows = {(r["task"], r["planner"]): r for r in summary["rows"]}
    assert set(rows) == set(want)
    for key, exp in want.items():
        r = rows[key]
        assert r["expected"] == exp["verdict"]
        assert r["verdict"] == exp["verdict"], key
        if "reason" in exp:
            assert r["reason"] == exp["reason"], key
        assert f"{key[0]:{width}s} {key[1]:8s} " in stdout  # one table line per row
    # The suite holds both planners and every outcome.
    assert {r["verdict"] for r in summary["rows"]} == {"pass", "fail", "unrealizable"}
    assert {r["planner"] for r in summary["rows"]} >= {"attitude", "paper"}


def test_measured_figures_agree_with_the_verdicts(suite):
    """Re-judge each run from its report: a pass keeps the measured base attitude inside the
    task's own limits (read from its TOML); the tight-limit task's paper path measurably leaves
    its limit while the attitude-aware path stays inside."""
    _, _, _, summary, out = suite
    for r in summary["rows"]:
        data = tomllib.loads((TASKS / r["task"]).read_text(encoding="utf-8"))
        lo, hi = data["limits"]["base_attitude_deg"]
        stem = data["name"] + ("" if r["planner"] == data.get("planner", "attitude") else "." + r["planner"])
        rep = json.loads((out / f"{stem}.json").read_text())
        assert r["report"] == str(out / f"{stem}.json")
        assert rep["planner_choice"]["path"] == r["path"]
        assert rep["planner"] == r["planner"]
        assert rep["verdict"] == r["verdict"]
        m = rep["measured"]
        if r["verdict"] == "unrealizable":
            assert m is None and rep["simulated"] is False and r["measured_peak_deg"] is None
            continue
        ba = m["base_attitude_deg"]
        assert r["measured_peak_deg"] == pytest.approx(max(abs(ba["min"]), abs(ba["max"])))
        if r["verdict"] == "pass":
            tol = data["limits"].get("base_attitude_tol_deg", 0.0)  # how far the base may pass a limit
            assert lo - tol <= ba["min"] and ba["max"] <= hi + tol, r
            sim = data.get("sim", {})
            assert m["linear_momentum_max"] <= sim.get("linear_momentum_tol", 1e-6)
            assert m["angular_momentum_max"] <= sim.get("angular_momentum_tol", 1e-6)
            assert rep["failures"] == []
        else:
            assert rep["failures"]
    rows = {(r["task"], r["planner"]): r for r in summary["rows"]}
    tight_paper = json.loads((out / "tight-limit.paper.json").read_text())
    tight_att = json.loads((out / "tight-limit.json").read_text())  # the task's own planner: the plain name
    assert rows[("tight_limit.toml", "paper")]["verdict"] == "fail"
    assert tight_paper["measured"]["base_attitude_deg"]["min"] < -4.0  # measured, not only predicted
    assert any(f.startswith("measured base attitude min") for f in tight_paper["failures"])
    assert tight_att["measured"]["base_attitude_deg"]["min"] >= -4.0
    assert rows[("tight_limit.toml", "attitude")]["segments"] > 1
    # Which path served: the paper planner's is the shortest; the attitude-aware one had to reroute.
    assert rows[("tight_limit.toml", "paper")]["path"] == "shortest PGRS path"
    assert rows[("tight_limit.toml", "attitude")]["path"] == "rerouted by the attitude-aware search"
    assert tight_att["planner_choice"]["limit_margin_deg"] >= 0 > tight_paper["planner_choice"]["limit_margin_deg"]
    assert rows[("paper_3dof.toml", "attitude")]["path"] == "shortest PGRS path"
    # Under +-0.2 deg the default planner falls back on the hold planner.
    assert rows[("paper_3dof_hold.toml", "attitude")]["path"] == "joint path holding the base (hold planner)"
    assert rows[("paper_3dof_hold.toml", "hold")]["path"] == "joint path holding the base (hold planner)"
    # On the direct task both planners take the straight start-goal line.
    direct = [rows[("paper_3dof_direct.toml", p)] for p in ("attitude", "paper")]
    assert direct[0]["path_length_m"] == pytest.approx(direct[1]["path_length_m"])
    assert direct[0]["path_length_m"] == pytest.approx(math.hypot(*rep_start_goal(out, "paper-3dof-direct")))


def rep_start_goal(out, name):
    rep = json.loads((out / f"{name}.paper.json").read_text())
    s, g = rep["start"]["pose"], rep["goal"]["pose"]
    return g[0] - s[0], g[1] - s[1]


def _copy_task(src, dst_dir, **replace):
    """Copy a suite task into dst_dir with its model made absolute and [expect] lines replaced."""
    text = (TASKS / src).read_text(encoding="utf-8")
    text = text.replace('model = "../mjcf/', f'model = "{ROOT / "mjcf"}/')
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    (dst_dir / src).write_text(text, encoding="utf-8")


def test_a_wrong_expectation_fails_the_suite_and_is_named(tmp_path):
    suite_dir = tmp_path / "suite"
    suite_dir.mkdir()
    _copy_task("goal_outside_mrs.toml", suite_dir, **{'verdict = "unrealizable"\nreason': 'verdict = "pass"\nreason'})
    _copy_task("empty_practical_range.toml", suite_dir)  # right
    rc, stdout, stderr = run_cli(["verify", str(suite_dir), "--out", str(tmp_path / "out")])
    assert rc == 1
    assert "goal_outside_mrs.toml (attitude): verdict 'unrealizable', expected 'pass'" in stderr
    assert "empty_practical_range" not in stderr
    assert "verify: 3 as expected, 1 differ" in stdout
    summary = json.loads((tmp_path / "out" / "verify.json").read_text())
    assert summary["ok"] is False
    bad = [(r["task"], r["planner"]) for r in summary["rows"] if r["problems"]]
    assert bad == [("goal_outside_mrs.toml", "attitude")]


def test_a_wrong_reason_fails_the_suite(tmp_path):
    _copy_task("goal_outside_mrs.toml", tmp_path, **{'reason = "goal outside MRS"': 'reason = "start outside MRS"'})
    rc, _, stderr = run_cli(["verify", str(tmp_path), "--out", str(tmp_path / "out")])
    assert rc == 1
    assert "reason 'goal outside MRS', expected 'start outside MRS'" in stderr


def test_an_empty_folder_is_bad_input(tmp_path):
    rc, _, stderr = run_cli(["verify", str(tmp_path), "--out", str(tmp_path / "out")])
    assert rc == 2 and "no task files" in stderr


# ---------------------------------------------------------------------------------------------
# check_one

BASE_FAIL = "measured base attitude min -5.8547 deg leaves the allowed deflection [-4.0000, 20.0000] deg by 1.8547 deg"
MOMENTUM_FAIL = "linear momentum max 2.1e-06 kg m/s exceeds its tolerance 1e-06 kg m/s by 1.1e-06 kg m/s (2.1 times the tolerance)"


def report(verdict, reason="realizable", failures=()):
    return {"verdict": verdict, "reason": reason, "failures": list(failures)}


def test_check_one_expected_failure_figure_is_fine():
    exp = {"verdict_paper": "fail", "failures_paper": ["base attitude"]}
    assert check_one(report("fail", failures=[BASE_FAIL]), exp, "_paper") == []


def test_check_one_unexpected_failure_figure_is_a_problem():
    exp = {"verdict_paper": "fail", "failures_paper": ["base attitude"]}
    problems = check_one(report("fail", failures=[BASE_FAIL, MOMENTUM_FAIL]), exp, "_paper")
    assert problems == [f"unexpected failure: {MOMENTUM_FAIL}"]


def test_check_one_failures_given_as_one_string():
    """A single figure written as a string, not a list, still means that figure (iterating the
    string's characters would let any failure through)."""
    exp = {"verdict_paper": "fail", "failures_paper": "base attitude"}
    assert check_one(report("fail", failures=[BASE_FAIL]), exp, "_paper") == []
    assert check_one(report("fail", failures=[MOMENTUM_FAIL]), exp, "_paper") == [f"unexpected failure: {MOMENTUM_FAIL}"]


def test_check_one_verdict_and_reason():
    assert check_one(report("pass"), {"verdict": "pass"}, "") == []
    p = check_one(report("fail", failures=[BASE_FAIL]), {"verdict": "pass"}, "")
    assert len(p) == 1 and p[0].startswith("verdict 'fail', expected 'pass'") and BASE_FAIL in p[0]
    p = check_one(report("unrealizable", reason="goal outside MRS"),
                  {"verdict": "unrealizable", "reason": "no connected path in PGRS"}, "")
    assert p == ["reason 'goal outside MRS', expected 'no connected path in PGRS'"]


def test_check_one_reads_only_its_own_planners_keys():
    exp = {"verdict": "pass", "verdict_paper": "fail", "failures_paper": ["base attitude"],
           "reason_paper": "realizable"}
    assert check_one(report("pass"), exp, "") == []
    assert check_one(report("fail", failures=[BASE_FAIL]), exp, "_paper") == []
    # Without allowed figures any failure of an expected "fail" is accepted ...
    assert check_one(report("fail", failures=[MOMENTUM_FAIL]), {"verdict": "fail"}, "") == []
    # ... and the allowed figures are not consulted for the other planner.
    assert check_one(report("fail", failures=[MOMENTUM_FAIL]), exp, "") != []


def test_check_one_unknown_expect_key_is_a_problem():
    """A misspelt key would silently check nothing."""
    exp = {"verdict": "pass", "verdict_papr": "fail"}
    problems = check_one(report("pass"), exp, "")
    assert len(problems) == 1 and "verdict_papr" in problems[0]


@pytest.fixture(scope="module")
def spatial_suite(tmp_path_factory):
    out = tmp_path_factory.mktemp("verify_spatial")
    rc, stdout, stderr = run_cli(["verify", str(TASKS / "spatial"), "--out", str(out)])
    return rc, stderr, out


def test_the_spatial_suite_verifies(spatial_suite):
    rc, stderr, _ = spatial_suite
    assert rc == 0, stderr


def test_the_docs_tables_of_the_suites_are_fresh(suite, spatial_suite):
    """docs/*.md's suite blocks (docs/figures.py) are what these runs give: a change that moves a
    figure of the suite fails here until ``python docs/figures.py`` is run."""
    import sys

    sys.path.insert(0, str(ROOT / "docs"))
    import figures

    src = figures.Sources(suite[4], spatial_suite[2])
    names = [n for n, b in figures.BLOCKS.items() if b.source == "suite"]
    assert figures.stale(names, src) == []
