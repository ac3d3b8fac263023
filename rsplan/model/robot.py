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
- **An arm as its maker publishes it** (planar or spatial alike):
  - a base body without a joint (a published arm's root, fixed to the world) gets a free joint;
  - ``[robot] locked_joints`` holds joints at given values (a gripper's fingers, a tool changer):
    each becomes the fixed pose of its body at that value, and the equalities, tendons,
    actuators and sensors that use it are removed;
  - bodies without a joint (a fixed base link, a flange, a hand with locked fingers) are fused
    into their parents, exactly: MuJoCo's own fuse (``MjSpec.fuse_static``) adds their masses
    and inertias to the parent's about the parent's frame.
  Every change is one line of :attr:`Robot.conversions` (the report's ``model_conversions``).
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rsplan.core.errors import ModelError
from rsplan.model.checks import check_values

EE_SITE = "rsplan_end_effector"  # the site added on an end-effector named as a body
URDF_SUFFIXES = (".urdf",)


@dataclass(frozen=True)
class RobotSpec:
    """The task's ``[robot]`` table: which body is the base, where the end-effector is, and the
    joints held at fixed values (``locked_joints``: (name, value) pairs, a hinge's value in
    degrees and a slide's in metres, as the task file gives them)."""

    base_body: str | None = None
    end_effector: str | None = None
    end_effector_offset_m: tuple[float, float, float] | None = None
    locked_joints: tuple[tuple[str, float], ...] = ()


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
        with captured_warnings() as messages:
            if kind == "URDF":
                from rsplan.model.urdf_check import check_urdf

                check_urdf(path)  # before MuJoCo reads it (its size, its numbers, its limits)
                spec = mujoco.MjSpec.from_string(_urdf_text(path))
                spec.modelfiledir = str(path.parent)
            else:
                from rsplan.model.urdf_check import check_mjcf_files

                check_mjcf_files(path)  # a mesh that is a FIFO would block MuJoCo's read
                spec = mujoco.MjSpec.from_file(str(path))
    except (ValueError, RuntimeError, UnicodeDecodeError, OSError) as exc:
        what = "cannot be read" if kind == "URDF" else "does not compile"
        raise ModelError(f"{path}: {kind} {what}: {_one_line(exc)}") from None
    refuse_nan(path, kind, messages)
    return spec, kind


def refuse_nan(path: Path, kind: str, messages) -> None:
    """ModelError when MuJoCo's parser warned of a NaN in the file: its compiler takes a NaN for
    "not given" and puts another value in its place (an inertial at a NaN position lands elsewhere)."""
    said = next((m for m in messages if "NaN" in m), None)
    if said is not None:
        raise ModelError(f"{path}: {kind} holds a NaN, not a finite number (MuJoCo: {' '.join(said.split())[:80]}); "
                         "its compiler reads it as a value not given")


def load_mjmodel(path: str | Path):
    """Compile an MJCF file; raise ModelError with one line when it is missing or broken.
    MuJoCo's warnings while compiling are captured (a non-finite value is refused afterwards,
    by the chain readers, rsplan.planar.chain and rsplan.spatial.chain)."""
    import mujoco

    from rsplan.core.mjwarnings import captured_warnings

    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: model file does not exist")
    from rsplan.model.urdf_check import check_mjcf_files

    check_mjcf_files(path)
    try:
        with captured_warnings() as messages:
            model = mujoco.MjModel.from_xml_path(str(path))
    except Exception as exc:  # mujoco raises ValueError with a multi-line message
        # Its first line alone ("XML parse error 15:") loses the element and line number.
        line = " ".join(x.strip() for x in str(exc).strip().splitlines() if x.strip()) or type(exc).__name__
        raise ModelError(f"{path}: MJCF does not compile: {line}") from None
    refuse_nan(path, "MJCF", messages)
    check_values(model, path)
    return model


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
    if len(list(base.joints)) == 0 and kind == "MJCF":
        base.add_freejoint()
        conversions.append(f"free joint added to the base body '{base.name}' (it had none: fixed to the world)")
    site, added = _end_effector(spec, robot, path)
    if added:
        conversions.append(added)
    conversions += lock_joints(spec, robot.locked_joints, path)
    conversions += fuse_static_bodies(spec, path)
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
    check_values(model, path)  # a NaN or a 1e300 that MuJoCo compiled
    return Robot(model=model, path=path, base=base, site=site, conversions=conversions,
                 joint_speed_limits=urdf_speed_limits(path) if is_urdf(path) else {})


def _compiled(spec, path: Path):
    from rsplan.core.mjwarnings import captured_warnings

    try:
        with captured_warnings():
            return spec.compile()
    except (ValueError, RuntimeError) as exc:
        raise ModelError(f"{path}: {'URDF' if is_urdf(path) else 'MJCF'} does not compile: {_one_line(exc)}") from None


def _mat(q) -> np.ndarray:
    import mujoco

    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, np.asarray(q, dtype=float) / np.linalg.norm(q))
    return out.reshape(3, 3)


def _mul(a, b) -> np.ndarray:
    import mujoco

    out = np.zeros(4)
    mujoco.mju_mulQuat(out, np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    return out


def _conj(q) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]], dtype=float)


def _locked_pose(model, jid: int, value: float) -> tuple[np.ndarray, np.ndarray]:
    """(pos, quat) of the joint's body relative to its parent body with the joint at ``value``
    (rad or m): the body frame composed with the joint's motion from its reference position."""
    import mujoco

    b = int(model.jnt_bodyid[jid])
    p0, q0 = np.array(model.body_pos[b], dtype=float), np.array(model.body_quat[b], dtype=float)
    d = value - float(model.qpos0[model.jnt_qposadr[jid]])
    axis = np.array(model.jnt_axis[jid], dtype=float)
    if int(model.jnt_type[jid]) == int(mujoco.mjtJoint.mjJNT_SLIDE):
        return p0 + _mat(q0) @ (axis * d), q0
    qr = np.zeros(4)
    mujoco.mju_axisAngle2Quat(qr, axis, d)
    jpos = np.array(model.jnt_pos[jid], dtype=float)
    return p0 + _mat(q0) @ (jpos - _mat(qr) @ jpos), _mul(q0, qr)


def _local_frame(spec, body) -> tuple[np.ndarray, np.ndarray]:
    """The spec body's own pos and quat (relative to its frame, or to its parent body)."""
    import mujoco

    q = np.asarray(mujoco.MjSpec.resolve_orientation(bool(spec.compiler.degree), spec.compiler.eulerseq, body.alt)
                   if body.alt.type != mujoco.mjtOrientation.mjORIENTATION_QUAT else body.quat, dtype=float)
    return np.array(body.pos, dtype=float), q / np.linalg.norm(q)


def lock_joints(spec, locked, path: Path) -> list[str]:
    """Hold each of ``locked`` ((joint name, value): a hinge's value in degrees, a slide's in
    metres) at its value: its body gets the pose it has there and the joint is removed, with the
    equalities, tendons, actuators and sensors that use it. The conversions, one line each;
    ModelError for a name that is not a lockable joint or a value outside the joint's range."""
    import math

    import mujoco

    if not locked:
        return []
    model = _compiled(spec, path)
    out, gone_joints = [], []
    for name, given in locked:
        j = spec.joint(name)
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j is None or jid < 0:
            raise ModelError(f"{path}: [robot] locked_joints: no joint named {name!r}")
        kind = {int(mujoco.mjtJoint.mjJNT_HINGE): "hinge", int(mujoco.mjtJoint.mjJNT_SLIDE): "slide"}.get(
            int(model.jnt_type[jid]))
        if kind is None:
            raise ModelError(f"{path}: [robot] locked_joints: {name!r} is a ball or free joint; only hinges and "
                             "slides can be locked")
        body = j.parent
        if len(list(body.joints)) != 1:
            raise ModelError(f"{path}: [robot] locked_joints: {name!r} shares its body '{body.name}' with other "
                             "joints; only a body's one joint can be locked")
        value = math.radians(given) if kind == "hinge" else float(given)
        if model.jnt_limited[jid]:
            lo, hi = (float(x) for x in model.jnt_range[jid])
            if not lo - 1e-12 <= value <= hi + 1e-12:
                unit = (lambda x: f"{math.degrees(x):g} deg") if kind == "hinge" else (lambda x: f"{x:g} m")
                raise ModelError(f"{path}: [robot] locked_joints: {name!r} = {given:g} is outside its range "
                                 f"[{unit(lo)}, {unit(hi)}]")
        pos, quat = _locked_pose(model, jid, value)
        lp, lq = _local_frame(spec, body)
        # the body's frame element (if any) sits between the parent body and the body's own pose
        fq = _mul(np.array(model.body_quat[model.jnt_bodyid[jid]], dtype=float), _conj(lq))
        fp = np.array(model.body_pos[model.jnt_bodyid[jid]], dtype=float) - _mat(fq) @ lp
        body.pos = _mat(fq).T @ (pos - fp)
        body.quat = _mul(_conj(fq), quat)
        body.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
        gone_joints.append(name)
        out.append(f"joint '{name}' locked at {given:g} {'deg' if kind == 'hinge' else 'm'}: body '{body.name}' fixed "
                   "to its parent")
    out += _remove_users(spec, gone_joints)  # while the joints still exist: what refers to them
    for name in gone_joints:
        spec.delete(spec.joint(name))
    return out


def _remove_users(spec, joints) -> list[str]:
    """Remove what uses the removed ``joints``: joint equalities, fixed tendons over them, the
    actuators and sensors on them or on those tendons."""
    import mujoco

    out = []
    for e in list(spec.equalities):
        if e.type == mujoco.mjtEq.mjEQ_JOINT and (e.name1 in joints or e.name2 in joints):
            out.append(f"equality {e.name or '#' + str(e.id)} ({e.name1} = {e.name2 or '0'}) removed with its joint")
            spec.delete(e)
    tendons = set()
    for t in list(spec.tendons):
        if any(w.type == mujoco.mjtWrap.mjWRAP_JOINT and w.target.name in joints for w in t.path):
            tendons.add(t.name)
            out.append(f"tendon '{t.name}' removed with its joint")
            spec.delete(t)
    for a in list(spec.actuators):
        if (a.trntype == mujoco.mjtTrn.mjTRN_JOINT and a.target in joints) or (
                a.trntype == mujoco.mjtTrn.mjTRN_TENDON and a.target in tendons):
            out.append(f"actuator '{a.name or '#' + str(a.id)}' on {a.target} removed")
            spec.delete(a)
    for sn in list(spec.sensors):
        if sn.objname in joints or sn.objname in tendons:
            out.append(f"sensor '{sn.name or '#' + str(sn.id)}' on {sn.objname} removed")
            spec.delete(sn)
    return out


def _holds_the_chain(body) -> bool:
    """Whether ``body`` (a spec body) or one of its descendants has a joint."""
    return len(list(body.joints)) > 0 or any(_holds_the_chain(b) for b in body.bodies)


def fuse_static_bodies(spec, path: Path) -> list[str]:
    """Fuse every body without a joint into its parent (MuJoCo's ``MjSpec.fuse_static``: masses,
    centroids and inertias combined exactly, geoms and sites kept where they were); one line per
    parent that received bodies."""
    into: dict[str, list[str]] = {}

    def walk(body, host):
        for child in body.bodies:
            static = len(list(child.joints)) == 0
            if static:
                into.setdefault(host, []).append(child.name)
            walk(child, host if static else child.name)

    for top in spec.worldbody.bodies:
        if not _holds_the_chain(top):
            # a body fixed to the world beside the chain (a target, a docking fixture): its geoms
            # become the world's, as MuJoCo's fuse_static makes them
            into.setdefault("world", []).append(top.name)
        walk(top, top.name)
    if not into:
        return []
    from rsplan.core.mjwarnings import captured_warnings

    static = {name for names in into.values() for name in names}
    out = []
    for ex in list(spec.excludes):  # a contact exclusion of a fused body would keep it from fusing
        if ex.bodyname1 in static or ex.bodyname2 in static:
            out.append(f"contact exclusion {ex.bodyname1} / {ex.bodyname2} removed (one of them is fused)")
            spec.delete(ex)
    try:
        with captured_warnings():
            spec.fuse_static()
    except (ValueError, RuntimeError) as exc:
        raise ModelError(f"{path}: the bodies without a joint cannot be fused: {_one_line(exc)}") from None
    left = {b.name for b in spec.bodies} & static
    for host, names in into.items():
        fused = [n for n in names if n not in left]
        if fused:
            out.append(f"bodies without a joint fused into '{host}' (masses and inertias added exactly): "
                       f"{', '.join(fused)}")
    if left:
        out.append(f"bodies without a joint not fused (something refers to them): {', '.join(sorted(left))}")
    return out
