"""Hostile inputs for the CLI, and a harness that runs them as a user would: ``rsplan`` in a fresh
folder, as a child process with a time and a memory limit.

    python tests/hostile.py [--repo DIR] [--timeout S] [--only NAME,...] [--kinds CLASS,...] [--json PATH]

prints one line per case and, per class of input, how many were tried, clean and dirty, and how
many of the dirty ones showed a traceback, left files they should not, or ran over budget
(killed for time or memory). ``--repo`` runs another checkout's code (the same cases against an
older tree, for a before/after table); ``--json`` writes the table and every case's outcome.

The cases: REVIEW_CASES, each a reproducer from the reliability review (sections 1-9), and
GENERATED, classes built from the code itself so that a new key, option or file is covered
without a new line (sections 10-15): every task key at its edges, every command-line option at
its edges, every model number at its edges, every file a command reads in every form that is
not what its name says, every pair of writing commands into one folder, and SIGINT and SIGTERM
at each stage of each writing command. tests/e2e/test_reliability.py runs the reproducers and a
fixed sample of the generated classes (:func:`suite_subset`).

A case is clean when its exit code is one it may have, exit 2 (or 130, 143) comes with exactly
one line on stderr that is not a wall of text and names what it should (the key, the option),
nothing on stderr is a traceback, and the folder holds afterwards exactly what it should
(nothing new after exit 2; no temporaries, no MUJOCO_LOG.TXT, no older run damaged, every set
of files whole and of one command).
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import os
import re
import resource
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER_TASK = (ROOT / "tasks" / "paper_3dof.toml").read_text(encoding="utf-8").split("[expect]")[0]
PAPER_MJCF = ROOT / "mjcf" / "ffsm_3dof.xml"
MEMORY_LIMIT = 4 << 30  # bytes of address space for one case


def task_text(*, model: Path = PAPER_MJCF, name: str | None = None, extra: str = "", edits=()) -> str:
    """The paper task with an absolute model path, optional edits (old, new) and extra TOML."""
    text = re.sub(r"^model = .*$", lambda m: f'model = "{model.as_posix()}"', PAPER_TASK, flags=re.MULTILINE)
    if name is not None:
        text = re.sub(r"^name = .*$", lambda m: "name = " + _toml_string(name), text, flags=re.MULTILINE)
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    return text + extra


def _toml_string(s: str) -> str:
    """A TOML basic string of ``s``: what is not printable escaped, lone surrogates (which no file
    can hold in UTF-8) dropped."""
    out = "".join(c if c.isprintable() and c not in '"\\' else f"\\u{ord(c):04X}"
                  for c in s if ord(c) < 0xD800 or ord(c) > 0xDFFF)
    return f'"{out}"'


@dataclasses.dataclass
class Case:
    """One hostile input.

    Attributes:
      name, kind: what it is and its class (the table's row).
      setup: makes the inputs in the case's folder and returns the command's arguments.
      exits: the exit codes it may end with.
      keep: what the folder may hold afterwards besides what setup made (globs), when the exit
        code is not 2; after exit 2 nothing new may appear.
      check: an extra check on the folder afterwards (returns a problem or None).
      signal_after: (signal, when[, delay s]) to send the child a signal: ``when`` seconds after
        its start, a glob to wait for in the folder, or ``"stderr:TEXT"``, a status line to wait for.
      says: a word the one line of exit 2 must hold (the key it names).
      partner: makes a second command's arguments, started ``partner_delay`` s after the first,
        into the same folder (two writers at once).
      timeout: seconds the case may run, instead of the harness's.
    """

    name: str
    kind: str
    setup: Callable[[Path], list[str]]
    exits: tuple[int, ...] = (2,)
    keep: tuple[str, ...] = ()
    check: Callable[[Path], str | None] | None = None
    signal_after: tuple | None = None
    slow: bool = False  # runs a MuJoCo simulation or more
    says: str | None = None
    partner: Callable[[Path], list[str]] | None = None
    partner_delay: float = 0.0
    timeout: float | None = None


def _write(folder: Path, name: str, text: str) -> Path:
    p = folder / name
    p.write_text(text, encoding="utf-8")
    return p


def _plan(task: Path, folder: Path) -> list[str]:
    return ["plan", str(task), "--json", str(folder / "out" / "report.json")]


def _run(task: Path, folder: Path, *more) -> list[str]:
    return ["run", str(task), "--out", str(folder / "out"), *more]


def _plan_case(name, kind, text_fn, exits=(2,)):
    return Case(name, kind, lambda d: _plan(_write(d, "task.toml", text_fn(d)), d), exits)


# --- 1. inputs inside the documented bounds that blow up time or memory --------------------------

def _links(d: Path, n: int) -> Path:
    body, close = "", ""
    for k in range(1, n + 1):
        body += (f'<body name="link{k}" pos="{1.5 if k == 1 else 0.05} 0 0"><joint name="joint{k}" type="hinge" '
                 f'axis="0 0 1"/><inertial pos="0.025 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>')
        close += "</body>"
    xml = (f'<mujoco><option gravity="0 0 0"/><worldbody><body name="base"><freejoint/>'
           f'<inertial pos="0 0 0" mass="100" diaginertia="10 10 10"/>{body}'
           f'<site name="end_effector" pos="0.05 0 0"/>{close}</body></worldbody></mujoco>')
    return _write(d, "links.xml", xml)


BUDGET = [
    _plan_case("interval_2e-6", "over budget", lambda d: task_text(
        edits=[("interval_s = 0.05", "interval_s = 2e-6")])),
    _plan_case("segment_1e6_s", "over budget", lambda d: task_text(
        edits=[("segment_duration_s = 20.0", "segment_duration_s = 1e6"), ("interval_s = 0.05", "interval_s = 0.1")])),
    _plan_case("cells_16777216x1x1", "over budget", lambda d: task_text(
        edits=[("cells = [80, 80, 80]", "cells = [16777216, 1, 1]")])),
    _plan_case("base_step_1e-9", "over budget", lambda d: task_text(
        edits=[("base_step_deg = 1.0", "base_step_deg = 1e-9")])),
    Case("timestep_1e-6", "over budget", lambda d: _run(_write(d, "task.toml", task_text(
        extra="\n[sim]\ntimestep_s = 1e-6\n")), d, "--no-record")),
    Case("timestep_1e-9", "over budget", lambda d: _run(_write(d, "task.toml", task_text(
        extra="\n[sim]\ntimestep_s = 1e-9\n")), d, "--no-record")),
    Case("via_1000_times", "over budget", lambda d: _run(_write(d, "task.toml", task_text(
        edits=[("via = [[2.1, 0.7, -12.5363]]", "via = [" + ", ".join(["[2.1, 0.7, -12.5363]"] * 1000) + "]")])),
        d, "--no-record"), exits=(0,), keep=("out", "out/*.json"), slow=True),
    Case("links_100", "over budget", lambda d: _plan(_write(d, "task.toml", task_text(
        model=_links(d, 100), edits=[("joints_deg = [30.0, 90.0, -30.0]", "joints_deg = [" + ", ".join(["1.0"] * 100) + "]")])),
        d)),
]


# --- 2. tracebacks instead of one line ------------------------------------------------------------

def _symlink_loop(d: Path) -> Path:
    (d / "loop_a.xml").symlink_to(d / "loop_b.xml")
    (d / "loop_b.xml").symlink_to(d / "loop_a.xml")
    return d / "loop_a.xml"


TRACEBACK = [
    _plan_case("pose_nested_3000", "traceback", lambda d: task_text(
        edits=[("pose = [0.0, -4.0, -90.0]", "pose = " + "[" * 3000 + "0.0" + "]" * 3000)])),
    _plan_case("inline_tables_3000", "traceback", lambda d: task_text(
        extra="\n[expect]\nx = " + "{a = " * 3000 + "1" + "}" * 3000 + "\n")),
    _plan_case("nul_in_model", "traceback", lambda d: task_text().replace(
        f'model = "{PAPER_MJCF.as_posix()}"', f'model = "{PAPER_MJCF.as_posix()}\\u0000x"')),
    _plan_case("nul_in_name", "traceback", lambda d: task_text(name="paper\x00x")),
    _plan_case("model_symlink_loop", "traceback", lambda d: task_text(model=_symlink_loop(d))),
    _plan_case("a5_1e308", "traceback", lambda d: task_text(edits=[("a5 = 0.0", "a5 = 1e308")])),
    _plan_case("mjcf_nan_position", "traceback", lambda d: task_text(model=_write(d, "nan.xml", PAPER_MJCF.read_text(
        encoding="utf-8").replace('<body name="link2" pos="2.0163934426229506 0 0">', '<body name="link2" pos="nan 0 0">')))),
]


# --- 3. a failed run leaves files it should not; 4. stale files beside a new report ---------------

def _cached(name: str, make, *inputs) -> Path:
    """A folder made once (``make(folder)``) for the ``inputs`` it is made of (texts, files), and
    copied into the cases that need it: a changed model or task makes a new one."""
    import hashlib
    import shutil

    h = hashlib.sha256()
    for x in inputs:
        h.update(x.read_bytes() if isinstance(x, Path) else str(x).encode())
    cache = Path(os.environ.get("RSPLAN_HOSTILE_CACHE", "/tmp/rsplan-hostile-cache")) / f"{name}-{h.hexdigest()[:12]}"
    if not cache.exists():
        tmp = cache.with_name(f"{cache.name}.{os.getpid()}.making")
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        make(tmp)
        try:
            os.replace(tmp, cache)
        except OSError:  # made meanwhile by another process
            shutil.rmtree(tmp, ignore_errors=True)
    return cache


def _older_cache() -> Path:
    """A complete recorded run of the paper task (its report, .mcap and .rrd)."""
    def make(tmp: Path):
        task = _write(tmp, "task.toml", task_text())
        subprocess.run(_cli() + ["run", str(task), "--out", str(tmp / "run")], cwd=tmp, check=True,
                       capture_output=True, env=_env(ROOT))

    return _cached("older-run", make, task_text(), PAPER_MJCF) / "run"


def _older_run(d: Path) -> Path:
    """A complete recorded run of the paper task in d/out (made once, copied), and its task."""
    import shutil

    task = _write(d, "task.toml", task_text())
    shutil.copytree(_older_cache(), d / "out")
    (d / ".older").mkdir()
    for p in (d / "out").iterdir():  # fingerprints of the older run, to compare afterwards
        (d / ".older" / p.name).write_bytes(p.read_bytes())
    return task


def _older_intact(d: Path, names=("paper-3dof.json", "paper-3dof.mcap", "paper-3dof.rrd")) -> str | None:
    for n in names:
        a, b = d / "out" / n, d / ".older" / n
        if not a.is_file() or a.read_bytes() != b.read_bytes():
            return f"the older run's {n} was changed or removed"
    return None


def _report_names_its_files(d: Path) -> str | None:
    import json

    rep = json.loads((d / "out" / "paper-3dof.json").read_text())
    logs = rep.get("logs")
    if logs is None:
        return "the report has no logs key"
    beside = {p.suffix[1:] for p in (d / "out").iterdir() if p.suffix in (".mcap", ".rrd")}
    if beside != set(logs):
        return f"recordings beside the report {sorted(beside)} but it names {sorted(logs)}"
    return None


def _block_json(d: Path) -> list[str]:
    task = _write(d, "task.toml", task_text())
    (d / "out" / "paper-3dof.json").mkdir(parents=True)
    return _run(task, d)


def _block_mcap_over_older(d: Path) -> list[str]:
    task = _older_run(d)
    (d / "out" / "paper-3dof.mcap").unlink()
    (d / "out" / "paper-3dof.mcap").mkdir()
    (d / ".older" / "paper-3dof.mcap").unlink()
    return _run(task, d)


def _other_task_same_name(d: Path) -> list[str]:
    _older_run(d)
    other = _write(d, "other.toml", task_text(edits=[("pose = [0.0, -4.0, -90.0]", "pose = [0.0, -40.0, -90.0]")]))
    return _run(other, d)


FILES = [
    Case("json_name_is_a_folder", "left files", _block_json, slow=False),
    Case("mcap_name_blocked_older_run", "left files", _block_mcap_over_older,
         check=lambda d: _older_intact(d, ("paper-3dof.json", "paper-3dof.rrd")), slow=True),
    Case("file_size_limit_older_run", "left files", lambda d: _run(_older_run(d), d),
         check=_older_intact, slow=True),  # run under RLIMIT_FSIZE: the recording cannot be written
    Case("no_record_after_recorded", "stale files", lambda d: _run(_older_run(d), d, "--no-record"),
         exits=(0,), keep=("out/*",), check=_report_names_its_files, slow=True),
    Case("unrealizable_after_recorded", "stale files", lambda d: _run(
        _older_run(d) and _write(d, "task.toml", task_text(edits=[("pose = [0.0, -4.0, -90.0]", "pose = [0.0, -40.0, -90.0]")])), d),
         exits=(3,), keep=("out/*",), check=_report_names_its_files, slow=True),
    Case("other_task_same_name", "stale files", _other_task_same_name, exits=(3,), keep=("out/*",),
         check=_report_names_its_files, slow=True),
]


# --- 5. signals ---------------------------------------------------------------------------------

def _no_temporaries(d: Path) -> str | None:
    left = [p.name for p in (d / "out").glob(".*")] if (d / "out").exists() else []
    return f"temporaries left: {left}" if left else None


SIGNALS = [
    Case("sigterm_during_recording", "signals", lambda d: _run(_write(d, "task.toml", task_text()), d),
         exits=(143,), keep=("out",), check=_no_temporaries, signal_after=(signal.SIGTERM, "out/.*.tmp"), slow=True),
    Case("sigint_at_startup", "signals", lambda d: _run(_write(d, "task.toml", task_text()), d),
         exits=(130,), keep=("out",), check=_no_temporaries, signal_after=(signal.SIGINT, 0.5)),
    Case("sigint_while_planning", "signals", lambda d: _run(_write(d, "task.toml", task_text()), d),
         exits=(130,), keep=("out",), check=_no_temporaries, signal_after=(signal.SIGINT, 1.0)),
]


# --- 6. output problems found only after planning and simulating ---------------------------------

def _out_is_file(d: Path) -> list[str]:
    (d / "out").write_text("a file")
    return _run(_write(d, "task.toml", task_text()), d)


OUTPUT = [
    Case("out_is_a_file", "output", _out_is_file),
    Case("out_dev_null", "output", lambda d: ["run", str(_write(d, "task.toml", task_text())), "--out", "/dev/null"]),
    Case("out_read_only_mount", "output", lambda d: ["run", str(_write(d, "task.toml", task_text())), "--out",
                                                     "/proc/rsplan-out"]),
    Case("out_path_too_long", "output", lambda d: ["run", str(_write(d, "task.toml", task_text())), "--out",
                                                   str(d / ("x" * 300) / "y")]),
    _plan_case("name_245_characters", "output", lambda d: task_text(name="n" * 245)),
]


# --- 7. verify ----------------------------------------------------------------------------------

SMALL = {"edits": [("cells = [80, 80, 80]", "cells = [40, 40, 40]"),
                   ("via = [[2.1, 0.7, -12.5363]]", "via = []")]}


def _suite(d: Path, files: dict[str, str]) -> list[str]:
    (d / "suite").mkdir()
    for n, t in files.items():
        _write(d / "suite", n, t)
    return ["verify", str(d / "suite"), "--out", str(d / "out")]


def _rows_for_every_task(d: Path, n: int) -> str | None:
    import json

    p = d / "out" / "verify.json"
    if not p.is_file():
        return "no verify.json"
    rows = json.loads(p.read_text())["rows"]
    return None if len(rows) >= n else f"{len(rows)} rows for {n} tasks"


GOOD = task_text(**SMALL, name="good", extra='\n[expect]\nverdict = "pass"\n')
VERIFY = [
    Case("verify_bad_task_in_suite", "verify", lambda d: _suite(d, {"a_bad.toml": "name = ", "b_good.toml": GOOD}),
         exits=(1,), keep=("suite", "suite/*", "out", "out/*"), check=lambda d: _rows_for_every_task(d, 2), slow=True),
    Case("verify_task_without_expect", "verify", lambda d: _suite(d, {"a.toml": task_text(**SMALL, name="a")}),
         exits=(1,), keep=("suite", "suite/*", "out", "out/*"), slow=True),
    Case("verify_duplicate_names", "verify", lambda d: _suite(d, {"a.toml": GOOD, "b.toml": GOOD}),
         keep=("suite", "suite/*")),
]


# --- 8. names with control characters; 9. misleading answers -------------------------------------

def _fifo(d: Path) -> list[str]:
    os.mkfifo(d / "task.toml")
    return _plan(d / "task.toml", d)


def _loop_task(d: Path) -> list[str]:
    (d / "a.toml").symlink_to(d / "b.toml")
    (d / "b.toml").symlink_to(d / "a.toml")
    return _plan(d / "a.toml", d)


def _bom(d: Path) -> list[str]:
    p = d / "task.toml"
    p.write_bytes(b"\xef\xbb\xbf" + task_text(**SMALL).encode("utf-8"))
    return _plan(p, d)


def _gravity(d: Path) -> str:
    return task_text(model=_write(d, "gravity.xml", PAPER_MJCF.read_text(encoding="utf-8").replace(
        'gravity="0 0 0"', 'gravity="0 0 -9.81"')))


NAMES = [
    _plan_case("name_newline", "names", lambda d: task_text(name="a\nb")),
    _plan_case("name_escape_sequence", "names", lambda d: task_text(name="\x1b[2Jx")),
    _plan_case("name_right_to_left_override", "names", lambda d: task_text(name="abc\u202etxt.json")),
]
MISLEADING = [
    Case("task_is_a_folder", "misleading", lambda d: (d / "t.toml").mkdir() or _plan(d / "t.toml", d),
         check=lambda d: None),
    Case("task_is_a_fifo", "misleading", _fifo),
    Case("task_symlink_loop", "misleading", _loop_task),
    Case("task_with_bom", "misleading", _bom, exits=(0,), keep=("out", "out/*")),
    Case("plan_json_empty", "misleading", lambda d: ["plan", str(_write(d, "task.toml", task_text())), "--json", ""]),
    _plan_case("plan_gravity_model", "misleading", _gravity),
    Case("goal_beyond_reach_outside_grid", "misleading", lambda d: _plan(_write(d, "task.toml", task_text(
        edits=[("pose = [0.0, -4.0, -90.0]", "pose = [40.0, 0.0, -90.0]")])), d), exits=(3,), keep=("out", "out/*")),
]

LIGHT_URDF = PAPER_MJCF.parent / "light_4dof.urdf"


def _light(d: Path, robot: str = 'end_effector = "link4"\nend_effector_offset_m = [0.5, 0.0, 0.0]', timing: str = "",
           model: Path = LIGHT_URDF) -> str:
    """A light-base URDF task (the bad inputs edit one part of it)."""
    return (f'name = "light"\nmodel = "{model.as_posix()}"\n[robot]\n{robot}\n[start]\n'
            'joints_deg = [30.0, 60.0, -30.0, -30.0]\nbase_attitude_deg = 0.0\n[goal]\npose = [1.1, 1.45, 45.0]\n'
            '[limits]\nbase_attitude_deg = [-30.0, 30.0]\n[grid]\nsize = [5.0, 5.0, 360.0]\ncells = [32, 32, 32]\n'
            f'base_step_deg = 2.0\n[timing]\n{timing}\n')


def _bad_urdf(d: Path) -> str:
    return _light(d, model=_write(d, "broken.urdf", '<robot name="x"><link name="a"><inertial><mass value="1"/>'
                                                    '</inertial></link><joint name="j" type="revolute"><parent '
                                                    'link="a"/><child link="nowhere"/></joint></robot>'))


REAL_ARMS = [
    _plan_case("urdf_mujoco_cannot_read", "real arms", _bad_urdf),
    _plan_case("robot_base_body_missing", "real arms", lambda d: _light(d, robot='base_body = "chassis"')),
    _plan_case("robot_end_effector_missing", "real arms", lambda d: _light(d, robot='end_effector = "hand"')),
    _plan_case("robot_offset_two_values", "real arms", lambda d: _light(
        d, robot='end_effector = "link4"\nend_effector_offset_m = [0.5, 0.0]')),
    _plan_case("timing_law_unknown", "real arms", lambda d: _light(d, timing='law = "fastest"')),
    _plan_case("joint_speed_zero", "real arms", lambda d: _light(d, timing='law = "limits"\njoint_speed_deg_s = 0.0')),
    _plan_case("joint_speed_negative_in_list", "real arms", lambda d: _light(
        d, timing='law = "limits"\njoint_speed_deg_s = [10.0, -1.0, 10.0, 10.0]')),
    _plan_case("joint_speed_wrong_length", "real arms", lambda d: _light(
        d, timing='law = "limits"\njoint_speed_deg_s = [10.0, 10.0]')),
    _plan_case("limits_law_without_limits", "real arms", lambda d: task_text(extra="").replace(
        "a5 = 0.0", 'a5 = 0.0\nlaw = "limits"')),
]

# --- 10. every key at its edges (generated) --------------------------------------------------------
#
# Every key a task file takes, read from the example task files (tasks/, each key's value there is
# its example) and from the parsers themselves (the keys they list when they refuse an unknown one,
# with FALLBACK examples for those no example file has), set to each value at its edges. A key
# that a new example or a new parser key brings is covered without a line here.

HUGE_TEXT = "x" * 100_000
# Preferred bases, cheapest first: a key is edited in the first of these that has it, else in the
# first example file that has it, else added to its kind's first base.
BASES = {"planar": ["tasks/paper_3dof.toml", "tasks/light_4dof_reach.toml", "tasks/sweeps/paper_3dof_sweep.toml"],
         "spatial": ["tasks/spatial/spatial_6dof_reach.toml", "tasks/sweeps/spatial_7dof_sweep.toml",
                     "tasks/arms/panda_bus60_reach30_free_5deg.toml"]}
FALLBACK = {  # examples of the keys that no example task file has (docs/tasks.md)
    ("objective",): "length", ("planner",): "attitude", ("robot", "base_body"): "base",
    ("robot", "end_effector"): "end_effector", ("robot", "end_effector_offset_m"): [0.0, 0.0, 0.0],
    ("robot", "locked_joints"): {"wrist2": 0.0}, ("start", "base_attitude_quat"): [1.0, 0.0, 0.0, 0.0],
    ("goal", "base_attitude_quat"): [1.0, 0.0, 0.0, 0.0], ("goal", "base_attitude_rpy_deg"): [0.0, 0.0, 1.0],
    ("goal", "base_attitude_tol_deg"): 0.01, ("limits", "base_attitude_tol_deg"): 0.1,
    ("limits", "roll_deg"): [-1.0, 1.0], ("limits", "pitch_deg"): [-1.0, 1.0], ("limits", "yaw_deg"): [-1.0, 1.0],
    ("constraints", "min_singular_value"): 0.01,
    ("timing", "a5"): 0.0, ("timing", "avoid_joint_limits"): True, ("timing", "law"): "limits",
    ("timing", "joint_speed_deg_s"): 30.0, ("timing", "joint_accel_deg_s2"): 60.0, ("timing", "redundancy"): "auto",
    ("sim", "integrator"): "RK4", ("sim", "timestep_s"): 0.001, ("sim", "kp"): 100.0, ("sim", "kd"): 20.0,
    ("sim", "linear_momentum_tol"): 1e-6, ("sim", "angular_momentum_tol"): 1e-6, ("sim", "ee_position_tol_m"): 1e-3,
    ("sim", "ee_attitude_tol_deg"): 0.05, ("sim", "rotation_tol_deg"): 1e-3,
    ("sim", "start_base_attitude_offset_deg"): 0.01, ("sim", "perturb"): {"mass_rel.link1": 0.03, "payload_kg": 0.1},
    ("expect", "verdict"): "pass", ("expect", "reason"): "realizable", ("expect", "failures"): ["base attitude"],
    ("sweep", "perturb", "mass_kg"): [{"body": "link1", "uniform": [-0.01, 0.01]}],
    ("sweep", "perturb", "inertia_kgm2"): [{"body": "link1", "uniform": [-1e-4, 1e-4]}],
    ("sweep", "perturb", "inertia_rel"): [{"body": "link1", "uniform": [-0.01, 0.01]}],
    ("sweep", "perturb", "centroid_m"): {"body": "link2", "normal_sd": 0.001},
    ("sweep", "perturb", "start_base_attitude_offset_deg"): {"fixed": 0.01},
    ("sweep", "perturb", "start_joints_offset_deg", "mean"): 0.0,
    ("collision",): {"margin_m": 0.01}, ("collision", "margin_m"): 0.01, ("collision", "enabled"): True,
    ("collision", "exclude"): [["link1_geom", "link3_geom"]], ("collision", "pairs"): [["link3", "base"]],
}
SPATIAL_FALLBACK = {("robot", "locked_joints"): {"j6": 0.0}, ("sim", "perturb"): {"mass_rel.forearm": 0.03},
                    ("collision", "exclude"): [["shoulder", "hand"]], ("collision", "pairs"): [["hand", "base"]],
                    ("sweep", "perturb", "mass_kg"): [{"body": "forearm", "uniform": [-0.01, 0.01]}],
                    ("sweep", "perturb", "inertia_kgm2"): [{"body": "forearm", "uniform": [-1e-4, 1e-4]}]}
PATH_KEYS = {("model",), ("sim", "model"), ("sim", "controller_model")}  # paths: made absolute in the bases


def _read_task(rel: str) -> dict:
    """An example task file, its paths absolute (so that its copy runs anywhere)."""
    import tomllib

    path = ROOT / rel
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    for p in PATH_KEYS:
        t = data
        for k in p[:-1]:
            t = t.get(k, {})
        if isinstance(t.get(p[-1]), str):
            t[p[-1]] = str((path.parent / t[p[-1]]).resolve())
    return data


def _kind(data: dict) -> str:
    goal = data.get("goal")
    return "spatial" if isinstance(goal, dict) and "position_m" in goal else "planar"


def _nodes(data, path=()):
    """(path, value) of every key below ``data``: tables and values; a list of tables is entered at
    its first table (index 0)."""
    for k, v in data.items():
        p = path + (k,)
        yield p, v
        if isinstance(v, dict):
            yield from _nodes(v, p)
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            yield from _nodes(v[0], p + (0,))


def _get(data, path):
    for k in path:
        data = data[k]
    return data


def _with(data: dict, path: tuple, value) -> dict:
    """A deep copy of ``data`` with ``path`` set to ``value`` (the tables on the way made)."""
    import copy

    out = copy.deepcopy(data)
    t = out
    for k in path[:-1]:
        if isinstance(t, dict) and not isinstance(t.get(k), (dict, list)):
            t[k] = {}
        t = t[k]
    t[path[-1]] = value
    return out


def _toml_key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _toml_string(k)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"


def toml_doc(data: dict) -> str:
    """A TOML document of ``data``: its values, then one [table] per table (deeper ones inline)."""
    lines = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines += ["", f"[{_toml_key(k)}]"] + [f"{_toml_key(kk)} = {_toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


def _parser_keys(kind: str, base: dict, section: str) -> list[str]:
    """The keys ``section`` of a task of ``kind`` takes, as its parser lists them when it refuses
    an unknown one (no list: none known)."""
    from rsplan.core.errors import TaskError
    from rsplan.tasks.planar import parse_task
    from rsplan.tasks.spatial import parse_spatial_task

    data = _with(base, (section, "zz_not_a_key") if section else ("zz_not_a_key",), 1)
    try:
        (parse_task if kind == "planar" else parse_spatial_task)(toml_doc(data), "keys", ROOT)
    except TaskError as exc:
        m = re.search(r"unknown key \(expected one of: (.*)\)", str(exc))
        return m.group(1).split(", ") if m else []
    return []


def _base_for(kind: str, path: tuple) -> str:
    """The first base of ``kind`` that has the table ``path`` is in (else the first base); a sweep
    base only for the [sweep] keys."""
    for rel in BASES[kind]:
        if ("sweep" in rel) != (path[0] == "sweep"):
            continue
        try:
            if isinstance(_get(_read_task(rel), path[:-1]), dict):
                return rel
        except (KeyError, IndexError, TypeError):
            pass
    return BASES[kind][0]


def key_examples() -> dict[tuple[str, tuple], tuple[str, object]]:
    """(kind, path) -> (the example file it is edited in, its example value), for every key of the
    example files and of the parsers, the sweep's laws and [sim.perturb] included."""
    from rsplan.tasks.sweep import PERTURB_KEYS, SWEEP_KEYS

    files = BASES["planar"] + BASES["spatial"] + sorted(
        str(p.relative_to(ROOT)) for p in (ROOT / "tasks").rglob("*.toml") if "arms" not in p.parts)
    out: dict = {}
    for rel in dict.fromkeys(files):
        data = _read_task(rel)
        for path, value in _nodes(data):
            out.setdefault((_kind(data), path), (rel, value))
    for kind in ("planar", "spatial"):
        base = _read_task(BASES[kind][0])
        sections = _parser_keys(kind, base, "")
        known = [(s,) for s in sections] + [(s, k) for s in sections for k in _parser_keys(kind, base, s)]
        known += [("sweep", k) for k in SWEEP_KEYS] + [("sweep", "perturb", k) for k in PERTURB_KEYS]
        known += [("expect", k) for k in _parser_keys("spatial", _read_task(BASES["spatial"][0]), "expect")]
        fallback = {**FALLBACK, **(SPATIAL_FALLBACK if kind == "spatial" else {})}
        known += [p for p in fallback if len(p) > 3]  # the laws' keys
        for path in dict.fromkeys(known):
            if (kind, path) in out:
                continue
            if path in fallback:
                value = fallback[path]
            elif path[0] == "expect":
                value = {"verdict": "pass", "reason": "realizable"}.get(path[-1].split("_")[0], ["base attitude"])
            elif path[-1] in ("model", "controller_model"):
                value = base["model"]
            elif path[-1] == "start_joints_offset_deg":
                value = [0.01] * len(base["start"]["joints_deg"])
            else:
                value = None  # a key with no example: test_reliability asks for one in FALLBACK
            out[(kind, path)] = (_base_for(kind, path), value)
    return out


def _numeric(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _replace_first_number(v, x):
    """``v`` (a number, a list of numbers, a list of lists of them) with its first number ``x``."""
    if _numeric(v):
        return x
    return [_replace_first_number(v[0], x)] + v[1:]


def _number_like(v) -> bool:
    return _numeric(v) or (isinstance(v, list) and bool(v) and (_numeric(v[0]) or _number_like(v[0])))


def edge_values(example) -> list[tuple[str, object]]:
    """(label, value) at the edges of a key whose example value is ``example``: non-finite, zero,
    negative and huge numbers (in its first number where it holds numbers), the wrong types, an
    empty array, an array of the wrong length, and a 100 kB string. A table key gets the wrong
    types only."""
    if isinstance(example, dict) or (isinstance(example, list) and example and isinstance(example[0], dict)):
        return [("nan", math.nan), ("str", "x"), ("empty", []), ("bool", True), ("100kB", HUGE_TEXT)]
    nums = [("nan", math.nan), ("inf", math.inf), ("-inf", -math.inf), ("0", 0), ("-1", -1), ("1e300", 1e300)]
    if isinstance(example, int) and not isinstance(example, bool) or (
            isinstance(example, list) and example and type(example[0]) is int):
        nums.append(("2^62", 2 ** 62))
    out = [(label, _replace_first_number(example, x) if _number_like(example) else x) for label, x in nums]
    out += [("str", "x" if example != "x" else "y"), ("array", [example]), ("table", {"a": 1}),
            ("bool", True if not isinstance(example, bool) else "true"), ("empty", [])]
    out.append(("length", example + example[-1:] if isinstance(example, list) and example else [example, example]))
    out.append(("100kB", HUGE_TEXT))
    return out


MUST_REFUSE = ("nan", "inf", "-inf", "table", "100kB")  # no key takes these; nor a number key a string or a bool


def _command_for(kind: str, path: tuple, d: Path, task: Path) -> list[str]:
    """The command that reads the key: plan, or where only they read it, run, sweep and verify."""
    if path[0] == "sim":
        return ["run", str(task), "--out", str(d / "out"), "--no-record"]
    if path[0] == "sweep":
        return ["sweep", str(task), "--out", str(d / "out")] + ([] if path[:2] == ("sweep", "samples") else
                                                                 ["--samples", "2"])
    if path[0] == "expect":
        return ["verify", str(task.parent), "--out", str(d / "out")]
    return ["plan", str(task), "--json", str(d / "out" / "report.json")]


def _cheap(kind: str, data: dict) -> dict:
    """A base made cheap to plan: the paper grids smaller, one segment, a spatial grid of 8 cells."""
    grid = data.get("grid")
    if kind == "spatial" and isinstance(grid, dict) and isinstance(grid.get("cells"), int):
        grid["cells"] = min(grid["cells"], 8)
    if kind == "planar" and isinstance(grid, dict) and grid.get("cells") == [80, 80, 80]:
        grid.update(cells=[20, 20, 16], base_step_deg=5.0)
        if isinstance(data.get("path"), dict):
            data["path"]["via"] = []
    return data


def _edge_case(kind: str, path: tuple, rel: str, label: str, value, example) -> Case:
    dotted = ".".join(str(k) for k in path)
    must = (label in MUST_REFUSE and not (label == "100kB" and path[0] == "expect")  # a reason is free text
            or (label in ("str", "bool") and _number_like(example)))
    via_verify = path[0] == "expect"

    def setup(d: Path) -> list[str]:
        data = _with(_cheap(kind, _read_task(rel)), path, value)
        if not via_verify:
            data.pop("expect", None)
        folder = d / "suite" if via_verify else d
        folder.mkdir(exist_ok=True)
        task = _write(folder, "task.toml", toml_doc(data))
        return _command_for(kind, path, d, task)

    exits = ((1, 2) if must else (0, 1, 2)) if via_verify else ((2,) if must else (0, 1, 2, 3))
    says = next((k for k in reversed(path) if isinstance(k, str)), None)
    return Case(f"{kind}.{dotted}={label}", "key edges", setup, exits=exits, keep=("out", "out/*"), says=says,
                slow=path[0] in ("sim", "sweep", "expect"))


def key_edge_cases() -> list[Case]:
    """Every key of :func:`key_examples` at each of its :func:`edge_values`."""
    out = []
    for (kind, path), (rel, example) in sorted(key_examples().items(), key=lambda kv: (kv[0][0], str(kv[0][1]))):
        for label, value in edge_values(1.0 if example is None else example):
            out.append(_edge_case(kind, path, rel, label, value, example))
    return out


# --- 11. files that are not what they claim (generated) ------------------------------------------
#
# Every file the CLI reads, in each of the forms a file can take that is not what its name says.
# A role makes the command and the valid file; a variant replaces that file.

def _png() -> bytes:
    """A valid 1x1 PNG: a file of another kind."""
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"\x00\xff\x00\x00")) + chunk(b"IEND", b""))


def _stl() -> bytes:
    """A valid binary STL: a tetrahedron of 0.1 m."""
    import struct

    v = [(0, 0, 0), (0.1, 0, 0), (0, 0.1, 0), (0, 0, 0.1)]
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    body = b"".join(struct.pack("<12fH", 0, 0, 0, *v[a], *v[b], *v[c], 0) for a, b, c in faces)
    return b"rsplan hostile tetrahedron".ljust(80, b" ") + struct.pack("<I", len(faces)) + body


def _mesh_mjcf(mesh: Path) -> str:
    """The paper model with link3's geom a mesh (massless: the inertials are explicit; no contacts)."""
    text = PAPER_MJCF.read_text(encoding="utf-8").replace(
        "  <worldbody>", f'  <asset><mesh name="m" file="{mesh.as_posix()}"/></asset>\n  <worldbody>')
    out, n = re.subn(r'<geom name="link3_geom"[^>]*/>', '<geom name="link3_geom" type="mesh" mesh="m" contype="0" '
                     'conaffinity="0"/>', text)
    assert n == 1 and "<asset>" in out, "the paper model changed: link3_geom or <worldbody> not found"
    return out


def _mesh_urdf(mesh: Path) -> str:
    """The light URDF with a mesh as link4's collision geometry."""
    return LIGHT_URDF.read_text(encoding="utf-8").replace(
        '<link name="link4">', f'<link name="link4">\n    <collision><geometry><mesh filename="{mesh.as_posix()}"/>'
                               '</geometry></collision>', 1)


SWEEP_SMALL = task_text(**SMALL, extra=('\n[sweep]\nsamples = 8\nseed = 1\n[sweep.perturb]\n'
                                        'mass_rel = [{body = "link1", uniform = [-0.05, 0.05]}]\n'
                                        'payload_kg = {uniform = [0.0, 0.5]}\n'))
_UNFINISHED = """
import sys
from rsplan.tasks.load import load_task
from sim.campaign.sweep import run_sweep
def stop(msg, *args):
    if msg.startswith("sweep: 4/"):  # after the first batch of 4 of 8 (one worker): a Ctrl-C there
        raise KeyboardInterrupt
try:
    run_sweep(load_task(sys.argv[1]), sys.argv[2], workers=1, progress=stop)
except KeyboardInterrupt:
    pass
"""


def _unfinished_sweep(d: Path) -> Path:
    """An interrupted sweep of SWEEP_SMALL (4 of 8 samples done) in d/out, and its task: made by
    the code under test (its files are what that code's --resume reads)."""
    import shutil

    repo = Path(os.environ.get("RSPLAN_HOSTILE_REPO", ROOT))

    def make(tmp: Path):
        _write(tmp, "sweep.toml", SWEEP_SMALL)
        subprocess.run([sys.executable, "-c", _UNFINISHED, str(tmp / "sweep.toml"), str(tmp / "out")], cwd=tmp,
                       check=True, capture_output=True, env=_env(repo))
        if not list((tmp / "out").glob("*.sweep.partial.jsonl")):
            raise RuntimeError(f"no unfinished sweep made by {repo}")

    cache = _cached("unfinished-sweep", make, SWEEP_SMALL, PAPER_MJCF, str(repo.resolve()))
    shutil.copytree(cache / "out", d / "out")
    return _write(d, "sweep.toml", SWEEP_SMALL)


def _recording(d: Path, suffix: str) -> bytes:
    return (_older_cache() / f"paper-3dof{suffix}").read_bytes()


@dataclasses.dataclass(frozen=True)
class _Role:
    """A file the CLI reads: ``make(d)`` writes what the command needs but the file and returns
    (the file's path, its valid bytes, bytes of another kind, the command); ``exits`` for a file
    that is not one, and ``content_exits`` for one of the wrong content, where they differ."""

    name: str
    make: Callable
    exits: tuple = (2,)
    content_exits: tuple | None = None
    keep: tuple = ()
    check: Callable | None = None
    slow: bool = False  # its command runs (a simulation, a sweep, a suite) where the file is read well enough


def _role_task(d):
    return d / "task.toml", task_text(**SMALL).encode(), _png(), _plan(d / "task.toml", d)


def _role_model(d, name="model.xml", valid=None, other=None):
    p = d / name
    text = task_text(**SMALL, model=p)
    return p, valid or PAPER_MJCF.read_bytes(), other or text.encode(), _plan(_write(d, "task.toml", text), d)


def _role_urdf(d):
    p = d / "model.urdf"
    task = _write(d, "task.toml", _light(d, model=p))
    return p, LIGHT_URDF.read_bytes(), PAPER_MJCF.read_bytes(), _plan(task, d)


def _role_mesh(d, urdf: bool):
    p = d / "mesh.stl"
    if urdf:
        task = _write(d, "task.toml", _light(d, model=_write(d, "model.urdf", _mesh_urdf(p))))
    else:
        task = _write(d, "task.toml", task_text(**SMALL, model=_write(d, "model.xml", _mesh_mjcf(p))))
    return p, _stl(), _png(), _plan(task, d)


def _role_sim_model(d, key: str):
    p = d / "sim.xml"
    task = _write(d, "task.toml", task_text(**SMALL, extra=f'\n[sim]\n{key} = "{p.as_posix()}"\n'))
    return p, PAPER_MJCF.read_bytes(), task_text().encode(), _run(task, d, "--no-record")


def _role_view(d, suffix: str, *more):
    p = d / f"run{suffix}"
    other = _recording(d, ".mcap" if suffix == ".rrd" else ".rrd")
    return p, _recording(d, suffix), other, ["view", str(p), *more]


def _role_resume(d, part: str):
    task = _unfinished_sweep(d)
    p = d / "out" / f"paper-3dof{part}"
    valid = p.read_bytes()
    p.unlink()
    other = (d / "out" / "paper-3dof.sweep.partial.jsonl").read_bytes() if part.endswith(".json") else _png()
    return p, valid, other, ["sweep", str(task), "--out", str(d / "out"), "--resume", "--workers", "1"]


def _role_suite(d):
    p = d / "suite"
    return p, None, task_text(**SMALL, name="s").encode(), ["verify", str(p), "--out", str(d / "out")]


def _role_suite_task(d):
    (d / "suite").mkdir()
    _write(d / "suite", "a_good.toml", GOOD)
    p = d / "suite" / "b_bad.toml"
    valid = task_text(**SMALL, name="bad", extra='\n[expect]\nverdict = "pass"\n').encode()
    return p, valid, _png(), ["verify", str(d / "suite"), "--out", str(d / "out")]


def _resumed_cleanly(d: Path) -> str | None:
    """After a resumed sweep: its set complete and no unfinished sweep's files left."""
    import json

    left = sorted(p.name for p in (d / "out").glob("*.partial*"))
    if left:
        return f"left files: {left}"
    try:
        summary = json.loads((d / "out" / "paper-3dof.sweep.json").read_text())
        lines = (d / "out" / "paper-3dof.sweep.jsonl").read_text().splitlines()
    except (OSError, ValueError) as exc:
        return f"the sweep's set is not whole: {exc}"
    return None if len(lines) == summary["samples"] == 8 else f"{len(lines)} lines for {summary['samples']} samples"


ROLES = [
    _Role("task", _role_task), _Role("mjcf", _role_model), _Role("urdf", _role_urdf),
    _Role("mjcf_mesh", lambda d: _role_mesh(d, False)), _Role("urdf_mesh", lambda d: _role_mesh(d, True)),
    _Role("sim_model", lambda d: _role_sim_model(d, "model")),
    _Role("sim_controller_model", lambda d: _role_sim_model(d, "controller_model")),
    _Role("view_rrd", lambda d: _role_view(d, ".rrd")), _Role("view_mcap", lambda d: _role_view(d, ".mcap")),
    _Role("view_web_rrd", lambda d: _role_view(d, ".rrd", "--web")),
    _Role("view_web_mcap", lambda d: _role_view(d, ".mcap", "--web")),
    _Role("resume_lines", lambda d: _role_resume(d, ".sweep.partial.jsonl"), content_exits=(0, 1),
          keep=("out/*",), check=_resumed_cleanly, slow=True),
    _Role("resume_state", lambda d: _role_resume(d, ".sweep.partial.json")),
    _Role("resume_series", lambda d: _role_resume(d, ".sweep.partial.series"), content_exits=(0, 1),
          keep=("out/*",), check=_resumed_cleanly, slow=True),
    _Role("verify_suite", _role_suite),
    _Role("verify_suite_task", _role_suite_task, exits=(1,), content_exits=(1,), keep=("out", "out/*"),
          check=lambda d: _rows_for_every_task(d, 2), slow=True),
]


def _loop(p: Path) -> None:
    other = p.with_name(p.name + ".loop")
    p.symlink_to(other)
    other.symlink_to(p)


VARIANTS = {  # (what the file is instead, whether it is a file of the wrong content or no file at all)
    "empty": (lambda p, valid, other: p.write_bytes(b""), True),
    "garbage": (lambda p, valid, other: p.write_bytes(bytes((i * 7919 + 13) % 251 for i in range(4096))), True),
    "truncated": (lambda p, valid, other: p.write_bytes(valid[: len(valid) // 2]), True),
    "header_only": (lambda p, valid, other: p.write_bytes(valid[:16]), True),
    "cut_tail": (lambda p, valid, other: p.write_bytes(valid[:-12]), True),
    "wrong_kind": (lambda p, valid, other: p.write_bytes(other), True),
    "folder": (lambda p, valid, other: p.mkdir(), False),
    "fifo": (lambda p, valid, other: os.mkfifo(p), False),
    "symlink_loop": (lambda p, valid, other: _loop(p), False),
    "dev_zero": (lambda p, valid, other: p.symlink_to("/dev/zero"), False),
    "dev_urandom": (lambda p, valid, other: p.symlink_to("/dev/urandom"), False),
}


def _file_case(role: _Role, variant: str) -> Case:
    make_variant, is_content = VARIANTS[variant]

    def setup(d: Path) -> list[str]:
        p, valid, other, argv = role.make(d)
        if valid is None:  # the role's file is a folder: empty, holding only a folder, or a file in its place
            special = {"empty": lambda: p.mkdir(), "folder": lambda: (p / "sub").mkdir(parents=True)}
            special.get(variant, lambda: make_variant(p, other, other))()
        else:
            make_variant(p, valid, other)
        return argv

    content = is_content and role.content_exits is not None
    exits = role.content_exits if content else role.exits
    return Case(f"{role.name}:{variant}", "not what they claim", setup, exits=exits,
                keep=role.keep if content or role.exits != (2,) else (),
                check=role.check if content or role.exits != (2,) else None, timeout=60.0,
                slow=role.slow and (content or role.exits != (2,)))


OUT_NAMES = {  # a writing command -> the names it writes in --out (each may be in the way)
    "run": ["paper-3dof.json", "paper-3dof.mcap", "paper-3dof.rrd"],
    "sweep": [f"paper-3dof{s}" for s in (".sweep.json", ".sweep.jsonl", ".sweep.parquet", ".worst.toml",
                                          ".worst.xml", ".sweep.png", ".sweep.rrd", ".sweep.partial.jsonl",
                                          ".sweep.partial.json", ".sweep.partial.series")],
    "verify": ["verify.json", "paper-3dof.json"],
}


def _out_case(command: str, name: str, variant: str) -> Case:
    """A name the command writes, already in --out as something that is not a file."""
    def setup(d: Path) -> list[str]:
        argv = WRITERS[command](d)
        (d / "out").mkdir()
        VARIANTS[variant][0](d / "out" / name, b"", b"")
        return argv

    report = command == "verify" and name != "verify.json"  # a task's report: a problem of its row
    return Case(f"out:{command}:{name}:{variant}", "not what they claim", setup, exits=(1, 2) if report else (2,),
                keep=("out/*",) if report else (), slow=True, timeout=120.0)


def file_cases() -> list[Case]:
    return ([_file_case(r, v) for r in ROLES for v in VARIANTS]
            + [_out_case(c, n, v) for c, names in OUT_NAMES.items() for n in names
               for v in ("folder", "fifo", "symlink_loop", "dev_zero")])


# --- 12. two writers at once into one --out (generated) -------------------------------------------
#
# Every pair of the commands that write (run, sweep, verify; each also with itself, and with
# itself of other arguments), started together and 0.7 s apart into the same --out. Each pair
# must end with one consistent set of files per command that ran, or one of them refused with
# one line; no temporaries; never both refused.

SPATIAL_SMALL = (ROOT / "tasks" / "spatial" / "spatial_6dof_reach.toml").read_text(encoding="utf-8").replace(
    '"../../mjcf/', f'"{(ROOT / "mjcf").as_posix()}/').replace("cells = 32", "cells = 8").split("[expect]")[0]
WRITERS = {  # name -> (makes its inputs in the case folder and returns its arguments)
    "run": lambda d: ["run", str(_write(d, "task.toml", task_text(**SMALL))), "--out", str(d / "out")],
    "run_no_record": lambda d: ["run", str(_write(d, "task.toml", task_text(**SMALL))), "--out", str(d / "out"),
                                "--no-record"],
    "sweep": lambda d: ["sweep", str(_write(d, "sweep.toml", SWEEP_SMALL)), "--out", str(d / "out"),
                        "--samples", "4", "--workers", "1"],
    "sweep_seed_2": lambda d: ["sweep", str(_write(d, "sweep.toml", SWEEP_SMALL)), "--out", str(d / "out"),
                               "--samples", "4", "--workers", "1", "--seed", "2"],
    "verify": lambda d: _suite_of(d, {"paper.toml": task_text(**SMALL, extra='\n[expect]\nverdict = "pass"\n')}),
}


def _suite_of(d: Path, files: dict[str, str]) -> list[str]:
    (d / "suite").mkdir(exist_ok=True)
    for n, t in files.items():
        _write(d / "suite", n, t)
    return ["verify", str(d / "suite"), "--out", str(d / "out"), "--workers", "1"]


def _run_set_problem(out: Path, report: Path) -> str | None:
    import json

    logs = json.loads(report.read_text()).get("logs") or {}
    beside = {s[1:] for s in (".mcap", ".rrd") if (out / f"{report.stem}{s}").is_file()}
    if beside != set(logs) or any(not (out / Path(v).name).is_file() for v in logs.values()):
        return f"{report.name} names {sorted(logs)}, beside it {sorted(beside)}"
    return None


def _sweep_set_problem(out: Path, summary: Path) -> str | None:
    import json

    s = json.loads(summary.read_text())
    stem = summary.name.removesuffix(".sweep.json")
    lines = [json.loads(x) for x in (out / f"{stem}.sweep.jsonl").read_text().splitlines()]
    if len(lines) != s["samples"]:
        return f"{summary.name}: {s['samples']} samples, its .sweep.jsonl {len(lines)}"
    worst = s.get("worst") or {}
    if worst and lines[worst["sample"]]["values"] != worst["values"]:
        return f"{summary.name}: its worst sample's draws are not those of its .sweep.jsonl (another seed's)"
    missing = [k for k in s.get("files", {}) if not (out / f"{stem}{k}").is_file()]
    return f"{summary.name} names files that are not there: {missing}" if missing else None


def _consistent(d: Path) -> str | None:
    """Every set in d/out whole and of one command: each run report and the recordings beside it,
    each sweep's summary and its lines (one seed), verify.json and the reports it names; no
    temporaries and no unfinished sweep left."""
    import json

    out = d / "out"
    if not out.is_dir():
        return "an empty or missing out/: nothing was written"
    left = [p.name for p in out.iterdir() if p.name.startswith(".") or ".partial." in p.name]
    if left:
        return f"temporaries left: {left[:4]}"
    try:
        for p in sorted(out.glob("*.json")):
            if p.name == "verify.json":
                rows = json.loads(p.read_text())["rows"]
                gone = [r["report"] for r in rows if r.get("report") and not Path(r["report"]).is_file()]
                why = f"verify.json names reports that are not there: {gone}" if gone else None
            elif p.name.endswith(".sweep.json"):
                why = _sweep_set_problem(out, p)
            else:
                why = _run_set_problem(out, p)
            if why:
                return why
    except (OSError, ValueError, KeyError) as exc:
        return f"a set is not whole: {type(exc).__name__}: {exc}"
    return None


def _pair_case(a: str, b: str, delay: float) -> Case:
    def setup(d: Path) -> list[str]:
        return WRITERS[a](d)

    return Case(f"{a}+{b}@{delay:g}s", "concurrent pairs", setup, exits=(0, 1, 2), keep=("out", "out/*"),
                check=_consistent, partner=WRITERS[b], partner_delay=delay, slow=True, timeout=120.0)


def pair_cases() -> list[Case]:
    import itertools

    pairs = list(itertools.combinations_with_replacement(("run", "sweep", "verify"), 2))
    pairs += [("run", "run_no_record"), ("sweep", "sweep_seed_2")]
    return [_pair_case(a, b, delay) for a, b in pairs for delay in (0.0, 0.7)]


# --- 13. SIGINT and SIGTERM at each moment of each writing command (generated) -------------------

SWEEP_SPATIAL = SPATIAL_SMALL + ('\n[sweep]\nsamples = 8\nseed = 1\n[sweep.perturb]\n'
                                 'mass_rel = [{body = "forearm", uniform = [-0.05, 0.05]}]\n')
MOMENTS = {  # command -> (its arguments, [(moment, the status line that starts it, or glob:FILES it writes)])
    "run": (lambda d: _run(_write(d, "task.toml", task_text(**SMALL)), d),
            [("planning", "planning: MRS"), ("simulating", "simulating:"), ("recording", "recordings: writing")]),
    "run_spatial": (lambda d: _run(_write(d, "task.toml", SPATIAL_SMALL), d),
                    [("planning", "planning: spatial CRS"), ("simulating", "simulating:"), ("recording", "recording:")]),
    "sweep": (lambda d: ["sweep", str(_write(d, "sweep.toml", SWEEP_SMALL)), "--out", str(d / "out"), "--workers", "1"],
              [("planning", "planning: MRS"), ("sampling", "sweep: 4/"), ("writing", "sweep: 8/8")]),
    "sweep_spatial": (lambda d: ["sweep", str(_write(d, "sweep.toml", SWEEP_SPATIAL)), "--out", str(d / "out"),
                                 "--workers", "1"],
                      [("planning", "planning: spatial CRS"), ("sampling", "sweep: 4/"), ("writing", "sweep: 8/8")]),
    "verify": (lambda d: _suite_of(d, {"a.toml": task_text(**SMALL, name="a", extra='\n[expect]\nverdict = "pass"\n'),
                                       "b.toml": SPATIAL_SMALL.replace('name = "spatial-6dof-reach"', 'name = "b"')
                                       + '\n[expect]\nverdict = "pass"\n'}),
               [("loading", "rsplan verify:"), ("running", "verify: 2 runs"), ("writing", "glob:out/a.json")]),
}


def _nothing_half_written(d: Path) -> str | None:
    """After a signal: no temporaries, no empty out/ made, every report whole."""
    import json

    out = d / "out"
    if not out.exists():
        return None
    names = [p.name for p in out.iterdir()]
    if not names:
        return "an empty out/ left by the command"
    left = [n for n in names if n.startswith(".")]
    if left:
        return f"temporaries left: {left[:4]}"
    for p in out.glob("*.json"):
        if ".partial." in p.name:
            continue
        try:
            json.loads(p.read_text())
        except ValueError:
            return f"{p.name} is half-written"
    return None


def signal_cases() -> list[Case]:
    out = []
    for command, (argv, moments) in MOMENTS.items():
        keep = ("out", "out/*.sweep.partial.*") if command.startswith("sweep") else (
            ("out", "out/*.json") if command == "verify" else ())
        for moment, line in moments:
            for sig, code in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
                out.append(Case(f"{command}:{signal.Signals(sig).name}_while_{moment}", "signal moments", argv,
                                exits=(code,), keep=keep, check=_nothing_half_written,
                                signal_after=(sig, line[5:] if line.startswith("glob:") else "stderr:" + line),
                                slow=True, timeout=120.0))
    return out


# --- 14. every command-line option at its edges (generated) --------------------------------------

OPTION_VALUES = [("nan", "nan"), ("inf", "inf"), ("-1", "-1"), ("0", "0"), ("1e300", "1e300"), ("2^62", str(2 ** 62)),
                 ("str", "x"), ("empty", ""), ("100kB", HUGE_TEXT)]


def _option_commands() -> dict[str, tuple[Callable, dict[str, str]]]:
    """command -> (its arguments without the option, {option: what it takes}), read from the CLI's
    own parser, so that a new option is covered without a line here."""
    from sim.cli.main import build_parser

    def kind(action) -> str:
        if action.choices:
            return "choice"
        if action.type is int or getattr(action.type, "__name__", "") == "_port":
            return "int"
        return "address" if action.dest in ("address", "bind") else "path"

    sub = next(a for a in build_parser()._actions if a.choices and "plan" in a.choices).choices
    base = {"plan": lambda d: [str(_write(d, "task.toml", task_text(**SMALL))), "--json", "out/report.json"],
            "run": lambda d: [str(_write(d, "task.toml", task_text(**SMALL))), "--no-record", "--out", "out"],
            "sweep": lambda d: [str(_write(d, "sweep.toml", SWEEP_SMALL)), "--samples", "2", "--out", "out"],
            "verify": lambda d: _suite_of(d, {"good.toml": GOOD})[1:],
            "view": lambda d: [str(_write_bytes(d, "run.rrd", _recording(d, ".rrd"))), "--web"]}
    out = {}
    for name, parser in sub.items():
        opts = {a.option_strings[0]: kind(a) for a in parser._actions
                if a.option_strings and a.nargs is None and a.option_strings[0] not in ("-h", "--help")}
        out[name] = (base[name], opts)
    return out


def _write_bytes(folder: Path, name: str, data: bytes) -> Path:
    p = folder / name
    p.write_bytes(data)
    return p


def _option_must_refuse(kind: str, label: str) -> bool:
    if kind in ("choice", "address"):
        return True
    if kind == "int":
        return label not in ("0", "2^62")
    return label in ("empty", "100kB")  # a path: any other is a name


def _option_setup(base: Callable, command: str, opt: str, value: str) -> Callable:
    return lambda d: [command, *base(d), opt, value]


def option_cases() -> list[Case]:
    out = []
    for command, (base, opts) in _option_commands().items():
        for opt, kind in opts.items():
            for label, value in OPTION_VALUES:
                if command == "view" and label == "0":
                    continue  # port 0 and bind 0 are documented (a free port, every address): it would serve
                setup = _option_setup(base, command, opt, value)
                must = _option_must_refuse(kind, label)
                out.append(Case(f"{command} {opt}={label}", "option edges", setup, exits=(2,) if must else (0, 1, 2, 3),
                                keep=("*", "*/*", "*/*/*"), says=opt, slow=command != "plan",
                                timeout=20.0 if command == "view" else None))
    return out

# --- 15. every model value at its edges (generated) ----------------------------------------------
#
# The numbers of the example models that the planner or the physics read (the URDF's joints,
# limits and inertials; the MJCF's options, joint defaults, bodies, joints and inertials), each at
# its edges, planned (and, for the spatial arm, run) as a task would: one line naming the model,
# or an honest result.

MODEL_TARGETS = {  # model -> [(element path, attribute, its default when absent)], ElementTree paths
    "light_4dof.urdf": [("./joint[@name='shoulder']/origin", "xyz", None), ("./joint[@name='shoulder']/origin", "rpy", "0 0 0"),
                        ("./joint[@name='shoulder']/axis", "xyz", None)]
                       + [("./joint[@name='shoulder']/limit", a, None) for a in ("lower", "upper", "effort", "velocity")]
                       + [("./link[@name='link1']/inertial/origin", "xyz", None),
                          ("./link[@name='link1']/inertial/mass", "value", None)]
                       + [("./link[@name='link1']/inertial/inertia", a, None) for a in ("ixx", "izz", "ixy")],
    "ffsm_3dof.xml": [("./option", a, d) for a, d in (("gravity", None), ("wind", "0 0 0"), ("magnetic", "0 -0.5 0"),
                                                     ("density", "0"), ("viscosity", "0"), ("timestep", None))]
                     + [("./default/joint", a, None) for a in ("damping", "armature", "frictionloss")]
                     + [("./default/joint", "stiffness", "0")]
                     + [(".//body[@name='base']/inertial", a, None) for a in ("mass", "diaginertia")]
                     + [(".//body[@name='link1']", "pos", None), (".//body[@name='link1']", "quat", "1 0 0 0")]
                     + [(".//joint[@name='joint1']", a, d) for a, d in (("axis", None), ("range", "-3 3"),
                                                                         ("springref", "0"))]
                     + [(".//body[@name='link1']/inertial", a, None) for a in ("pos", "mass", "diaginertia")]
                     + [(".//site[@name='end_effector']", "pos", None)],
    "spatial_6dof.xml": [("./option", "gravity", None), ("./option", "density", "0"),
                         ("./default/joint", "damping", None), (".//body[@name='base']/inertial", "mass", None),
                         (".//joint[@name='joint1']", "axis", None), (".//body[@name='upper_arm']", "euler", None),
                         (".//body[@name='shoulder']/inertial", "diaginertia", None)],
}


def _model_values(current: str) -> list[tuple[str, str]]:
    """(label, attribute text) at the edges of an attribute whose text is ``current``."""
    parts = current.split()
    first = [(label, " ".join([x] + parts[1:])) for label, x in
             (("nan", "nan"), ("inf", "inf"), ("-inf", "-inf"), ("0", "0"), ("-1", "-1"), ("1e300", "1e300"))]
    return first + [("str", "x"), ("empty", ""), ("fewer", " ".join(parts[:-1]) or "1 2"),
                    ("more", " ".join(parts + parts[-1:]))]


def _edited_model(model: str, where: str, attr: str, default, text: str) -> str:
    import xml.etree.ElementTree as ET

    root = ET.parse(PAPER_MJCF.parent / model).getroot()
    el = root.find(where)
    el.set(attr, text)
    return ET.tostring(root, encoding="unicode")


def _model_task(d: Path, model: str, path: Path) -> list[str]:
    if model.endswith(".urdf"):
        return _plan(_write(d, "task.toml", _light(d, model=path)), d)
    if model.startswith("spatial"):
        return _run(_write(d, "task.toml", SPATIAL_SMALL.replace(
            f'"{(ROOT / "mjcf").as_posix()}/spatial_6dof.xml"', f'"{path.as_posix()}"')), d, "--no-record")
    return _plan(_write(d, "task.toml", task_text(**SMALL, model=path)), d)


def model_cases() -> list[Case]:
    import xml.etree.ElementTree as ET

    out = []
    for model, targets in MODEL_TARGETS.items():
        root = ET.parse(PAPER_MJCF.parent / model).getroot()
        for where, attr, default in targets:
            current = root.find(where).get(attr, default)
            for label, text in _model_values(current):
                def setup(d, model=model, where=where, attr=attr, default=default, text=text):
                    path = _write(d, "model" + Path(model).suffix, _edited_model(model, where, attr, default, text))
                    return _model_task(d, model, path)

                out.append(Case(f"{model}:{where}@{attr}={label}", "model edges", setup,
                                exits=(2,) if label in ("nan", "inf", "-inf", "str") else (0, 1, 2, 3),
                                keep=("out", "out/*"), slow=model.startswith("spatial")))
    return out

REVIEW_CASES = BUDGET + TRACEBACK + FILES + SIGNALS + OUTPUT + VERIFY + NAMES + MISLEADING + REAL_ARMS  # reproducers
GENERATED = key_edge_cases() + option_cases() + model_cases() + file_cases() + pair_cases() + signal_cases()
CASES = REVIEW_CASES + GENERATED


def suite_subset() -> list[Case]:
    """A fixed sample of GENERATED for the test suite (the script runs them all): one cheap case
    (planning, or refused before any work) per group of each class (a task's table, a command, a
    model, a file's role), the i-th group's edge value or variant the i-th of its list (so that
    the labels turn), and the SUITE_CHILD_CASES of the classes that need two processes or a signal."""
    def group(c: Case) -> str:
        if c.kind == "key edges":  # planar.timing.a5=nan: planar.timing
            return ".".join(c.name.split("=")[0].split(".")[:2])
        return re.split(r"[=:@ ]", c.name)[0]

    groups: dict = {}
    for c in GENERATED:
        if not c.slow and c.partner is None and c.signal_after is None:
            groups.setdefault((c.kind, group(c)), []).append(c)
    picked = [cases[i % len(cases)] for i, cases in enumerate(groups.values())]
    return picked + [next(c for c in GENERATED if c.name == n) for n in SUITE_CHILD_CASES]


SUITE_CHILD_CASES = ("sweep+sweep_seed_2@0s", "sweep:SIGINT_while_sampling")
EXPECTED_MESSAGES = {  # a word the one line must hold, so that "clean" means the right refusal
    "urdf_mujoco_cannot_read": "URDF", "robot_base_body_missing": "chassis", "robot_end_effector_missing": "hand",
    "robot_offset_two_values": "end_effector_offset_m", "timing_law_unknown": "timing.law",
    "joint_speed_zero": "joint_speed_deg_s", "joint_speed_negative_in_list": "joint_speed_deg_s",
    "joint_speed_wrong_length": "one per joint", "limits_law_without_limits": "needs a speed limit",
    "json_name_is_a_folder": "not a file", "out_is_a_file": "not a folder", "out_dev_null": "not a folder",
    "task_is_a_folder": "folder", "task_is_a_fifo": "FIFO", "task_symlink_loop": "loop",
    "plan_json_empty": "empty", "plan_gravity_model": "gravity", "links_100": "at most 8",
    "name_newline": "unprintable", "name_escape_sequence": "unprintable", "name_right_to_left_override": "unprintable",
    "interval_2e-6": "budget", "segment_1e6_s": "budget", "cells_16777216x1x1": "budget",
    "base_step_1e-9": "budget", "timestep_1e-6": "budget", "timestep_1e-9": "budget",
    "verify_duplicate_names": "name", "a5_1e308": "a5", "mjcf_nan_position": "finite",
}


# --- the harness ----------------------------------------------------------------------------------

def _env(repo: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(repo), PYTHONDONTWRITEBYTECODE="1")
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    return env


def _cli(repo: Path = ROOT) -> list[str]:
    """The rsplan command of ``repo`` (its entry point, or the CLI module of a tree without one)."""
    if (Path(repo) / "sim" / "__main__.py").is_file():
        return [sys.executable, "-m", "sim"]
    return [sys.executable, "-c", "import sys; from sim.cli.main import main; sys.exit(main())"]


def _snapshot(d: Path) -> set[str]:
    return {str(p.relative_to(d)) for p in d.rglob("*")} if d.exists() else set()


@dataclasses.dataclass
class Outcome:
    case: Case
    code: int | None
    stderr: str
    new: list[str]
    problems: list[str]
    seconds: float

    @property
    def traceback(self) -> bool:
        return "Traceback" in self.stderr

    @property
    def over_budget(self) -> bool:
        return (any(p.startswith(("over budget", "first: over budget", "second: over budget")) for p in self.problems)
                or self.code in (-9, 137) or "MemoryError" in self.stderr)

    @property
    def left_files(self) -> bool:
        return any(p.startswith(("left", "the older", "temporaries", "recordings beside", "the report", "an empty"))
                   for p in self.problems)

    @property
    def clean(self) -> bool:
        return not self.problems


class _Child:
    """One command in a child process of its own session, under the memory limit; its stdout and
    stderr read as they come, so that a signal can wait for a status line."""

    def __init__(self, case: Case, argv: list[str], folder: Path, repo: Path):
        import threading

        def limits():
            resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
            if case.name.startswith("file_size_limit"):
                resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))
                signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            os.setsid()

        self.proc = subprocess.Popen(_cli(repo) + argv, cwd=folder, env=_env(repo), stdin=subprocess.DEVNULL,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     preexec_fn=limits)  # noqa: PLW1509 (setrlimit and setsid only, no lock)
        self.chunks: dict[str, list[bytes]] = {"out": [], "err": []}
        self.readers = [threading.Thread(target=self._drain, args=(pipe, self.chunks[k]), daemon=True)
                        for k, pipe in (("out", self.proc.stdout), ("err", self.proc.stderr))]
        for t in self.readers:
            t.start()

    @staticmethod
    def _drain(pipe, into: list[bytes]) -> None:
        into.extend(iter(lambda: pipe.read1(65536), b""))  # as they come: list.extend consumes one by one

    @property
    def err(self) -> str:
        return b"".join(self.chunks["err"]).decode("utf-8", errors="replace")

    def signal_when(self, spec: tuple, folder: Path, deadline: float) -> None:
        """Send ``spec`` = (signal, when[, delay s]) once ``when`` is reached: seconds after the start,
        a glob in the folder, or ``"stderr:TEXT"``, a status line that holds TEXT."""
        sig, when, delay = (*spec, 0.0)[:3]

        def reached() -> bool:
            if isinstance(when, (int, float)):
                return True
            if when.startswith("stderr:"):
                return when[len("stderr:"):] in self.err
            return bool(list(folder.glob(when)))

        if isinstance(when, (int, float)):
            time.sleep(when)
        while not reached() and self.proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        time.sleep(delay)
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        else:
            self.late = True

    late = False  # the command had ended before its signal was sent

    def finish(self, deadline: float) -> int | None:
        """The exit code, or None when it ran past ``deadline`` (then its process group is killed)."""
        try:
            code = self.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
            code = None
        for t in self.readers:
            t.join(timeout=5)
        return code

    def group_alive(self) -> bool:
        """Anything left of the child's process group (its own children), 2 s on? Killed if so."""
        for _ in range(40):
            try:
                os.killpg(self.proc.pid, 0)
            except (ProcessLookupError, PermissionError):
                return False
            time.sleep(0.05)
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            return False
        return True


def run_case(case: Case, folder: Path, *, repo: Path = ROOT, timeout: float = 60.0) -> Outcome:
    """Run one case in ``folder`` (made empty by the caller) and judge it; a case with a
    ``partner`` runs two commands at once and judges both."""
    folder.mkdir(parents=True, exist_ok=True)
    os.environ["RSPLAN_HOSTILE_REPO"] = str(repo)  # what a setup makes with the code under test
    try:
        argv = case.setup(folder)
        second = case.partner(folder) if case.partner is not None else None
    except Exception as exc:  # noqa: BLE001 (the case's own inputs could not be made: a harness problem, said as one)
        return Outcome(case, None, "", [], [f"setup failed: {type(exc).__name__}: {exc}"[:300]], 0.0)
    before = _snapshot(folder)
    timeout = case.timeout or timeout
    t0 = time.perf_counter()
    deadline = time.monotonic() + timeout
    first = _Child(case, argv, folder, repo)
    other = None
    if second is not None:
        time.sleep(case.partner_delay)
        other = _Child(case, second, folder, repo)
    if case.signal_after is not None:
        first.signal_when(case.signal_after, folder, deadline)
    code = first.finish(deadline)
    code2 = other.finish(deadline) if other is not None else None
    seconds = time.perf_counter() - t0
    alive = first.group_alive() or (other is not None and other.group_alive())
    new = sorted(_snapshot(folder) - before)
    if other is None:
        problems = _judge(case, folder, code, first.err, new, alive)
        if first.late and case.signal_after is not None:
            problems.append(f"the command ended (exit {code}) before its signal: the moment was missed")
        return Outcome(case, code, first.err, new, problems, seconds)
    problems = _judge_pair(case, folder, (code, code2), (first.err, other.err), new, alive)
    return Outcome(case, code if code != 2 else code2, first.err + other.err, new, problems, seconds)


class _Alarm(Exception):
    pass


def run_case_here(case: Case, folder: Path, *, timeout: float = 60.0) -> Outcome:
    """:func:`run_case` in this process (no memory limit; SIGALRM bounds the time): for the test
    suite, where a child process per case would cost its start-up each time. Signal and pair
    cases need child processes."""
    import contextlib
    import io

    from sim.cli.main import main

    assert case.signal_after is None and case.partner is None, case.name
    folder.mkdir(parents=True, exist_ok=True)
    argv = case.setup(folder)
    before = _snapshot(folder)
    err = io.StringIO()

    def alarm(signum, frame):
        raise _Alarm()

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, case.timeout or timeout)
    cwd = os.getcwd()
    t0 = time.perf_counter()
    try:
        os.chdir(folder)
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(argv)
    except _Alarm:
        code = None
    except SystemExit as exc:  # argparse
        code = exc.code if isinstance(exc.code, int) else 2
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
        os.chdir(cwd)
    new = sorted(_snapshot(folder) - before)
    return Outcome(case, code, err.getvalue(), new, _judge(case, folder, code, err.getvalue(), new),
                   time.perf_counter() - t0)


MAX_LINE = 1000  # characters of the one line: a longer one echoes an input instead of naming it


def _judge_messages(case, code, err) -> list[str]:
    """The exit code and what stderr says: an allowed code, no traceback, exactly one message
    line after exit 2, 130 or 143 (the line names ``case.says`` where given), and not a wall of text."""
    problems = []
    # Progress lines (indented: "  simulating: ...") are not messages; every other line is.
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("  ")]
    if code is None:
        problems.append("over budget: still running at the time limit")
    elif code not in case.exits:
        problems.append(f"exit {code}, expected {case.exits}: {lines[-1][:160] if lines else ''}")
    if "Traceback" in err:
        problems.append("traceback")
    if code in (2, 130, 143) and len(lines) != 1:
        problems.append(f"{len(lines)} lines on stderr: {' | '.join(x[:80] for x in lines[:3])}")
    want = case.says or EXPECTED_MESSAGES.get(case.name)
    if code == 2 and want and lines and want not in lines[-1]:
        problems.append(f"the line does not say {want!r}: {lines[-1][:160]}")
    if code == 2 and lines and len(lines[-1]) > MAX_LINE:
        problems.append(f"a line of {len(lines[-1])} characters")
    if "JSONDecodeError" in err:
        problems.append("JSONDecodeError")
    return problems


def _judge_files(case, folder, code, new, group_alive=False) -> list[str]:
    """What the folder holds afterwards: nothing new after exit 2, else only ``case.keep``; no
    temporaries (dot files), no MUJOCO_LOG.TXT; ``case.check``; no process left."""
    problems = []
    if any(Path(n).name == "MUJOCO_LOG.TXT" for n in new):
        problems.append("left MUJOCO_LOG.TXT")
    allowed = () if code == 2 else case.keep
    stray = [n for n in new if not any(Path(n).match(g) for g in allowed) or Path(n).name.startswith(".")]
    if stray:
        problems.append(f"left files: {stray[:4]}")
    if case.check is not None and code is not None:
        why = case.check(folder)
        if why:
            problems.append(why)
    if group_alive:
        problems.append("left a child process")
    return problems


def _judge(case, folder, code, err, new, group_alive=False) -> list[str]:
    return _judge_messages(case, code, err) + _judge_files(case, folder, code, new, group_alive)


def _judge_pair(case, folder, codes, errs, new, group_alive) -> list[str]:
    """Two commands at once: each by the message rules; the folder by those of the one not refused
    (nothing new when both were); and not both refused (one of two good commands must run)."""
    problems = [f"{which}: {p}" for which, code, err in zip(("first", "second"), codes, errs)
                for p in _judge_messages(case, code, err)]
    if codes == (2, 2):
        problems.append("both were refused")
    ran = [c for c in codes if c != 2]
    problems += _judge_files(case, folder, None if None in codes else (ran[0] if ran else 2), new, group_alive)
    return problems


def table(outcomes: list[Outcome]) -> str:
    rows = ["| input class | tried | clean | dirty | traceback | left files | over budget |",
            "|---|---|---|---|---|---|---|"]
    for r in table_rows(outcomes):
        rows.append(f"| {r['class']} | {r['tried']} | {r['clean']} | {r['dirty']} | {r['traceback']} | "
                    f"{r['left_files']} | {r['over_budget']} |")
    return "\n".join(rows)


def table_rows(outcomes: list[Outcome]) -> list[dict]:
    """The table by class, and a last row "all"."""
    kinds = list(dict.fromkeys(o.case.kind for o in outcomes))
    out = []
    for k, group in [(k, [o for o in outcomes if o.case.kind == k]) for k in kinds] + [("all", outcomes)]:
        out.append({"class": k, "tried": len(group), "clean": sum(o.clean for o in group),
                    "dirty": sum(not o.clean for o in group), "traceback": sum(o.traceback for o in group),
                    "left_files": sum(o.left_files for o in group), "over_budget": sum(o.over_budget for o in group)})
    return out


def _write_json(path: str, repo: str, outcomes: list[Outcome]) -> None:
    import json

    data = {"repo": repo, "table": table_rows(outcomes),
            "cases": [{"name": o.case.name, "class": o.case.kind, "clean": o.clean, "exit": o.code,
                       "seconds": round(o.seconds, 2), "problems": o.problems, "stderr_tail": o.stderr[-400:]}
                      for o in outcomes]}
    Path(path).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")


def _read_json(path: str, cases: list[Case]) -> list[Outcome]:
    """The outcomes a --json file holds, of the cases still asked for (for --resume)."""
    import json

    by_name = {c.name: c for c in cases}
    return [Outcome(by_name[r["name"]], r["exit"], r["stderr_tail"], [], r["problems"], r["seconds"])
            for r in json.loads(Path(path).read_text(encoding="utf-8"))["cases"] if r["name"] in by_name]


def main():
    import shutil
    import tempfile

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repo", default=str(ROOT), help="checkout whose code runs (default: this one)")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds a case may run (unless it says)")
    ap.add_argument("--only", help="comma-separated case names")
    ap.add_argument("--kinds", help="comma-separated classes (the table's rows)")
    ap.add_argument("--json", help="also write the table and every case's outcome to this JSON file")
    ap.add_argument("--list", action="store_true", help="list the cases and their classes, run nothing")
    ap.add_argument("--resume", action="store_true", help="keep the outcomes already in --json, run the rest")
    args = ap.parse_args()
    cases = [c for c in CASES if (not args.only or c.name in args.only.split(","))
             and (not args.kinds or c.kind in args.kinds.split(","))]
    if args.list:
        for c in cases:
            print(f"{c.kind:26s} {c.name}")
        return
    outcomes = _read_json(args.json, cases) if args.resume and args.json and Path(args.json).is_file() else []
    done = {o.case.name for o in outcomes}
    cases = [c for c in cases if c.name not in done]
    base = Path(tempfile.mkdtemp(prefix="rsplan-hostile-"))
    try:
        for i, c in enumerate(cases):
            o = run_case(c, base / f"{i:05d}", repo=Path(args.repo), timeout=args.timeout)
            outcomes.append(o)
            print(f"{'clean' if o.clean else 'NOT CLEAN':9s} {c.kind:26s} {c.name[:60]:60s} exit {o.code} "
                  f"{o.seconds:6.1f} s  {'; '.join(o.problems)[:300]}", flush=True)
            shutil.rmtree(base / f"{i:05d}", ignore_errors=True)
            if args.json and i % 25 == 0:
                _write_json(args.json, args.repo, outcomes)
    finally:
        shutil.rmtree(base, ignore_errors=True)
        if args.json:
            _write_json(args.json, args.repo, outcomes)
    print()
    print(table(outcomes))


if __name__ == "__main__":
    main()
