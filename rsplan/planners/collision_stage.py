"""The planners' collision stage, planar and spatial alike: which geom pairs a plan keeps clear
(the model's own collision geometry and the task's ``[collision]``), and whether a planned
trajectory keeps them clear along its whole length.

**The pairs** (:func:`collision_set`): rsplan.model.collision.collision_pairs on the model as its
file declares it, narrowed by ``pairs`` / ``exclude``. Every body in a pair must be the chain's or
an obstacle fixed to the bus or the world (rsplan.model.collision.body_roles); an obstacle on a
link is refused. For a planar chain a pair is ruled out by a proof when the two geoms' heights
never come within the margin: every motion of a planar chain is a turn about z and a shift in the
plane, so each geom's z-extent in the base frame is fixed (at qpos0, from its bounding box).

**The check** (:func:`check_trajectory`): the trajectory's configurations (the plan's joint
angles and predicted base attitude, the system's centre of mass at the origin, as the run
starts) at :data:`SUBSTEPS` times the plan's own sample rate; the clearance of every pair at each
(mj_geomDistance), and between two consecutive ones the motion bound of
rsplan.model.collision.MotionBound, which certifies the chord between them (bisected where it
does not). The samples are that close so that the chord is the trajectory to far below any
margin (the joint angles' change over one sub-step is at most |theta_dot|max dt, 3e-4 rad on the
paper task). Every pair's least clearance, where and when, and the first time below the margin.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.core.errors import ModelError, TaskError
from rsplan.model.collision import CollisionSet, GeomPair, body_roles, certify_path, chain_qpos, collision_pairs, motion_bound

SUBSTEPS = 4  # configurations checked per sample interval of the plan


def _z_extent(model, data, g: int) -> tuple[float, float]:
    """(lo, hi) of geom ``g``'s world z at the configuration in ``data`` (its bounding box's corners)."""
    c, h = model.geom_aabb[g][:3], model.geom_aabb[g][3:]
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h + c
    z = data.geom_xpos[g][2] + corners @ np.asarray(data.geom_xmat[g]).reshape(3, 3)[2]
    return float(z.min()), float(z.max())


def _planar_ruled_out(model, pairs, margin: float) -> tuple[list[GeomPair], list[tuple[str, str]]]:
    """(pairs kept, (label, why) of the pairs whose heights never come within ``margin``)."""
    import mujoco

    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    kept, out = [], []
    for p in pairs:
        (a0, a1), (b0, b1) = _z_extent(model, data, p.geom1), _z_extent(model, data, p.geom2)
        gap = max(b0 - a1, a0 - b1)
        if gap > margin:
            out.append((p.label, f"heights z in [{a0:.3f}, {a1:.3f}] and [{b0:.3f}, {b1:.3f}] m never meet in the "
                                 f"plane of a planar chain ({gap:.3f} m apart)"))
        else:
            kept.append(p)
    return kept, out


def fused_bodies(conversions) -> dict[str, str]:
    """Body name -> the body it was fused into, from a robot's conversions
    (rsplan.model.robot.fuse_static_bodies' lines)."""
    out = {}
    for line in conversions or ():
        head, sep, names = line.partition("): ")
        if sep and head.startswith("bodies without a joint fused into '"):
            host = head.split("'")[1]
            out.update({n.strip(): host for n in names.split(",")})
    return out


def _fused_problem(spec, chain_names, fused: dict) -> str | None:
    """A ``pairs``/``exclude`` name that is a body fused into another: on a link, an obstacle
    attached to the chain (it moves with the arm); on the base, its geoms carry on under their
    own names."""
    for name in {x for p in (spec.pairs or ()) + tuple(spec.exclude) for x in p}:
        host = fused.get(name)
        if host is None:
            continue
        if host in tuple(chain_names)[1:]:
            return (f"'{name}' is fixed to '{host}', a link of the arm: it moves with the arm (its geoms are "
                    f"'{host}''s), it is no obstacle on the bus or the world")
        return f"'{name}' is fixed to '{host}' and was fused into it: name its geoms instead"
    return None


def collision_set(model, chain_names, spec, source: str, *, planar: bool, fused: dict | None = None) -> CollisionSet:
    """The pairs a plan keeps clear (the module docstring). ``spec``: the task's
    rsplan.tasks.collision.CollisionSpec; ``chain_names``: the chain's bodies, base first;
    ``fused``: the bodies the model's reading fused into others (:func:`fused_bodies`). TaskError
    for a name in ``pairs``/``exclude`` the model does not have; ModelError for an obstacle
    attached to a link."""
    if spec.enabled is False:
        return CollisionSet((), float(spec.margin_m), (), enabled=False)
    problem = _fused_problem(spec, chain_names, fused or {})
    if problem is not None:
        raise ModelError(f"{source}: collision: {problem}")
    try:
        pairs = collision_pairs(model, pairs=spec.pairs, exclude=spec.exclude or None)
    except TaskError as exc:
        raise TaskError(f"{source}: collision: {exc}") from None
    if not pairs:
        return CollisionSet((), float(spec.margin_m))
    try:
        body_roles(model, tuple(chain_names), pairs=pairs)
    except ModelError as exc:
        raise ModelError(f"{source}: collision: {exc}") from None
    ruled: list[tuple[str, str]] = []
    if planar:
        pairs, ruled = _planar_ruled_out(model, pairs, float(spec.margin_m))
    return CollisionSet(tuple(pairs), float(spec.margin_m), tuple(ruled))


@dataclass(frozen=True)
class PathClearance:
    """What :func:`check_trajectory` found along a planned trajectory.

    Attributes:
      min_m, pair, t_s: the least clearance over every pair and time, its pair's label and time.
      by_pair: label -> least clearance of that pair, m.
      certified: every point between the checked configurations keeps the margin (the bound).
      first_below_t_s, first_below_pair: the first time a pair is below the margin (None: never).
      configurations: how many configurations were checked (the bisection's included).
      below_t_s: every checked time below the margin (the bisection's, inside segments, included).
    """

    min_m: float
    pair: str
    t_s: float
    by_pair: dict
    certified: bool
    first_below_t_s: float | None
    first_below_pair: str | None
    configurations: int
    below_t_s: tuple = ()

    @property
    def clear(self) -> bool:
        """Nothing below the margin, sampled or between the samples."""
        return self.certified and self.first_below_t_s is None

    def report(self) -> dict:
        return {"min_clearance_m": self.min_m, "pair": self.pair, "t_s": self.t_s,
                "clearance_m_by_pair": dict(self.by_pair), "certified": self.certified,
                "first_below_margin_t_s": self.first_below_t_s, "first_below_margin_pair": self.first_below_pair,
                "configurations_checked": self.configurations}


def check_times(duration_s: float, interval_s: float) -> np.ndarray:
    """The check's times: :data:`SUBSTEPS` per ``interval_s`` over [0, duration_s], both ends in."""
    n = max(2, int(np.ceil(duration_s / interval_s * SUBSTEPS - 1e-9)) + 1)
    return np.linspace(0.0, float(duration_s), n)


def check_trajectory(model, chain_names, cset: CollisionSet, t, theta, base_quat) -> PathClearance:
    """The clearance of ``cset``'s pairs along configurations (joints ``theta`` (k, n) rad, base
    attitude ``base_quat`` (k, 4) wxyz) at times ``t`` (k,), certified between them (the module
    docstring); ``cset`` must have pairs."""
    import mujoco

    from rsplan.model.collision import clearances

    qpos = chain_qpos(model, tuple(chain_names), theta, base_quat)
    motion = motion_bound(model, tuple(chain_names), cset.pairs)
    data = mujoco.MjData(model)
    cert = certify_path(model, motion, qpos, cset.margin_m, data=data)
    bound = motion.bound(qpos[:-1], qpos[1:])
    d = clearances(model, cset.pairs, qpos, cset.margin_m + (float(bound.max()) if bound.size else 0.0) + 1.0,
                   data=data)
    k, j = np.unravel_index(int(np.argmin(d)), d.shape)
    labels = [p.label for p in cset.pairs]
    below = np.flatnonzero(d.min(axis=1) < cset.margin_m)
    first, first_pair = (None, None)
    t = np.asarray(t, float)
    inside = [float(t[seg] + s * (t[seg + 1] - t[seg])) for seg, s, _, _ in cert.violations]
    below_t = tuple(sorted([float(x) for x in t[below]] + inside))
    if below.size:
        first, first_pair = float(t[below[0]]), labels[int(np.argmin(d[below[0]]))]
    elif cert.violations:
        seg, s, _, pj = cert.violations[0]
        first, first_pair = float(t[seg] + s * (t[seg + 1] - t[seg])), labels[pj]
    return PathClearance(min_m=float(d[k, j]), pair=labels[j], t_s=float(t[k]),
                         by_pair={lab: float(v) for lab, v in zip(labels, d.min(axis=0))},
                         certified=bool(cert.certified), first_below_t_s=first, first_below_pair=first_pair,
                         configurations=int(cert.evaluations), below_t_s=below_t)

