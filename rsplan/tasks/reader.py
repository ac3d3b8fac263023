"""What the planar and the spatial task files share: the reader of tables and values, the
top-level keys' rules (name, model file) and the [sim] settings both schemas take.

Every problem is reported as one TaskError line naming the file, the key and what was expected.
"""
from __future__ import annotations

import math
import os
import stat
import unicodedata
from pathlib import Path

from rsplan.core.errors import TaskError
from rsplan.core.outcome import VERDICTS
from rsplan.model.robot import RobotSpec

LAWS = ("quintic", "limits")  # [timing] law: the paper's quintic, or TOPP-RA under the joint limits
PLANNERS = ("attitude", "paper", "hold")  # attitude-aware (default), the plain paper planner, holding the base
# [sim.perturb]'s keys (and [sweep.perturb]'s, rsplan.tasks.sweep), in the order they are applied:
BODY_KEYS = ("mass_rel", "mass_kg", "inertia_rel", "inertia_kgm2", "centroid_m")
PLAIN_KEYS = ("payload_kg", "start_joints_offset_deg", "start_base_attitude_offset_deg")
PERTURB_KEYS = BODY_KEYS + PLAIN_KEYS
INTEGRATORS = ("RK4", "implicitfast", "implicit", "Euler")
MAX_OFFSET_M = 100.0  # [robot] end_effector_offset_m, each coordinate
ROBOT_KEYS = {"base_body", "end_effector", "end_effector_offset_m", "locked_joints"}  # [robot], every schema
MAX_NAME = 128  # characters of ``name``: the longest temporary beside a report stays far below 255 bytes
MAX_START_OFFSET_DEG = 180.0  # [sim] start_*_offset_deg, each: an offset of the start, not a number of turns
MAX_JOINT_DEG = 1e4  # [start] joints_deg, each: some 28 turns; beyond, the trigonometry of the path loses its digits
MAX_GAIN_STEP = 1.0  # kp timestep_s^2 and kd timestep_s: beyond, the PD's own motion is faster than the integrator's step


class Reader:
    """Reads a task file's tables and values; every problem one TaskError line naming the file and
    the key. A schema is a subclass: its ``schema`` (the keys each section allows) and ``required``."""

    schema: dict = {}
    required: dict = {}

    def __init__(self, origin: str):
        self.origin = origin

    def fail(self, key: str, msg: str):
        raise TaskError(f"{self.origin}: {key}: {msg}")

    def number(self, table: dict, section: str, key: str, *, positive=False, default=None):
        full = f"{section}.{key}" if section else key
        if key not in table:
            if default is None:
                self.fail(full, "missing")
            return default
        v = table[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(full, f"expected a number, got {type(v).__name__} {v!r}")
        v = float(v)
        if not math.isfinite(v):
            self.fail(full, f"expected a finite number, got {v}")
        if positive and not v > 0:
            self.fail(full, f"expected a positive number, got {v}")
        return v

    def vector(self, table: dict, section: str, key: str, length: int | None = None, *,
               integer=False) -> list:
        full = f"{section}.{key}" if section else key
        if key not in table:
            self.fail(full, "missing")
        v = table[key]
        if not isinstance(v, list):
            self.fail(full, f"expected a list of numbers, got {type(v).__name__}")
        if length is not None and len(v) != length:
            self.fail(full, f"expected {length} values, got {len(v)}")
        out = []
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                self.fail(full, f"item {i}: expected a number, got {x!r}")
            if integer and not isinstance(x, int):
                self.fail(full, f"item {i}: expected an integer, got {x!r}")
            if not math.isfinite(float(x)):
                self.fail(full, f"item {i}: expected a finite number, got {x}")
            out.append(x if integer else float(x))
        return out

    def check_keys(self, table: dict, section: str):
        allowed = self.schema[section]
        for key in table:
            if key not in allowed:
                full = f"{section}.{key}" if section else key
                self.fail(full, f"unknown key (expected one of: {', '.join(sorted(allowed))})")
        for key in sorted(self.required.get(section, ())):
            if key not in table:
                full = f"{section}.{key}" if section else key
                self.fail(full, "missing")

    def table(self, data: dict, section: str, required=False) -> dict:
        if section not in data:
            if required:
                self.fail(section, "missing table")
            return {}
        t = data[section]
        if not isinstance(t, dict):
            self.fail(section, f"expected a table [{section}], got {type(t).__name__}")
        self.check_keys(t, section)
        return t


def sim_setting_problems(**settings) -> list[tuple[str, str]]:
    """(key, what is wrong) for each bad simulation setting among ``settings`` (integrator,
    timestep_s, kp, kd, sample_interval_s): the one rule for the task file's [sim] table and for
    the simulator's own arguments (sim.physics.execute, sim.physics.plant)."""
    kinds = {"timestep_s": "positive", "sample_interval_s": "positive", "kp": "non-negative",
             "kd": "non-negative"}
    out = []
    for key, v in settings.items():
        if key == "integrator":
            if v not in INTEGRATORS:
                out.append((key, f"expected one of {', '.join(INTEGRATORS)}, got {v!r}"))
        elif isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            out.append((key, f"expected a finite number, got {v!r}"))
        elif kinds[key] == "positive" and not v > 0:
            out.append((key, f"expected a positive number, got {v}"))
        elif kinds[key] == "non-negative" and v < 0:
            out.append((key, f"expected a number >= 0, got {v}"))
    return out


def unprintable(text: str) -> str | None:
    """The first character of ``text`` that would act on a terminal or a file name instead of
    showing (control, format such as a right-to-left override, line and paragraph separators)."""
    for c in text:
        if unicodedata.category(c) in ("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"):
            return c
    return None


def task_name(r: Reader, name) -> str:
    if not isinstance(name, str) or not name or any(c in name for c in "/\\") or name.startswith("."):
        r.fail("name", f"expected a non-empty file-name-safe string, got {name!r}")
    bad = unprintable(name)
    if bad is not None:
        r.fail("name", f"contains the unprintable character U+{ord(bad):04X}; names become file names")
    if len(name) > MAX_NAME or len(name.encode("utf-8")) > 2 * MAX_NAME:
        r.fail("name", f"{len(name)} characters; at most {MAX_NAME} (it names the run's files)")
    return name


def file_problem(path: Path) -> str | None:
    """Why ``path`` cannot be read as a file, in words, or None when it can."""
    try:
        st = path.stat()
    except OSError as exc:
        try:
            link = path.is_symlink()
        except OSError:  # a name too long to look at is no link
            link = False
        if link:
            return "is a symbolic link to nowhere (broken, or a loop)"
        return "does not exist" if isinstance(exc, FileNotFoundError) else f"cannot be read ({exc.strerror})"
    if stat.S_ISDIR(st.st_mode):
        return "is a folder, not a file"
    if not stat.S_ISREG(st.st_mode):
        return "is not a regular file (a FIFO, socket or device)"
    if not os.access(path, os.R_OK):
        return "cannot be read (permission denied)"
    return None


def model_file(r: Reader, key: str, value, base_dir: Path) -> Path:
    if not isinstance(value, str) or not value:
        r.fail(key, f"expected a path string, got {value!r}")
    if "\0" in value:
        r.fail(key, "the path contains a NUL character")
    path = base_dir / value
    try:
        path = path.resolve()
    except (OSError, RuntimeError):
        r.fail(key, f"model file {shown_path(path)} is a symbolic link loop")
    why = file_problem(path)
    if why is not None:
        r.fail(key, f"model file {shown_path(path)} {why}")
    return path


def shown_path(path, most: int = 200) -> str:
    """``path`` for a message: whole up to ``most`` characters, else its ends (a 100 kB path is no message)."""
    text = str(path)
    return text if len(text) <= most else f"{text[:most // 2]}...{text[-most // 4:]} ({len(text)} characters)"


def sim_perturb(r: Reader, st: dict, centroid_axes: int = 2) -> tuple[tuple[str, tuple[float, ...]], ...]:
    """``[sim.perturb]``: label -> value(s), e.g. ``"mass_rel.link2" = [0.03]``, ``payload_kg = 0.5``;
    sorted into PERTURB_KEYS order (the order ``rsplan sweep`` applies them in). A centroid takes
    ``centroid_axes`` values (2 planar, 3 spatial)."""
    table = st.get("perturb", {})
    if not isinstance(table, dict):
        r.fail("sim.perturb", f"expected a table [sim.perturb], got {type(table).__name__}")
    out = []
    for label, v in table.items():
        full = f"sim.perturb.{_key_text(label)}"
        key, _, body = label.partition(".")
        if key in ("start_joints_offset_deg", "start_base_attitude_offset_deg") and not body:
            r.fail(full, f"the start offsets are [sim] keys: give sim.{key}")
        if not ((key in BODY_KEYS and body) or (key == "payload_kg" and not body)):
            r.fail(full, "unknown key (expected payload_kg or <key>.<body> with <key> one of: "
                   f"{', '.join(BODY_KEYS)})")
        vals = r.vector({full: v if isinstance(v, list) else [v]}, "", full, centroid_axes if key == "centroid_m" else 1)
        if key == "payload_kg" and vals[0] < 0:
            r.fail(full, f"expected a payload >= 0 kg, got {vals[0]:g}")
        out.append((PERTURB_KEYS.index(key), label, tuple(vals)))
    return tuple((label, vals) for _, label, vals in sorted(out, key=lambda e: e[0]))


def _key_text(label: str) -> str:
    return label if label.replace("_", "").replace(".", "").replace("-", "").isalnum() else repr(label)


def robot_table(r: Reader, data: dict) -> RobotSpec:
    """``[robot]``: the names the conventions would guess (``base_body``, ``end_effector``, with
    ``end_effector_offset_m`` for a body) and ``locked_joints = {name = value, ...}`` (a hinge's
    value in degrees, a slide's in metres: rsplan.model.robot checks which each is)."""
    rt = r.table(data, "robot")
    names = {}
    for key in ("base_body", "end_effector"):
        if key in rt:
            v = rt[key]
            if not isinstance(v, str) or not v or unprintable(v) is not None:
                r.fail(f"robot.{key}", f"expected the name of a body{' or a site' if key == 'end_effector' else ''}, "
                       f"got {v!r}")
            names[key] = v
    offset = None
    if "end_effector_offset_m" in rt:
        if "end_effector" not in rt:
            r.fail("robot.end_effector_offset_m", "an offset needs [robot] end_effector, the body it is in")
        offset = tuple(r.vector(rt, "robot", "end_effector_offset_m", 3))
        if max(abs(x) for x in offset) > MAX_OFFSET_M:
            r.fail("robot.end_effector_offset_m", f"{max(abs(x) for x in offset):.3g} m is farther than {MAX_OFFSET_M:g} m "
                                                  "from the body (an end-effector is on its arm)")
    locked = []
    if "locked_joints" in rt:
        table = rt["locked_joints"]
        if not isinstance(table, dict) or not table:
            r.fail("robot.locked_joints", "expected a table of joint names and values, e.g. "
                   "{finger_joint1 = 0.04} (a hinge's value in deg, a slide's in m)")
        for name, value in table.items():
            if not name or unprintable(name) is not None:
                r.fail("robot.locked_joints", f"expected joint names, got {name!r}")
            v = r.number({name: value}, "robot.locked_joints", name)
            locked.append((name, v))
    return RobotSpec(end_effector_offset_m=offset, locked_joints=tuple(locked), **names)


def timing_limit(r: Reader, tt: dict, key: str):
    """A joint limit of [timing]: one positive number for every joint, or a list of them."""
    if key not in tt:
        return None
    v = tt[key]
    vals = r.vector(tt, "timing", key) if isinstance(v, list) else [r.number(tt, "timing", key)]
    if not vals or any(not x > 0 for x in vals):
        r.fail(f"timing.{key}", f"expected positive values, got {v!r}")
    return tuple(vals) if isinstance(v, list) else vals[0]


def start_offsets(r: Reader, st: dict, key: str, length: int | None = None, *, one: bool = False):
    """``[sim] start_joints_offset_deg`` (a list, of ``length`` when given) or, with ``one``,
    ``start_base_attitude_offset_deg`` (one number), each within :data:`MAX_START_OFFSET_DEG`;
    None when not given."""
    if key not in st:
        return None
    vals = [r.number(st, "sim", key)] if one else r.vector(st, "sim", key, length)
    if any(abs(x) > MAX_START_OFFSET_DEG for x in vals):
        r.fail(f"sim.{key}", f"expected offsets within +-{MAX_START_OFFSET_DEG:g} deg, got {max(vals, key=abs):.3g}")
    return vals[0] if one else tuple(vals)


def expect_table(r: Reader, data: dict) -> dict:
    """``[expect]``: each verdict one of VERDICTS, each reason a string, each failures a figure name
    or a list of them (which keys there are is verify's to say: sim.campaign.verify.check_one)."""
    expect = data.get("expect", {})
    if not isinstance(expect, dict):
        r.fail("expect", "expected a table [expect]")
    for key, val in expect.items():
        if key.startswith("verdict") and val not in VERDICTS:
            r.fail(f"expect.{key}", f"expected one of {', '.join(VERDICTS)}, got {val!r}")
        if key.startswith("reason") and not isinstance(val, str):
            r.fail(f"expect.{key}", f"expected a string, got {val!r}")
        if key.startswith("failures") and not (isinstance(val, str) or (
                isinstance(val, list) and all(isinstance(x, str) for x in val))):
            r.fail(f"expect.{key}", f"expected a list of figure names, got {val!r}")
    return dict(expect)


def joint_angles(r: Reader, table: dict, section: str, key: str) -> list[float]:
    """``[start] joints_deg``: at least one angle, each within :data:`MAX_JOINT_DEG`."""
    vals = r.vector(table, section, key)
    if len(vals) < 1:
        r.fail(f"{section}.{key}", "expected at least one joint angle")
    if any(abs(x) > MAX_JOINT_DEG for x in vals):
        r.fail(f"{section}.{key}", f"expected angles within +-{MAX_JOINT_DEG:g} deg, got {max(vals, key=abs):.3g}")
    return vals


def step_problems(r: Reader, timestep_s: float, kp: float, kd: float, interval_s: float) -> None:
    """The physics step against what it integrates: no longer than the trajectory's sample
    interval, and short enough for the PD gains (kp dt^2 and kd dt at most :data:`MAX_GAIN_STEP`;
    the gains are accelerations per unit error, so the bound holds whatever the inertia)."""
    if timestep_s > interval_s:
        r.fail("sim.timestep_s", f"{timestep_s:g} s is longer than the trajectory's sample interval "
                                 f"[timing] interval_s = {interval_s:g} s")
    for key, value, product in (("kp", kp, kp * timestep_s ** 2), ("kd", kd, kd * timestep_s)):
        if product > MAX_GAIN_STEP:
            r.fail(f"sim.{key}", f"{value:g} at timestep_s {timestep_s:g} s gives {key} dt{'^2' if key == 'kp' else ''} "
                                 f"= {product:.3g} > {MAX_GAIN_STEP:g}: the PD would move faster than the integrator "
                                 "steps (lower it, or the step)")

