"""Every input gets an answer in bounded time and memory, and no run leaves a wrong file behind.

The reproducers of the reliability review (tests/hostile.py) run as a user would run them: the
CLI in a child process, in a fresh folder, with a time and a memory limit. Then a property test
over the task file's schema: whatever a task file says, ``rsplan plan`` ends with an exit code
of 0-3, one line on stderr and no new file for exit 2, no traceback, and in bounded time.
"""
from __future__ import annotations

import math
import tomllib
from pathlib import Path

import hostile
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sim.cli.main import main


@pytest.fixture(scope="session")
def older_runs(tmp_path_factory):
    """One recorded paper run, copied into every case that needs an older run in its folder."""
    return tmp_path_factory.mktemp("older-runs")


# The review's reproducers, and a fixed sample of the generated classes (hostile.suite_subset; the
# script, python tests/hostile.py, runs every generated case).
SUITE = hostile.REVIEW_CASES + hostile.suite_subset()
HERE = [c for c in SUITE if c.signal_after is None and c.partner is None and not c.name.startswith("file_size_limit")]
CHILD = [c for c in SUITE if c not in HERE]  # signals, two commands at once and a file-size limit need processes


@pytest.mark.parametrize("case", HERE, ids=[c.name for c in HERE])
def test_hostile_input_is_answered_cleanly(case, tmp_path, monkeypatch, older_runs):
    monkeypatch.setenv("RSPLAN_HOSTILE_CACHE", str(older_runs))
    o = hostile.run_case_here(case, tmp_path / "case", timeout=120)
    assert o.clean, (o.problems, o.stderr[-600:])


@pytest.mark.parametrize("case", CHILD, ids=[c.name for c in CHILD])
def test_hostile_run_in_a_child_process(case, tmp_path, monkeypatch, older_runs):
    monkeypatch.setenv("RSPLAN_HOSTILE_CACHE", str(older_runs))
    o = hostile.run_case(case, tmp_path / "case", timeout=120)
    assert o.clean, (o.problems, o.stderr[-600:])


GENERATED_KINDS = {"key edges", "option edges", "model edges", "not what they claim", "concurrent pairs",
                   "signal moments"}


def test_the_cases_cover_every_class_of_the_review():
    assert {c.kind for c in hostile.REVIEW_CASES} == {"over budget", "traceback", "left files", "stale files", "signals",
                                                      "output", "verify", "names", "misleading", "real arms"}
    assert {c.kind for c in hostile.GENERATED} == GENERATED_KINDS
    assert {c.kind for c in hostile.suite_subset()} == GENERATED_KINDS  # the suite meets every generated class
    assert len(hostile.CASES) >= 2000 and len({c.name for c in hostile.CASES}) == len(hostile.CASES)


def test_every_key_the_parsers_take_is_generated_with_an_example():
    """The key-edge class covers every key a parser lists (a new key needs no new line, only an
    example in an example task file or hostile.FALLBACK), the laws of [sweep.perturb] and every
    option of every command."""
    from rsplan.tasks.sweep import PERTURB_KEYS

    examples = hostile.key_examples()
    assert [k for k, (_, v) in examples.items() if v is None] == []
    for kind in ("planar", "spatial"):
        base = hostile._read_task(hostile.BASES[kind][0])
        for section in hostile._parser_keys(kind, base, ""):
            assert (kind, (section,)) in examples
            for key in hostile._parser_keys(kind, base, section):
                assert (kind, (section, key)) in examples, (kind, section, key)
        assert {(kind, ("sweep", "perturb", k)) for k in PERTURB_KEYS} <= set(examples)
    names = {c.name for c in hostile.GENERATED}
    assert {"planar.timing.interval_s=nan", "spatial.grid.cells=2^62", "sweep --samples=str", "view --bind=100kB",
            "resume_series:fifo", "mjcf_mesh:dev_zero", "out:sweep:paper-3dof.sweep.json:folder",
            "sweep+sweep_seed_2@0.7s", "verify:SIGTERM_while_writing"} <= names


def test_the_judge_sees_a_traceback_extra_lines_and_stray_files(tmp_path):
    """The harness itself: a case judged on made-up outcomes (so a clean table means something)."""
    case = hostile.Case("x", "traceback", lambda d: [], exits=(2,))
    assert hostile._judge(case, tmp_path, 2, "rsplan: error: one line\n", []) == []
    assert "traceback" in hostile._judge(case, tmp_path, 2, "Traceback (most recent call last):\n", [])
    assert any("lines" in p for p in hostile._judge(case, tmp_path, 2, "a\nb\n", []))
    assert any("left files" in p for p in hostile._judge(case, tmp_path, 2, "rsplan: error: x\n", ["out/r.json"]))
    assert any("MUJOCO_LOG" in p for p in hostile._judge(case, tmp_path, 2, "e\n", ["MUJOCO_LOG.TXT"]))
    assert any("over budget" in p for p in hostile._judge(case, tmp_path, None, "", []))
    assert any("characters" in p for p in hostile._judge(case, tmp_path, 2, "rsplan: error: " + "x" * 2000, []))
    assert any("lines" in p for p in hostile._judge(case, tmp_path, 130, "rsplan: a\nrsplan: interrupted\n", []))
    said = hostile.Case("x", "key edges", lambda d: [], says="interval_s")
    assert any("does not say" in p for p in hostile._judge(said, tmp_path, 2, "rsplan: error: t: a5: no\n", []))
    pair = hostile.Case("x", "concurrent pairs", lambda d: [], exits=(0, 2), keep=("out", "out/*"))
    assert "both were refused" in hostile._judge_pair(pair, tmp_path, (2, 2), ("rsplan: error: a\n",) * 2, [], False)
    assert hostile._judge_pair(pair, tmp_path, (0, 2), ("", "rsplan: error: busy\n"), ["out", "out/r.json"], False) == []


# --- the task schema, fuzzed ---------------------------------------------------------------------

edges = st.sampled_from([0, -1, 0.0, -0.0, math.nan, math.inf, -math.inf, 1e-300, 1e300, 2e-6, 1e6, 16777216])
numbers = st.one_of(edges, st.floats(allow_nan=True, allow_infinity=True), st.integers(-10 ** 30, 10 ** 30))
scalars = st.one_of(numbers, st.booleans(), st.text(max_size=12), st.just("RK4"), st.just("paper"))
plausible = st.one_of(st.floats(0.01, 60.0), st.lists(st.floats(-8.0, 8.0), min_size=3, max_size=3),
                      st.lists(st.floats(-60.0, 60.0), min_size=2, max_size=2).map(sorted))
values = st.one_of(plausible, edges, st.recursive(scalars, lambda inner: st.lists(inner, max_size=4), max_leaves=8))

SCHEMA = {
    "start": ["joints_deg", "base_attitude_deg"], "goal": ["pose"], "limits": ["base_attitude_deg"],
    "path": ["via"], "grid": ["size", "cells", "base_step_deg"],
    "timing": ["segment_duration_s", "interval_s", "a5", "redundancy"], "constraints": ["min_singular_value"],
    "sim": ["integrator", "timestep_s", "kp", "kd", "model"], "expect": ["verdict", "reason", "failures"],
    "": ["name", "model", "planner", "objective"],
}


BASE = tomllib.loads(hostile.task_text(edits=[("cells = [80, 80, 80]", "cells = [20, 20, 16]"),
                                              ("base_step_deg = 1.0", "base_step_deg = 5.0")]))


_toml = hostile.toml_doc  # the harness's own TOML writer


@st.composite
def task_files(draw):
    """The paper task on a small grid with up to three keys set to anything (or added)."""
    data = {k: dict(v) if isinstance(v, dict) else v for k, v in BASE.items()}
    for _ in range(draw(st.integers(0, 3))):
        section = draw(st.sampled_from(sorted(SCHEMA)))
        known = draw(st.integers(0, 9)) > 0  # mostly the schema's keys, sometimes an unknown one
        key = draw(st.sampled_from(SCHEMA[section]) if known else st.text("abcxyz_", min_size=1, max_size=6))
        value = draw(values)
        if section:
            data.setdefault(section, {})[key] = value
        elif key not in BASE or not isinstance(BASE[key], dict):
            data[key] = value
    return _toml(data)


@settings(max_examples=80, deadline=30_000, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(text=task_files())
def test_any_task_file_gets_a_clean_answer(tmp_path_factory, text, capsys):
    d = tmp_path_factory.mktemp("fuzz")
    task = d / "task.toml"
    task.write_text(text, encoding="utf-8")
    out = d / "out" / "report.json"
    before = {p.name for p in d.rglob("*")}
    capsys.readouterr()
    rc = main(["plan", str(task), "--json", str(out)])
    _, err = capsys.readouterr()
    assert rc in (0, 1, 2, 3), rc
    assert "Traceback" not in err and "internal error" not in err, err
    if rc == 2:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith("rsplan: error: "), err
        assert {p.name for p in d.rglob("*")} == before
    else:
        assert out.is_file()


def test_the_fuzzed_files_are_mostly_refused_and_sometimes_planned():
    """The strategy reaches both sides: files that parse and plan, and files refused for a key."""
    from rsplan.core.errors import TaskError
    from rsplan.tasks.planar import parse_task

    ok = bad = 0

    @settings(max_examples=60, deadline=None)
    @given(text=task_files())
    def count(text):
        nonlocal ok, bad
        try:
            parse_task(text, "fuzz", Path("/"))
            ok += 1
        except TaskError:
            bad += 1

    count()
    assert ok >= 3 and bad >= 20, (ok, bad)


EDGES = [0, -1, 0.0, -0.0, math.nan, math.inf, -math.inf, 1e-300, 1e300, 2e-6, 1e6, 16777216, True, "",
         "x\u202e", [], [1.0], [math.nan, 0.0, 0.0], [[1.0, 2.0, 3.0]], {"a": 1}]


@pytest.mark.parametrize("section, key", [(s, k) for s, ks in sorted(SCHEMA.items()) for k in ks])
def test_every_key_with_every_edge_value_is_a_task_or_one_task_error(section, key):
    """Each key of the schema set to each edge value: the parser returns a Task or raises its one
    error type with one line naming the key; nothing else escapes (a division by zero, a
    recursion, an overflow would)."""
    from rsplan.core.errors import TaskError
    from rsplan.tasks.planar import Task, parse_task

    for value in EDGES:
        data = {k: dict(v) if isinstance(v, dict) else v for k, v in BASE.items()}
        (data.setdefault(section, {}) if section else data)[key] = value
        text = _toml(data) if not isinstance(value, dict) else _toml(data).replace(
            f"{key} = ", f"{key} = {{a = 1}} #", 1)
        try:
            assert isinstance(parse_task(text, "edge", Path("/")), Task)
        except TaskError as exc:
            msg = str(exc)
            assert "\n" not in msg and msg.startswith("edge: "), msg
