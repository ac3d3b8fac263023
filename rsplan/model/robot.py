"""The robot as users have it: an MJCF or a URDF file, and the names of its base and end-effector.

Everything that reads the model (the planner, the sim's plant, the recordings) reads it through
:func:`robot_spec` / :func:`load_robot`, so all three see the same compiled model.

- **MJCF** is read as it is (``mujoco.MjSpec.from_file``): it says everything, and a model that
  can be pushed from outside is refused (rsplan.model.checks).
- **URDF** is read by MuJoCo's own importer, with its visual geometry kept (a ``<mujoco>``
  element with ``discardvisual="false"`` is added when the file has none). A URDF has no
  floating base and no gravity setting of its own, so: a base body without a joint gets a free
  joint, gravity is set to zero and contacts are switched off. Each change is listed in
  :attr:`Robot.conversions`, which the report carries. MuJoCo's importer keeps a joint's
  ``<limit effort>`` (as ``actuatorfrcrange``) but drops ``<limit velocity>``: that is read from
  the URDF here (:attr:`Robot.joint_speed_limits`).
- **Names** (the task's ``[robot]`` table, :class:`RobotSpec`): ``base_body`` (default ``base``,
  else the one body at the top of the tree); ``end_effector``, a site, or a body with
  ``end_effector_offset_m`` in that body's frame (a site is added there); default the site
  ``end_effector``.
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rsplan.core.errors import ModelError

EE_SITE = "rsplan_end_effector"  # the site added on an end-effector named as a body
URDF_SUFFIXES = (".urdf",)


@dataclass(frozen=True)
class RobotSpec:
    """The task's ``[robot]`` table: which body is the base and where the end-effector is."""

    base_body: str | None = None
    end_effector: str | None = None
    end_effector_offset_m: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Robot:
    """A compiled model with the names the rest of rsplan reads it by.

    Attributes:
      model: the compiled MjModel; path: the file it came from.
      base: the base body's name; site: the end-effector site's name.
      conversions: what was changed to make the file a free-floating planar system, in words.
      joint_speed_limits: joint name -> largest joint speed, rad/s (a URDF's ``<limit velocity>``).
    """

    model: object
    path: Path
    base: str
    site: str
    conversions: tuple[str, ...] = ()
    joint_speed_limits: dict = field(default_factory=dict)


def is_urdf(path: Path) -> bool:
    return Path(path).suffix.lower() in URDF_SUFFIXES


def _urdf_text(path: Path) -> str:
    """The URDF with a ``<mujoco>`` element that keeps its visual geometry."""
    text = path.read_text(encoding="utf-8")
    if "<mujoco" in text:
        return text
    return re.sub(r"(<robot\b[^>]*>)", r'\1<mujoco><compiler discardvisual="false"/></mujoco>', text, count=1)


def urdf_speed_limits(path: Path) -> dict:
    """joint name -> ``<limit velocity>`` of a URDF's joints that give one, rad/s."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return {}
    out = {}
    for j in root.iter("joint"):
        lim = j.find("limit")
        if lim is not None and lim.get("velocity") not in (None, ""):
            try:
                v = float(lim.get("velocity"))
            except ValueError:
                continue
            if v > 0 and np.isfinite(v):  # CAD exporters write velocity="0" for "not given"
                out[j.get("name")] = v
    return out


def _one_line(exc: Exception) -> str:
    return " ".join(x.strip() for x in str(exc).strip().splitlines() if x.strip()) or type(exc).__name__


def _read(path: Path):
    import mujoco

    from rsplan.core.mjwarnings import captured_warnings

    if not path.is_file():
        raise ModelError(f"{path}: model file does not exist")
    kind = "URDF" if is_urdf(path) else "MJCF"
    try:
        with captured_warnings():
            if kind == "URDF":
                spec = mujoco.MjSpec.from_string(_urdf_text(path))
                spec.modelfiledir = str(path.parent)
                return spec, kind
            return mujoco.MjSpec.from_file(str(path)), kind
    except (ValueError, RuntimeError, UnicodeDecodeError, OSError) as exc:
        what = "cannot be read" if kind == "URDF" else "does not compile"
        raise ModelError(f"{path}: {kind} {what}: {_one_line(exc)}") from None


def load_mjmodel(path: str | Path):
    """Compile an MJCF file; raise ModelError with one line when it is missing or broken.
    MuJoCo's warnings while compiling are captured (a non-finite value is refused afterwards,
    by the chain readers, rsplan.planar.chain and rsplan.spatial.chain)."""
    import mujoco

    from rsplan.core.mjwarnings import captured_warnings

    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: model file does not exist")
    try:
        with captured_warnings():
            return mujoco.MjModel.from_xml_path(str(path))
    except Exception as exc:  # mujoco raises ValueError with a multi-line message
        # Its first line alone ("XML parse error 15:") loses the element and line number.
        line = " ".join(x.strip() for x in str(exc).strip().splitlines() if x.strip()) or type(exc).__name__
        raise ModelError(f"{path}: MJCF does not compile: {line}") from None


def _base_body(spec, robot: RobotSpec, path: Path):
    if robot.base_body is not None:
        body = spec.body(robot.base_body)
        if body is None:
            raise ModelError(f"{path}: [robot] base_body: no body named {robot.base_body!r}")
        return body
    body = spec.body("base")
    if body is not None:
        return body
    tops = list(spec.worldbody.bodies)
    if len(tops) != 1:
        raise ModelError(f"{path}: no body named 'base' and {len(tops)} bodies at the top of the tree; "
                         "name the base in [robot] base_body")
    return tops[0]


def _end_effector(spec, robot: RobotSpec, path: Path) -> tuple[str, str | None]:
    """(site name, the conversion that added it or None)."""
    name = robot.end_effector or "end_effector"
    site = spec.site(name)
    if site is not None:
        if robot.end_effector_offset_m is not None:
            raise ModelError(f"{path}: [robot] end_effector_offset_m: {name!r} is a site; an offset goes with a body")
        return name, None
    body = spec.body(name) if robot.end_effector is not None else None
    if body is None:
        what = f"[robot] end_effector: no site or body named {name!r}" if robot.end_effector else \
            "model has no site named 'end_effector'; name the end-effector in [robot] end_effector"
        raise ModelError(f"{path}: {what}")
    offset = [float(x) for x in (robot.end_effector_offset_m or (0.0, 0.0, 0.0))]
    body.add_site(name=EE_SITE, pos=offset)
    return EE_SITE, f"site '{EE_SITE}' added on body '{name}' at {offset} m (the end-effector)"


def robot_spec(path, robot: RobotSpec | None = None) -> tuple[object, str, str, tuple[str, ...]]:
    """(MjSpec with the conversions made, base body name, end-effector site name, conversions)."""
    import mujoco

    path = Path(path)
    robot = robot or RobotSpec()
    spec, kind = _read(path)
    conversions = [f"{kind} read by MuJoCo's importer"] if kind == "URDF" else []
    base = _base_body(spec, robot, path)
    if kind == "URDF":
        if len(list(base.joints)) == 0:
            base.add_freejoint()
            conversions.append(f"free joint added to the base body '{base.name}'")
        if any(float(g) != 0.0 for g in spec.option.gravity):
            spec.option.gravity = [0.0, 0.0, 0.0]
            conversions.append("gravity set to zero")
        if not spec.option.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT:
            spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
            conversions.append("contacts switched off")
    site, added = _end_effector(spec, robot, path)
    if added:
        conversions.append(added)
    return spec, base.name, site, tuple(conversions)


def load_robot(path, robot: RobotSpec | None = None) -> Robot:
    """Read, convert and compile ``path`` (see the module docstring); ModelError with one line."""
    from rsplan.core.mjwarnings import captured_warnings

    path = Path(path)
    spec, base, site, conversions = robot_spec(path, robot)
    try:
        with captured_warnings():
            model = spec.compile()
    except (ValueError, RuntimeError) as exc:
        raise ModelError(f"{path}: {'URDF' if is_urdf(path) else 'MJCF'} does not compile: {_one_line(exc)}") from None
    return Robot(model=model, path=path, base=base, site=site, conversions=conversions,
                 joint_speed_limits=urdf_speed_limits(path) if is_urdf(path) else {})
