"""The collision margin as a constraint of the hold planner's optimisation, planar and spatial.

The hold planner (rsplan.hold.paths, rsplan.hold.spatial_paths) chooses the sine coefficients b of
a joint path theta(sigma) = theta_s + (theta_g - theta_s) sigma + sum_k b_k sin(k pi sigma). Here
the task's geom pairs (rsplan.planners.collision_stage.collision_set) become inequality rows of
that optimisation: along the path every pair keeps at least the margin.

**In the base's frame.** A pair of two of the chain's bodies (the bus, with every part fused into
it, and the links) keeps a relative pose that depends on the joint angles alone: the base's
attitude and position move both geoms alike. So the clearance is measured with the base at the
origin and unturned, as a function of theta only, and the attitude (which the optimiser
constrains separately) does not enter. A pair with a body fixed to the world (a target) depends
on where the base is; it is left out of the constraint (:attr:`HoldClearance.skipped`) and
checked, with every other pair, by the plan's final certification of the timed trajectory.

**The distances.** A planar chain's pairs whose geoms are shapes of the plane are measured by
rsplan.planar.clearance.distances (segments, discs and rectangles in the base's plane, exact
where the heights overlap and a lower bound otherwise; for any number of joints); every other
pair (and every pair of a spatial chain) by MuJoCo's mj_geomDistance after mj_kinematics, through
rsplan.model.collision.clearances, capped at the margin plus :data:`CAP_M` (a capped distance is
a lower bound, which keeps the constraint sound). Their derivatives in theta are forward
differences of :data:`STEP_RAD` per joint (n + 1 evaluations a point); the derivative in b follows
exactly, since theta is linear in b (d theta_j(sigma_i) / d b_kj = sin(k pi sigma_i)).

**Between the points** (:class:`Rows`). The path is measured at ``points + 1`` positions
sigma_i = i / points, and each segment between two of them is held by the certificate of
rsplan.model.collision (MotionBound, segment_lower_bounds): with B the bound on how far any point
of one geom moves relative to the other for the joint changes |theta(sigma_{i+1}) -
theta(sigma_i)| (the hinges' lever arms only: in the base's frame the base does not move), the
clearance on the chord between the two configurations is at least min(d_i, d_{i+1}, (d_i +
d_{i+1} - B) / 2). The sine path departs from that chord by at most h^2 / 8 max |theta_j''| in
each joint (h = 1 / points), and max |theta_j''| <= sum_k (k pi)^2 |b_kj|; the same lever arms
turn that into a distance, subtracted too. So a row >= 0 keeps the margin along the whole joint
path, as far as the distances at the points are right (the plane's are exact or a lower bound;
MuJoCo's to its collider's tolerance). The departure term is 0.3 to 1.5 mm on the tests' paths;
the chord term (B / 2 at most) is most of why the paths found keep more than the margin (5 mm more
for the coplanar arm, 21 mm for the spatial arm of the tests). The
plan's final certification of the timed trajectory (4 configurations per sample interval, the
motion bound between them, bisected where it fails: rsplan.planners.collision_stage.
check_trajectory) stays the last word, for every pair, and the hold stage checks the path found
at :data:`CHECK_POINTS` points before it takes it.

**The rows.** The segments are split into :data:`WINDOWS` windows along the path; each window is
one row, the soft minimum -log(sum exp(-s g)) / s over its segments and pairs of g = lower bound -
margin, which lies below the true minimum (so a row >= 0 keeps every segment of the window), by
at most log(count) / s (s = :data:`SHARPNESS`: 5 mm for 150 segment-pair terms in a window). A
few rows keep SLSQP's subproblem small (its work grows with the rows; the spatial planner's joint
ranges are a soft minimum for the same reason).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.model.collision import body_roles, clearances, motion_bound

STEP_RAD = 1e-7  # forward differences of the distances in theta
CAP_M = 1.0  # m above the margin: mj_geomDistance's distmax (a pair farther apart reads this)
WINDOWS = 16  # rows along the path
SHARPNESS = 1000.0  # 1/m: the soft minimum of a window
PLANAR_POINTS = 256  # segments along a planar path (the distances in the plane are cheap)
SPATIAL_POINTS = 64  # along a spatial one (each configuration is n + 1 mj_kinematics and a call a pair)
CHECK_POINTS = 2001  # the path found, checked point by point (rsplan.hold.paths.CHECK_SAMPLES)


@dataclass(frozen=True)
class HoldClearance:
    """The pairs the hold planner keeps clear, as functions of the joint angles.

    Attributes:
      labels: the pairs measured ("geom / geom"), in the columns' order.
      margin_m: the clearance each must keep, m.
      coefficients: (npairs, n) the motion bound's lever arms of the hinges, m/rad
        (rsplan.model.collision.MotionBound; the base's columns are not needed in its own frame).
      measure: theta (k, n) -> (k, npairs) signed distances, m, in the base's frame.
      skipped: (label, why) of the pairs left to the final certification.
      points: segments along the path in the optimisation (:class:`Rows`).
    """

    labels: tuple[str, ...]
    margin_m: float
    coefficients: np.ndarray
    measure: object
    skipped: tuple[tuple[str, str], ...] = ()
    points: int = SPATIAL_POINTS

    def at(self, theta) -> np.ndarray:
        """(k, npairs) the distances at joint angles ``theta`` (k, n)."""
        return self.measure(np.atleast_2d(np.asarray(theta, float)))

    def with_gradient(self, theta) -> tuple[np.ndarray, np.ndarray]:
        """(distances (k, npairs), their derivatives in theta (k, npairs, n)) by forward differences."""
        theta = np.atleast_2d(np.asarray(theta, float))
        k, n = theta.shape
        stack = np.concatenate([theta] + [theta + STEP_RAD * np.eye(n)[j] for j in range(n)])
        d = self.at(stack).reshape(n + 1, k, -1)
        return d[0], np.moveaxis((d[1:] - d[0]) / STEP_RAD, 0, -1)

    def least(self, theta) -> tuple[float, str, int]:
        """(least distance m, its pair's label, the row of ``theta`` (k, n) where it is)."""
        d = self.at(theta)
        i, j = np.unravel_index(int(np.argmin(d)), d.shape)
        return float(d[i, j]), self.labels[j], int(i)

    def report(self) -> dict:
        return {"pairs": list(self.labels), "margin_m": self.margin_m, "segments": self.points,
                "windows": WINDOWS, "left_to_the_final_check": [{"pair": p, "why": w} for p, w in self.skipped]}


def _base_frame_qpos(model, motion, theta) -> np.ndarray:
    """(k, nq) configurations with the chain's hinges at ``theta`` (k, n) and the base at the origin,
    unturned (its free joint at [0 0 0 1 0 0 0], or its slides and hinge at 0); other joints at qpos0."""
    theta = np.atleast_2d(theta)
    q = np.tile(np.asarray(model.qpos0, float), (len(theta), 1))
    for kind, adr, _ in motion.base_joints:
        if kind == "free":
            q[:, adr:adr + 7] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
        else:
            q[:, adr] = 0.0
    q[:, motion.joint_qpos] = theta
    return q


def _by_mujoco(model, chain_names, pairs, margin: float):
    """measure(theta) of ``pairs`` by mj_geomDistance in the base's frame, and their lever arms."""
    import mujoco

    motion = motion_bound(model, tuple(chain_names), pairs)
    data = mujoco.MjData(model)
    cap = float(margin) + CAP_M

    def measure(theta):
        return clearances(model, pairs, _base_frame_qpos(model, motion, theta), cap, data=data)

    return measure, motion.coefficients[:, 2:]


def _partition(model, chain_names, pairs):
    """(pairs in the base's frame, (label, why) of those with a body fixed to the world)."""
    roles = body_roles(model, tuple(chain_names), pairs=pairs)
    kept, out = [], []
    for p in pairs:
        if roles.world_fixed and {p.body1, p.body2} & set(roles.world_fixed):
            out.append((p.label, "a body fixed to the world: its clearance depends on where the base is"))
        else:
            kept.append(p)
    return kept, out


def spatial_clearance(model, chain_names, cset) -> HoldClearance | None:
    """The :class:`HoldClearance` of ``cset`` (rsplan.model.collision.CollisionSet) on the chain
    ``chain_names`` (base first), every pair by mj_geomDistance; None when no pair is measured."""
    kept, skipped = _partition(model, chain_names, cset.pairs)
    if not kept:
        return None
    measure, coef = _by_mujoco(model, chain_names, kept, cset.margin_m)
    return HoldClearance(tuple(p.label for p in kept), float(cset.margin_m), coef, measure, tuple(skipped),
                         SPATIAL_POINTS)


def _heights_meet(model, pairs) -> list[bool]:
    """Per pair: each geom's middle height lies inside the other's z-extent (at qpos0, from the
    bounding boxes; a planar chain keeps every geom's heights), where the distance in the plane is
    the 3-D one (rsplan.planar.clearance); elsewhere it is only a lower bound."""
    import mujoco

    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)

    def extent(g):
        c, h = model.geom_aabb[g][:3], model.geom_aabb[g][3:]
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h + c
        z = data.geom_xpos[g][2] + corners @ np.asarray(data.geom_xmat[g]).reshape(3, 3)[2]
        return float(z.min()), float(z.max())

    out = []
    for p in pairs:
        (a0, a1), (b0, b1) = extent(p.geom1), extent(p.geom2)
        out.append(b0 <= 0.5 * (a0 + a1) <= b1 and a0 <= 0.5 * (b0 + b1) <= a1)
    return out


def planar_clearance(model, chain, cset) -> HoldClearance | None:
    """The :class:`HoldClearance` of ``cset`` on a planar ``chain`` (rsplan.planar.chain.Chain):
    the pairs whose geoms are shapes of the plane and whose heights meet (:func:`_heights_meet`) by
    rsplan.planar.clearance, exact there; the others of the base's frame by mj_geomDistance (a pair
    that only partly overlaps in height would read too close in the plane, and a margin that keeps
    two layers' pair from being ruled out would refuse paths that are clear); None when no pair
    is measured."""
    from rsplan.planar.clearance import distances, planar_pairs

    kept, skipped = _partition(model, chain.body_names, cset.pairs)
    if not kept:
        return None
    meet = _heights_meet(model, kept)
    pp = planar_pairs(model, chain, [p for p, ok in zip(kept, meet) if ok])
    flat = [p for p in kept if p.label in pp.labels]
    rest = [p for p in kept if p.label not in pp.labels]
    parts, coefs = [], []
    if flat:
        parts.append(lambda theta: distances(pp, theta))
        coefs.append(motion_bound(model, tuple(chain.body_names), flat).coefficients[:, 2:])
    if rest:
        m, c = _by_mujoco(model, chain.body_names, rest, cset.margin_m)
        parts.append(m)
        coefs.append(c)

    def measure(theta):
        return np.concatenate([f(theta) for f in parts], axis=1)

    labels = tuple(p.label for p in flat) + tuple(p.label for p in rest)
    return HoldClearance(labels, float(cset.margin_m), np.concatenate(coefs), measure, tuple(skipped),
                         PLANAR_POINTS)


class Rows:
    """The clearance rows of one optimisation (the module docstring): ``value(b)`` (WINDOWS,),
    ``jacobian(b)`` (WINDOWS, K n), each evaluated once per b; ``binding(b)`` the least segment
    bound less the margin, m, and its pair."""

    def __init__(self, clr: HoldClearance, theta_s, theta_g, harmonics: int):
        self.clr, self.K = clr, int(harmonics)
        sig = np.linspace(0.0, 1.0, clr.points + 1)
        self.S = np.sin(np.outer(sig, np.arange(1, self.K + 1) * np.pi))  # (m + 1, K)
        self.base = np.asarray(theta_s, float) + np.outer(sig, np.asarray(theta_g, float) - np.asarray(theta_s, float))
        self.n = self.base.shape[1]
        self.windows = np.array_split(np.arange(clr.points), min(WINDOWS, clr.points))
        # |theta_j''| <= sum_k (k pi)^2 |b_kj|, and a C2 path departs from its chord over a segment of
        # length h by at most h^2 / 8 max |theta''|
        self.arc_factor = (np.arange(1, self.K + 1) * np.pi) ** 2 / (8.0 * clr.points ** 2)
        self.key, self.val = None, None

    def _theta(self, b) -> np.ndarray:
        return self.base + self.S @ np.asarray(b, float).reshape(self.K, self.n)

    def _lower(self, b, grad: bool):
        """(g (m, npairs): each segment's lower bound less the margin, its gradient (m, npairs, K n) or None)."""
        key = np.asarray(b, float).tobytes()
        if key == self.key and (not grad or self.val[1] is not None):
            return self.val
        th = self._theta(b)
        if grad:
            d, D = self.clr.with_gradient(th)
        else:
            d, D = self.clr.at(th), None
        step = np.diff(th, axis=0)  # (m, n)
        B = np.abs(step) @ self.clr.coefficients.T  # (m, npairs)
        half = 0.5 * (d[:-1] + d[1:] - B)
        coef = np.asarray(b, float).reshape(self.K, self.n)
        arc = self.arc_factor[:, None] * np.abs(coef)  # (K, n): the sine path's departure from its chords
        g = np.minimum(half, np.minimum(d[:-1], d[1:])) - self.clr.margin_m - (self.clr.coefficients @ arc.sum(0))
        G = None
        if grad:
            P = np.einsum("ipj,ik->ipkj", D, self.S).reshape(len(th), d.shape[1], -1)  # d d_i / d b
            dS = np.diff(self.S, axis=0)  # (m, K)
            dB = np.einsum("pj,ij,ik->ipkj", self.clr.coefficients, np.sign(step), dS)
            dB = dB.reshape(len(step), d.shape[1], -1)
            which = np.where(half <= np.minimum(d[:-1], d[1:]), 0, np.where(d[:-1] <= d[1:], 1, 2))[..., None]
            G = np.where(which == 0, 0.5 * (P[:-1] + P[1:] - dB), np.where(which == 1, P[:-1], P[1:]))
            dArc = np.einsum("pj,kj->pkj", self.clr.coefficients, self.arc_factor[:, None] * np.sign(coef))
            G = G - dArc.reshape(1, d.shape[1], -1)
        self.key, self.val = key, (g, G)
        return self.val

    def _soft(self, b, grad: bool):
        g, G = self._lower(b, grad)
        vals, grads = [], []
        for w in self.windows:
            x = -SHARPNESS * g[w].reshape(-1)
            top = x.max()
            e = np.exp(x - top)
            vals.append(-(top + np.log(e.sum())) / SHARPNESS)
            if grad:
                grads.append((e / e.sum()) @ G[w].reshape(len(x), -1))
        return np.array(vals), (np.array(grads) if grad else None)

    def value(self, b) -> np.ndarray:
        return self._soft(b, False)[0]

    def jacobian(self, b) -> np.ndarray:
        return self._soft(b, True)[1]

    def binding(self, b) -> tuple[float, str]:
        """(the least segment bound less the margin, m, over the whole path; its pair's label)."""
        g, _ = self._lower(b, False)
        i, j = np.unravel_index(int(np.argmin(g)), g.shape)
        return float(g[i, j]), self.clr.labels[j]

    def constraint(self) -> dict:
        """SLSQP's inequality of the rows."""
        return {"type": "ineq", "fun": self.value, "jac": self.jacobian}


# --- the stages' questions: the ends, the path found, and what a refusal says ------------------------


def end_problem(clr: HoldClearance | None, theta, what: str) -> str:
    """Why the configuration ``theta`` (n,) cannot be an end of a path that keeps the margin ("" when
    it can): ``what`` names it ("the start's configuration")."""
    if clr is None:
        return ""
    d, pair, _ = clr.least(np.asarray(theta, float)[None])
    if d >= clr.margin_m:
        return ""
    return f"{what} brings {pair} within the margin {clr.margin_m:g} m (clearance {d:.4f} m)"


def path_problem(clr: HoldClearance | None, theta) -> str:
    """Why a path through the configurations ``theta`` (k, n) (the hold stage's :data:`CHECK_POINTS`)
    is not taken for its clearance ("" when every one keeps the margin)."""
    if clr is None:
        return ""
    d, pair, i = clr.least(theta)
    if d >= clr.margin_m:
        return ""
    return (f"brings {pair} within the margin {clr.margin_m:g} m (clearance {d:.4f} m at sigma = "
            f"{i / max(len(theta) - 1, 1):.3f})")


def blocked_by(res, ok: bool, message: str = "") -> tuple[str | None, bool]:
    """(the pair whose margin an attempt ended below, or None; whether that alone stopped it). An
    optimisation ends below it when its least segment bound is under the margin
    (``res["clearance"]`` of rsplan.hold.paths.optimise), alone when it met every other constraint
    (the final attitude, the band, the joint ranges); a converged one whose check found the path
    within the margin (``message`` from :func:`path_problem`) is stopped by that alone."""
    if message.startswith("brings "):
        return message.split(" within the margin")[0].removeprefix("brings "), True
    info = res.get("clearance") if hasattr(res, "get") else None
    if ok or info is None or info[0] >= 0:
        return None, False
    return info[1], bool(info[2])


def refusal(summary: str, blocked: list, margin_m: float, spent: str) -> tuple[bool, str]:
    """(whether the margin is the refusal's reason, its detail) when no attempt was taken.
    ``blocked``: each attempt's :func:`blocked_by`. When the margin alone stopped every attempt, the
    reason is the collision (rsplan.core.outcome.REASON_COLLISION, a search result): the optimiser
    met every other constraint, and no path it found keeps the pair clear. Otherwise it is the hold
    planner's, naming the pairs whose margin attempts ended below, alone or with other constraints
    (then no one of them is the cause)."""
    hit = [p for p, _ in blocked if p is not None]
    pairs = ", ".join(dict.fromkeys(hit))
    if blocked and all(p is not None and alone for p, alone in blocked):
        return True, (f"{summary} found no path that keeps {pairs} outside the margin {margin_m:g} m{spent}: every "
                      "optimisation met the final attitude, the base band and the joint ranges but not the "
                      "clearance; not a proof that none exists")
    tail = f"; {len(hit)} of {len(blocked)} ended within the collision margin ({pairs})" if hit else ""
    return False, f"{summary} found none{spent}{tail}: not a proof that none exists"
