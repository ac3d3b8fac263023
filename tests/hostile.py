"""Hostile inputs for the CLI, each a reproducer from the reliability review, and a harness that
runs them as a user would: ``rsplan`` in a fresh folder, as a child process with a time and a
memory limit.

    python tests/hostile.py [--repo DIR] [--timeout S] [--only NAME,...]

prints, per class of input, how many were tried and how many ended clean, with a traceback,
leaving files they should not, or over budget (killed for time or memory), and one line per
case that is not clean. ``--repo`` runs another checkout's code (the same cases against an
older tree, for a before/after table). tests/e2e/test_reliability.py runs the cases too.

A case is clean when its exit code is one it may have, exit 2 comes with exactly one line on
stderr, nothing on stderr is a traceback, and the folder holds afterwards exactly what it
should (nothing new after exit 2; no temporaries, no MUJOCO_LOG.TXT, no older run damaged).
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import re
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parent.parent
PAPER_TASK = (ROOT / "tasks" / "paper_3dof.toml").read_text(encoding="utf-8").split("[expect]")[0]
PAPER_MJCF = ROOT / "mjcf" / "ffsm_3dof.xml"
MEMORY_LIMIT = 4 << 30  # bytes of address space for one case


def task_text(*, model: Path = PAPER_MJCF, name: str | None = None, extra: str = "", edits=()) -> str:
    """The paper task with an absolute model path, optional edits (old, new) and extra TOML."""
    text = re.sub(r"^model = .*$", lambda m: f'model = "{model.as_posix()}"', PAPER_TASK, flags=re.M)
    if name is not None:
        text = re.sub(r"^name = .*$", lambda m: "name = " + _toml_string(name), text, flags=re.M)
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    return text + extra


def _toml_string(s: str) -> str:
    out = "".join(c if c.isprintable() and c not in '"\\' else f"\\u{ord(c):04X}" for c in s)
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
      signal_after: (signal, seconds or a glob to wait for) to send the child a signal.
    """

    name: str
    kind: str
    setup: Callable[[Path], list[str]]
    exits: tuple[int, ...] = (2,)
    keep: tuple[str, ...] = ()
    check: Callable[[Path], str | None] | None = None
    signal_after: tuple | None = None
    slow: bool = False  # runs a MuJoCo simulation or more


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

def _older_run(d: Path) -> Path:
    """A complete recorded run of the paper task in d/out (made once, copied), and its task."""
    import shutil

    task = _write(d, "task.toml", task_text())
    cache = Path(os.environ.get("RSPLAN_HOSTILE_CACHE", "/tmp/rsplan-hostile-cache")) / "older"
    if not (cache / "paper-3dof.json").exists():
        cache.mkdir(parents=True, exist_ok=True)
        subprocess.run(_cli() + _run(task, cache.parent)[:2] + ["--out", str(cache)], cwd=cache, check=True,
                       capture_output=True, env=_env(ROOT))
    shutil.copytree(cache, d / "out")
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

SMALL = dict(edits=[("cells = [80, 80, 80]", "cells = [40, 40, 40]"),
                    ("via = [[2.1, 0.7, -12.5363]]", "via = []")])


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

CASES = BUDGET + TRACEBACK + FILES + SIGNALS + OUTPUT + VERIFY + NAMES + MISLEADING + REAL_ARMS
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
        return self.code is None or self.code in (-9, 137) or "MemoryError" in self.stderr

    @property
    def left_files(self) -> bool:
        return any(p.startswith("left") or p.startswith("the older") or p.startswith("temporaries")
                   or p.startswith("recordings beside") or p.startswith("the report") for p in self.problems)

    @property
    def clean(self) -> bool:
        return not self.problems


def run_case(case: Case, folder: Path, *, repo: Path = ROOT, timeout: float = 60.0) -> Outcome:
    """Run one case in ``folder`` (made empty by the caller) and judge it."""
    folder.mkdir(parents=True, exist_ok=True)
    argv = case.setup(folder)
    before = _snapshot(folder)

    def limits():
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
        if case.name.startswith("file_size_limit"):
            resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        os.setsid()

    t0 = time.perf_counter()
    proc = subprocess.Popen(_cli(repo) + argv, cwd=folder, env=_env(repo), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=limits)
    code = None
    try:
        if case.signal_after is not None:
            sig, when = case.signal_after
            deadline = time.monotonic() + timeout
            if isinstance(when, str):
                while not list(folder.glob(when)) and proc.poll() is None and time.monotonic() < deadline:
                    time.sleep(0.01)
            else:
                time.sleep(when)
            if proc.poll() is None:
                proc.send_signal(sig)
        out, err = proc.communicate(timeout=timeout)
        code = proc.returncode
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
    seconds = time.perf_counter() - t0
    alive = True  # anything left of the child's process group (its own children), 2 s on?
    for _ in range(40):
        try:
            os.killpg(proc.pid, 0)
        except (ProcessLookupError, PermissionError):
            alive = False
            break
        time.sleep(0.05)
    if alive:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            alive = False
    new = sorted(_snapshot(folder) - before)
    problems = _judge(case, folder, code, err, new, alive)
    return Outcome(case, code, err, new, problems, seconds)


class _Alarm(Exception):
    pass


def run_case_here(case: Case, folder: Path, *, timeout: float = 60.0) -> Outcome:
    """:func:`run_case` in this process (no memory limit; SIGALRM bounds the time): for the test
    suite, where a child process per case would cost its start-up each time. Signal cases need
    a child process."""
    import contextlib
    import io

    from sim.cli.main import main

    assert case.signal_after is None, case.name
    folder.mkdir(parents=True, exist_ok=True)
    argv = case.setup(folder)
    before = _snapshot(folder)
    err = io.StringIO()

    def alarm(signum, frame):
        raise _Alarm()

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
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


def _judge(case, folder, code, err, new, group_alive=False) -> list[str]:
    problems = []
    # Progress lines (indented: "  simulating: ...") are not messages; every other line is.
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("  ")]
    if code is None:
        problems.append("over budget: still running at the time limit")
    elif code not in case.exits:
        problems.append(f"exit {code}, expected {case.exits}: {lines[-1][:160] if lines else ''}")
    if "Traceback" in err:
        problems.append("traceback")
    if code == 2 and len(lines) != 1:
        problems.append(f"{len(lines)} lines on stderr")
    want = EXPECTED_MESSAGES.get(case.name)
    if code == 2 and want and lines and want not in lines[-1]:
        problems.append(f"the line does not say {want!r}: {lines[-1][:160]}")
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


def table(outcomes: list[Outcome]) -> str:
    kinds = list(dict.fromkeys(o.case.kind for o in outcomes))
    rows = ["| input class | tried | clean | traceback | left files | over budget |", "|---|---|---|---|---|---|"]
    for k in kinds:
        os_ = [o for o in outcomes if o.case.kind == k]
        rows.append(f"| {k} | {len(os_)} | {sum(o.clean for o in os_)} | {sum(o.traceback for o in os_)} | "
                    f"{sum(o.left_files for o in os_)} | {sum(o.over_budget for o in os_)} |")
    rows.append(f"| all | {len(outcomes)} | {sum(o.clean for o in outcomes)} | {sum(o.traceback for o in outcomes)} | "
                f"{sum(o.left_files for o in outcomes)} | {sum(o.over_budget for o in outcomes)} |")
    return "\n".join(rows)


def main():
    import shutil
    import tempfile

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repo", default=str(ROOT), help="checkout whose code runs (default: this one)")
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--only", help="comma-separated case names")
    args = ap.parse_args()
    cases = [c for c in CASES if not args.only or c.name in args.only.split(",")]
    outcomes = []
    base = Path(tempfile.mkdtemp(prefix="rsplan-hostile-"))
    try:
        for c in cases:
            o = run_case(c, base / c.name, repo=Path(args.repo), timeout=args.timeout)
            outcomes.append(o)
            print(f"{'clean' if o.clean else 'NOT CLEAN':9s} {c.kind:12s} {c.name:32s} exit {o.code} "
                  f"{o.seconds:6.1f} s  {'; '.join(o.problems)[:200]}", flush=True)
    finally:
        shutil.rmtree(base, ignore_errors=True)
    print()
    print(table(outcomes))


if __name__ == "__main__":
    main()
