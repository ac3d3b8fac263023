"""A task's ``[collision]`` table, planar and spatial alike: the clearance the arm keeps from its
bus, itself and the model's other bodies, and which geom pairs that applies to.

    [collision]
    margin_m = 0.05                          # the clearance every pair keeps, m (default 0)
    exclude = [["link1_geom", "link3_geom"]] # pairs not checked, by geom or body name
    pairs = [["link3", "solar_array"]]       # or: only these pairs (geom or body names)
    enabled = true                           # default: on when the model declares collision geoms

The pairs themselves are the model's (rsplan.model.collision.collision_pairs: its geoms'
contype/conaffinity, MuJoCo's parent-child filter, its <exclude> and <pair>); the names are
checked against the model when it is read (the planners' model stage), each unknown one refused
in one line.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

COLLISION_KEYS = {"margin_m", "pairs", "exclude", "enabled"}
MAX_MARGIN_M = 100.0  # a clearance larger than any arm
MAX_NAMED_PAIRS = 10_000


@dataclass(frozen=True)
class CollisionSpec:
    """``[collision]`` as read: ``margin_m`` (m), ``pairs`` (None: every pair the model declares)
    and ``exclude``, each a tuple of (name, name), and ``enabled`` (None: on when the model
    declares collision geoms)."""

    margin_m: float = 0.0
    pairs: tuple[tuple[str, str], ...] | None = None
    exclude: tuple[tuple[str, str], ...] = ()
    enabled: bool | None = None


def _pairs(r, table: dict, key: str) -> tuple[tuple[str, str], ...]:
    full = f"collision.{key}"
    v = table[key]
    if not isinstance(v, list):
        r.fail(full, f"expected a list of [name, name] pairs, got {type(v).__name__}")
    if len(v) > MAX_NAMED_PAIRS:
        r.fail(full, f"{len(v)} pairs: at most {MAX_NAMED_PAIRS}")
    out = []
    for i, p in enumerate(v):
        if (not isinstance(p, list) or len(p) != 2 or not all(isinstance(x, str) and x.strip() for x in p)):
            r.fail(full, f"entry {i + 1}: expected [name, name] (two geom or body names), got {p!r}"[:300])
        out.append((p[0], p[1]))
    return tuple(out)


def collision_table(r, data: dict) -> CollisionSpec:
    """The ``[collision]`` of a task file's ``data`` through its reader ``r``
    (rsplan.tasks.reader.Reader): every bad value one TaskError line naming the key."""
    if "collision" not in data:
        return CollisionSpec()
    t = r.table(data, "collision")
    margin = r.number(t, "collision", "margin_m", default=0.0)
    if margin < 0:
        r.fail("collision.margin_m", f"expected a clearance >= 0 m, got {margin}")
    if margin > MAX_MARGIN_M or not math.isfinite(margin):
        r.fail("collision.margin_m", f"expected at most {MAX_MARGIN_M:g} m, got {margin}")
    enabled = t.get("enabled")
    if enabled is not None and not isinstance(enabled, bool):
        r.fail("collision.enabled", f"expected true or false, got {enabled!r}"[:300])
    pairs = _pairs(r, t, "pairs") if "pairs" in t else None
    exclude = _pairs(r, t, "exclude") if "exclude" in t else ()
    return CollisionSpec(margin_m=margin, pairs=pairs, exclude=exclude, enabled=enabled)
