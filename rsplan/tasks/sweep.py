"""The task file's ``[sweep]`` table: a Monte Carlo campaign over a perturbed plant.

::

    [sweep]
    samples = 200             # executions, each of its own perturbed model and start state
    seed = 7                  # same seed, same draws (sample i draws from SeedSequence(seed, spawn_key=(i,)))
    require_pass_rate = 0.99  # the campaign passes when the pass rate reaches it (exit 0, else 1)

    [sweep.perturb]
    mass_rel = [{body = "link1", uniform = [-0.05, 0.05]}, {body = "link3", uniform = [-0.05, 0.05]}]
    centroid_m = {body = "link2", normal_sd = 0.01}   # x and y of the centroid, each drawn
    payload_kg = {uniform = [0, 2]}                   # a point mass at the end-effector site
    start_joints_offset_deg = {normal_sd = 0.1}       # each joint drawn
    start_base_attitude_offset_deg = {uniform = [-0.1, 0.1]}

What varies (:data:`BODY_KEYS` take ``body = "<name>"``; one table or a list of tables):

- ``mass_rel``: m (1 + x); ``mass_kg``: m + x.
- ``inertia_rel``: each principal moment I_k (1 + x), one draw for all three (the body keeps its
  shape); ``inertia_kgm2``: I_k + x.
- ``centroid_m``: the centroid moved by (x, y) in the body frame, m: two draws (a planar chain:
  a z offset would tip it out of its plane); by (x, y, z), three draws, for a spatial chain
  (rsplan.tasks.spatial).
- ``payload_kg``: a point mass x at the end-effector site (x >= 0).
- ``start_joints_offset_deg``: each joint's start angle offset (one draw per joint);
  ``start_base_attitude_offset_deg``: the base's start attitude offset (a planar chain's only:
  one angle). The plan is made from the
  nominal start; only the executed start moves.

How it varies (one of): ``uniform = [lo, hi]``, ``normal_sd = s`` (with ``mean``, default 0) or
``fixed = x`` (a number, or a list of one value per draw: a replayed sample, see sim.campaign.sweep).

A distribution that can make a mass, a moment of inertia or the payload negative is refused, not
clipped: a normal one on any of them, a uniform one whose low end reaches zero. That needs the
model's masses: :func:`check_against_model` (which also refuses unknown bodies) runs when the
model is read. Every problem is one TaskError line naming the file and the key.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rsplan.core.errors import TaskError
from rsplan.tasks.reader import BODY_KEYS, PERTURB_KEYS, PLAIN_KEYS  # noqa: F401 ([sim.perturb]'s keys, the reader's)
SWEEP_KEYS = ("samples", "seed", "require_pass_rate", "perturb")
DIST_KEYS = ("uniform", "normal_sd", "mean", "fixed")
MAX_SAMPLES = 1_000_000
# Keys that scale or offset a quantity that must stay positive (the mass, the moments of inertia).
POSITIVE = {"mass_rel": "mass", "mass_kg": "mass", "inertia_rel": "inertia", "inertia_kgm2": "inertia",
            "payload_kg": "payload"}


@dataclass(frozen=True)
class Distribution:
    """One perturbation's law: kind "uniform" (lo, hi), "normal" (mean, sd) or "fixed" (values)."""

    kind: str
    params: tuple

    def draw(self, rng: np.random.Generator, k: int) -> np.ndarray:
        """(k,) draws; a fixed law gives its values (one value repeated k times)."""
        if self.kind == "uniform":
            return rng.uniform(self.params[0], self.params[1], k)
        if self.kind == "normal":
            return self.params[0] + self.params[1] * rng.standard_normal(k)
        vals = np.asarray(self.params, float)
        return np.full(k, vals[0]) if len(vals) == 1 else vals

    def bounds(self) -> tuple[float, float]:
        """The smallest and largest value it can give."""
        if self.kind == "uniform":
            return float(self.params[0]), float(self.params[1])
        if self.kind == "normal":
            return (-math.inf, math.inf) if self.params[1] > 0 else (self.params[0], self.params[0])
        return float(min(self.params)), float(max(self.params))


@dataclass(frozen=True)
class Perturbation:
    """``key`` (one of PERTURB_KEYS) of ``body`` (BODY_KEYS only, else None) drawn from ``law``."""

    key: str
    body: str | None
    law: Distribution

    @property
    def label(self) -> str:
        """Its column in the per-sample table: ``mass_rel.link3``, ``payload_kg``."""
        return self.key if self.body is None else f"{self.key}.{self.body}"


@dataclass(frozen=True)
class SweepSpec:
    """The ``[sweep]`` table. ``origin``: the task file, for error lines."""

    samples: int
    seed: int
    require_pass_rate: float
    perturb: tuple[Perturbation, ...]
    origin: str = ""

    def rng(self, index: int) -> np.random.Generator:
        """Sample ``index``'s own generator: the same draws whatever ran before it or beside it."""
        return np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(int(index),)))


def _fail(origin: str, key: str, msg: str):
    raise TaskError(f"{origin}: {key}: {msg}")


def _number(origin: str, key: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        _fail(origin, key, f"expected a finite number, got {v!r}")
    return float(v)


def _law(origin: str, key: str, table) -> Distribution:
    """A distribution table: uniform = [lo, hi] | normal_sd = s (mean) | fixed = x or [x, ...]."""
    if not isinstance(table, dict):
        _fail(origin, key, f"expected a table like {{uniform = [lo, hi]}}, got {table!r}")
    laws = [k for k in ("uniform", "normal_sd", "fixed") if k in table]
    if len(laws) != 1:
        _fail(origin, key, "give exactly one of uniform = [lo, hi], normal_sd = s, fixed = x")
    if "mean" in table and laws[0] != "normal_sd":
        _fail(origin, f"{key}.mean", "a mean goes with normal_sd")
    law = laws[0]
    v = table[law]
    if law == "uniform":
        if not isinstance(v, list) or len(v) != 2:
            _fail(origin, f"{key}.uniform", f"expected [lo, hi], got {v!r}")
        lo, hi = (_number(origin, f"{key}.uniform", x) for x in v)
        if not lo <= hi:
            _fail(origin, f"{key}.uniform", f"expected lo <= hi, got [{lo:g}, {hi:g}]")
        return Distribution("uniform", (lo, hi))
    if law == "normal_sd":
        sd = _number(origin, f"{key}.normal_sd", v)
        if sd < 0:
            _fail(origin, f"{key}.normal_sd", f"expected a standard deviation >= 0, got {sd:g}")
        return Distribution("normal", (_number(origin, f"{key}.mean", table.get("mean", 0.0)), sd))
    vals = v if isinstance(v, list) else [v]
    if not vals:
        _fail(origin, f"{key}.fixed", "expected a number or a non-empty list of numbers")
    return Distribution("fixed", tuple(_number(origin, f"{key}.fixed", x) for x in vals))


def _entries(origin: str, key: str, value) -> list[Perturbation]:
    full = f"sweep.perturb.{key}"
    tables = value if isinstance(value, list) else [value]
    if not tables:
        _fail(origin, full, "an empty list; leave the key out, or give {body = ..., uniform = [lo, hi]}")
    out = []
    for i, t in enumerate(tables):
        where = full if len(tables) == 1 and not isinstance(value, list) else f"{full}[{i}]"
        if not isinstance(t, dict):
            _fail(origin, where, f"expected a table, got {t!r}")
        allowed = set(DIST_KEYS) | ({"body"} if key in BODY_KEYS else set())
        for k in t:
            if k not in allowed:
                _fail(origin, f"{where}.{k}", f"unknown key (expected one of: {', '.join(sorted(allowed))})")
        body = None
        if key in BODY_KEYS:
            body = t.get("body")
            if not isinstance(body, str) or not body:
                _fail(origin, f"{where}.body", f"expected the name of a body of the model, got {body!r}")
        p = Perturbation(key, body, _law(origin, where, {k: v for k, v in t.items() if k != "body"}))
        if any(q.label == p.label for q in out):
            _fail(origin, where, f"{p.label} is perturbed twice; give one law per body and key")
        out.append(p)
    return out


def _head(origin: str, table: dict) -> tuple[int, int, float]:
    samples = table.get("samples", 100)
    if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_SAMPLES:
        _fail(origin, "sweep.samples", f"expected a whole number of samples in [1, {MAX_SAMPLES}], got {samples!r}")
    seed = table.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        _fail(origin, "sweep.seed", f"expected a whole number >= 0, got {seed!r}")
    rate = _number(origin, "sweep.require_pass_rate", table.get("require_pass_rate", 1.0))
    if not 0.0 <= rate <= 1.0:
        _fail(origin, "sweep.require_pass_rate", f"expected a fraction in [0, 1], got {rate:g}")
    return samples, seed, rate


def parse_sweep(table, origin: str) -> SweepSpec | None:
    """The ``[sweep]`` table of a task file (None when it has none); TaskError with one line."""
    if table is None:
        return None
    if not isinstance(table, dict):
        _fail(origin, "sweep", f"expected a table [sweep], got {type(table).__name__}")
    for k in table:
        if k not in SWEEP_KEYS:
            _fail(origin, f"sweep.{k}", f"unknown key (expected one of: {', '.join(sorted(SWEEP_KEYS))})")
    samples, seed, rate = _head(origin, table)
    perturb = table.get("perturb", {})
    if not isinstance(perturb, dict):
        _fail(origin, "sweep.perturb", f"expected a table [sweep.perturb], got {type(perturb).__name__}")
    out: list[Perturbation] = []
    for key in perturb:
        if key not in PERTURB_KEYS:
            _fail(origin, f"sweep.perturb.{key}", f"unknown key (expected one of: {', '.join(PERTURB_KEYS)})")
    for key in PERTURB_KEYS:  # a fixed order: the draws do not depend on the file's order of keys
        if key in perturb:
            out.extend(_entries(origin, key, perturb[key]))
    for p in out:
        if p.key == "payload_kg" and p.law.bounds()[0] < 0:
            _fail(origin, "sweep.perturb.payload_kg", f"the payload can be negative ({_law_words(p.law)}); "
                  "give a law of values >= 0 (a normal one is never bounded)")
    return SweepSpec(samples=samples, seed=seed, require_pass_rate=rate, perturb=tuple(out), origin=origin)


def _law_words(law: Distribution) -> str:
    if law.kind == "uniform":
        return f"uniform [{law.params[0]:g}, {law.params[1]:g}]"
    if law.kind == "normal":
        return f"normal, mean {law.params[0]:g}, sd {law.params[1]:g}"
    return f"fixed {', '.join(f'{x:g}' for x in law.params)}"


def _lowest(p: Perturbation, value: float) -> float:
    """The smallest quantity (mass or moment) the law can make of ``value``."""
    lo = p.law.bounds()[0]
    return value * (1.0 + lo) if p.key.endswith("_rel") else value + lo


def check_against_model(spec: SweepSpec, model, n_joints: int, centroid_axes: int = 2) -> None:
    """Refuse perturbations of bodies the compiled ``model`` does not have, laws that can make a
    mass or a principal moment of inertia zero or negative, and fixed start offsets of the wrong
    length (``n_joints``); TaskError with one line naming the file and the key."""
    import mujoco

    for p in spec.perturb:
        key = f"sweep.perturb.{p.key}"
        if p.body is not None:
            bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, p.body)
            if bid <= 0:  # 0 is the world
                _fail(spec.origin, key, f"no body named {p.body!r} in the model")
            if p.key in POSITIVE:
                values = [float(model.body_mass[bid])] if p.key.startswith("mass") else list(model.body_inertia[bid])
                low = min(_lowest(p, v) for v in values)
                if not low > 0:
                    _fail(spec.origin, key, f"{p.label}: {_law_words(p.law)} can make its {POSITIVE[p.key]} "
                          f"{low:.4g} (<= 0); narrow the law (it is refused, not clipped)")
        want = {"centroid_m": centroid_axes, "start_joints_offset_deg": n_joints}.get(p.key, 1)
        if p.law.kind == "fixed" and len(p.law.params) not in (1, want):
            _fail(spec.origin, key, f"fixed: expected 1 or {want} values, got {len(p.law.params)}")


def draws(spec: SweepSpec, index: int, n_joints: int, centroid_axes: int = 2) -> dict[str, np.ndarray]:
    """Sample ``index``'s values, label -> (k,) array: k = ``centroid_axes`` for a centroid (2
    planar, 3 spatial), ``n_joints`` for the start joints, else 1. Drawn in the fixed order of
    ``spec.perturb``."""
    rng = spec.rng(index)
    sizes = {"centroid_m": centroid_axes, "start_joints_offset_deg": n_joints}
    return {p.label: p.law.draw(rng, sizes.get(p.key, 1)) for p in spec.perturb}
