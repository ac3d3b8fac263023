"""A URDF's values checked before MuJoCo reads it: its size within budget, every number a number
where it is used, and the limits it gives meaningful (rsplan.model.robot calls :func:`check_urdf`).

MuJoCo's importer takes what it is given: an axis of NaN becomes a wrong geometry, ``lower`` above
``upper`` an unlimited joint, a negative ``effort`` a 1 N m limit, and a file of ten thousand
links compiles for minutes. Each of those is refused here with one line that names the element:

- the file: at most :data:`MAX_BYTES` and :data:`MAX_ELEMENTS` links and joints (a chain has at
  most rsplan.core.budget.MAX_JOINTS hinges; fixed links are fused into their parents, so a few
  hundred is ample);
- every joint has a name; ``<axis xyz>`` three finite numbers, not all zero; ``<origin xyz rpy>``
  three finite numbers each, positions within :data:`MAX_COORD_M`;
- ``<limit>``: ``lower``, ``upper``, ``effort``, ``velocity`` numbers when given, finite,
  ``lower <= upper``, ``effort >= 0`` and ``velocity >= 0`` (0 is a CAD exporter's "not given");
- a mesh's ``filename``, when it names a file here, a regular file (a FIFO would block the read).

An MJCF's files (meshes, textures, height fields, skins, included files) are checked the same
way by :func:`check_mjcf_files`: each that exists a regular file.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

from rsplan.core.errors import ModelError

MAX_BYTES = 20_000_000  # a URDF's text (meshes are separate files)
MAX_ELEMENTS = 500  # links and joints together
MAX_COORD_M = 1e4  # |origin xyz|, m


def _numbers(path: Path, where: str, text: str | None, count: int) -> list[float] | None:
    if text is None:
        return None
    parts = text.split()
    try:
        vals = [float(x) for x in parts]
    except ValueError:
        vals = []
    if len(vals) != count or not all(math.isfinite(v) for v in vals):
        raise ModelError(f"{path}: URDF {where}: expected {count} finite numbers, got {text[:80]!r}")
    return vals


def _number(path: Path, where: str, text: str | None) -> float | None:
    if text is None or text.strip() == "":
        return None
    return _numbers(path, where, text, 1)[0]


def check_urdf(path: Path) -> None:
    """ModelError with one line at the first value of ``path`` that MuJoCo would take wrongly."""
    path = Path(path)
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise ModelError(f"{path}: URDF of {size} bytes is over the budget of {MAX_BYTES} bytes")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"{path}: URDF cannot be read: {exc}") from None
    links, joints = list(root.iter("link")), list(root.iter("joint"))
    if len(links) + len(joints) > MAX_ELEMENTS:
        raise ModelError(f"{path}: URDF has {len(links)} links and {len(joints)} joints, over the budget of "
                         f"{MAX_ELEMENTS} (checked before MuJoCo compiles it)")
    for i, j in enumerate(joints):
        name = j.get("name")
        if not name or not name.strip():
            raise ModelError(f"{path}: URDF joint {i + 1} (of type {j.get('type')!r}) has no name")
        where = f"joint {name[:80]!r}"
        axis = j.find("axis")
        if axis is not None:
            v = _numbers(path, f"{where} <axis xyz>", axis.get("xyz"), 3)
            if v is not None and not any(v):
                raise ModelError(f"{path}: URDF {where} <axis xyz>: the zero vector is no axis")
        lim = j.find("limit")
        if lim is not None:
            lo = _number(path, f"{where} <limit lower>", lim.get("lower"))
            hi = _number(path, f"{where} <limit upper>", lim.get("upper"))
            if lo is not None and hi is not None and lo > hi:
                raise ModelError(f"{path}: URDF {where} <limit>: lower {lo:g} is above upper {hi:g}")
            for key in ("effort", "velocity"):
                x = _number(path, f"{where} <limit {key}>", lim.get(key))
                if x is not None and x < 0:
                    raise ModelError(f"{path}: URDF {where} <limit {key}>: {x:g} is negative")
    for el in list(links) + joints:
        for origin in el.iter("origin"):
            where = f"{el.tag} {str(el.get('name'))[:80]!r} <origin>"
            xyz = _numbers(path, f"{where} xyz", origin.get("xyz"), 3)
            _numbers(path, f"{where} rpy", origin.get("rpy"), 3)
            if xyz is not None and max(abs(x) for x in xyz) > MAX_COORD_M:
                raise ModelError(f"{path}: URDF {where} xyz: {max(abs(x) for x in xyz):.3g} m is farther than "
                                 f"{MAX_COORD_M:g} m")
    for mesh in root.iter("mesh"):
        name = mesh.get("filename") or ""
        if name.startswith("package://") or not name:
            continue
        f = (path.parent / name.removeprefix("file://"))
        if f.exists() and not f.is_file():
            raise ModelError(f"{path}: URDF mesh {name[:120]!r} is not a regular file")


MJCF_FILE_TAGS = {"mesh": "meshdir", "skin": "meshdir", "texture": "texturedir", "hfield": "texturedir",
                  "include": None, "model": None}  # elements that name a file, and the compiler dir it is in
MAX_INCLUDES = 100  # files an MJCF's includes may reach (a cycle ends here)


def check_mjcf_files(path: Path) -> None:
    """ModelError with one line where an MJCF (or a file it includes) names a file that exists and
    is not a regular file: MuJoCo would block on a FIFO and read a device without end. Files that
    do not exist, and XML that does not parse, are left to MuJoCo's own message."""
    todo, seen = [Path(path)], set()
    while todo and len(seen) < MAX_INCLUDES:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        try:
            root = ET.parse(f).getroot()
        except (ET.ParseError, OSError, ValueError):
            continue
        dirs = {k: (root.find("compiler").get(k) if root.find("compiler") is not None else None)
                for k in ("meshdir", "texturedir", "assetdir")}
        for el in root.iter():
            if el.tag not in MJCF_FILE_TAGS or not el.get("file"):
                continue
            sub = dirs.get(MJCF_FILE_TAGS[el.tag]) or dirs["assetdir"] or ""
            for cand in {Path(path).parent / sub / el.get("file"), f.parent / el.get("file")}:
                if cand.exists() and not cand.is_file():  # a broken link or a loop: MuJoCo says so
                    raise ModelError(f"{path}: MJCF <{el.tag} file={el.get('file')[:120]!r}> is not a regular file "
                                     "(a folder, FIFO or device)")
                if el.tag in ("include", "model") and cand.is_file():
                    todo.append(cand)
