"""The clearance of a planar chain's geom pairs in its plane, batched over configurations: what
removes the cells where the arm would collide (:func:`prune_collisions`, beside the joint ranges'
pruning of rsplan.planar.limits).

A planar chain moves in its plane: every geom keeps its height, and the geoms of a pair whose
heights overlap (rsplan.planners.collision_stage rules out the others) meet, if at all, in the
plane. Each geom is then a shape of the plane, read from the compiled model (its type, size and
pose in its body; nothing described twice):

- a capsule lying in the plane: a segment and a radius; a sphere, or a capsule or cylinder
  standing along z: a point and a radius;
- a box turned about z only, or a cylinder lying in the plane: a rectangle (four corners).

The distance in the plane is the 3-D one where each shape's middle height lies inside the other's
heights (the closest points then share a height: a capsule lying at its height against an upright
prism that spans it); where the two only partly overlap in height it is a lower bound (seen from
above, distances only shrink), so a cell is never kept whose configuration collides.

The relative geometry of the chain's bodies depends on the joint angles alone, not on the base's
attitude or position, so every distance is computed in the base's frame from theta. Distances:
between segments (a point is a segment of length zero) the least of the four end-to-segment
distances unless they cross, minus the radii; a rectangle is its four edges and its inside.
tests/unit/planar/test_clearance.py compares them with MuJoCo's mj_geomDistance.

A pair with any other shape (a mesh, an ellipsoid, a box tilted out of the plane) is left to the
path's certification (rsplan.planners.collision_stage), which asks MuJoCo.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.core import rotation


@dataclass(frozen=True)
class Shape:
    """One geom in the plane, in its body's frame: ``kind`` "round" (points (2, 2), a segment, and
    ``radius``) or "rect" (points (4, 2), its corners, radius 0); ``body`` the chain index (0 the
    base, k link k)."""

    kind: str
    points: np.ndarray
    radius: float
    body: int


def _matrix(q) -> np.ndarray:
    """The rotation matrix of a unit quaternion (w, x, y, z)."""
    return np.stack([rotation.rotate(q, e) for e in np.eye(3)], axis=-1)


def _shape(model, g: int, body: int) -> Shape | None:
    import mujoco

    T = mujoco.mjtGeom
    t, size = int(model.geom_type[g]), np.asarray(model.geom_size[g], float)
    R = _matrix(np.asarray(model.geom_quat[g], float))
    c = np.asarray(model.geom_pos[g], float)
    axis = R[:, 2]
    flat, upright = abs(axis[2]) < 1e-9, abs(abs(axis[2]) - 1) < 1e-9
    if t == T.mjGEOM_SPHERE or (t in (T.mjGEOM_CAPSULE, T.mjGEOM_CYLINDER) and upright):
        return Shape("round", np.array([c[:2], c[:2]]), float(size[0]), body)
    if t == T.mjGEOM_CAPSULE and flat:
        return Shape("round", np.array([(c - size[1] * axis)[:2], (c + size[1] * axis)[:2]]), float(size[0]), body)
    if t == T.mjGEOM_BOX and upright:
        ex, ey = R[:2, 0] * size[0], R[:2, 1] * size[1]
        return Shape("rect", np.array([c[:2] + sx * ex + sy * ey for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]),
                     0.0, body)
    if t == T.mjGEOM_CYLINDER and flat:
        side = np.array([-axis[1], axis[0]]) / max(np.hypot(axis[0], axis[1]), 1e-300)
        ex, ey = axis[:2] * size[1], side * size[0]
        return Shape("rect", np.array([c[:2] + sx * ex + sy * ey for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]),
                     0.0, body)
    return None


@dataclass(frozen=True)
class PlanarPairs:
    """The pairs this module measures: ``shapes`` (a, b) per pair, in ``labels``' order; the chain's
    frames (:func:`body_frames`); ``skipped``: labels of the pairs left to the certification."""

    shapes: tuple[tuple[Shape, Shape], ...]
    labels: tuple[str, ...]
    offsets: np.ndarray  # (n + 1, 2): each body's origin in its parent's frame (base: 0)
    yaws: np.ndarray  # (n + 1,): each body's fixed turn about z in its parent's frame
    joint_pos: np.ndarray  # (n + 1, 2): each link's joint anchor in its own frame
    signs: np.ndarray  # (n,): the hinges' sense about the base's z
    skipped: tuple[str, ...] = ()


def planar_pairs(model, chain, pairs) -> PlanarPairs:
    """The shapes of ``pairs`` (rsplan.model.collision.GeomPair) on a planar ``chain``
    (rsplan.planar.chain.Chain): the pairs between two of the chain's bodies (the base and its
    links; a base appendage fused into the base counts as the base)."""
    import mujoco

    ids = [int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b)) for b in chain.body_names]
    where = {b: k for k, b in enumerate(ids)}
    shapes, labels, skipped = [], [], []
    for p in pairs:
        ba, bb = int(model.geom_bodyid[p.geom1]), int(model.geom_bodyid[p.geom2])
        sa = _shape(model, p.geom1, where[ba]) if ba in where else None
        sb = _shape(model, p.geom2, where[bb]) if bb in where else None
        if sa is None or sb is None:
            skipped.append(p.label)
            continue
        shapes.append((sa, sb))
        labels.append(p.label)
    offsets = np.array([[0.0, 0.0]] + [np.asarray(model.body_pos[b], float)[:2] for b in ids[1:]])
    yaws = np.array([0.0] + [float(rotation.yaw_of(np.asarray(model.body_quat[b], float))) for b in ids[1:]])
    jpos = np.zeros((len(ids), 2))
    for k, b in enumerate(ids[1:], start=1):
        jpos[k] = np.asarray(model.jnt_pos[int(model.body_jntadr[b])], float)[:2]
    return PlanarPairs(tuple(shapes), tuple(labels), offsets, yaws, jpos, np.asarray(chain.signs, float),
                       tuple(skipped))


def body_frames(pp: PlanarPairs, theta) -> tuple[np.ndarray, np.ndarray]:
    """(origins (k, n + 1, 2), angles (k, n + 1)) of the chain's bodies in the base's frame at
    joint angles ``theta`` (k, n): each link turned about its joint anchor by s_j theta_j."""
    theta = np.atleast_2d(np.asarray(theta, float))
    k, n1 = len(theta), len(pp.offsets)
    org, ang = np.zeros((k, n1, 2)), np.zeros((k, n1))
    for j in range(1, n1):
        a_par = ang[:, j - 1]
        c, s = np.cos(a_par), np.sin(a_par)
        o = pp.offsets[j]
        base = org[:, j - 1] + np.stack([c * o[0] - s * o[1], s * o[0] + c * o[1]], axis=-1)
        a = a_par + pp.yaws[j] + pp.signs[j - 1] * theta[:, j - 1]
        # the joint anchor p stays put: origin = anchor_world - R(a) p, anchor_world = base + R(a_fixed) p
        af = a_par + pp.yaws[j]
        p = pp.joint_pos[j]
        anchor = base + np.stack([np.cos(af) * p[0] - np.sin(af) * p[1], np.sin(af) * p[0] + np.cos(af) * p[1]], -1)
        org[:, j] = anchor - np.stack([np.cos(a) * p[0] - np.sin(a) * p[1], np.sin(a) * p[0] + np.cos(a) * p[1]], -1)
        ang[:, j] = a
    return org, ang


def _place(shape: Shape, org, ang) -> np.ndarray:
    """(k, m, 2) the shape's points in the base frame."""
    o, a = org[:, shape.body], ang[:, shape.body]
    c, s = np.cos(a)[:, None], np.sin(a)[:, None]
    P = shape.points[None]
    return np.stack([o[:, None, 0] + c * P[..., 0] - s * P[..., 1], o[:, None, 1] + s * P[..., 0] + c * P[..., 1]], -1)


def _point_segment(p, a, b) -> np.ndarray:
    ab = b - a
    L2 = np.sum(ab * ab, axis=-1)
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _segment_segment(a, b, c, d) -> np.ndarray:
    """(k,) least distance between segments ab and cd (0 where they cross)."""
    dist = np.minimum(np.minimum(_point_segment(a, c, d), _point_segment(b, c, d)),
                      np.minimum(_point_segment(c, a, b), _point_segment(d, a, b)))
    d1, d2 = _cross(b - a, c - a), _cross(b - a, d - a)
    d3, d4 = _cross(d - c, a - c), _cross(d - c, b - c)
    crossing = (d1 * d2 < 0) & (d3 * d4 < 0)
    return np.where(crossing, 0.0, dist)


def _inside(p, rect) -> np.ndarray:
    """(k,) point p (k, 2) inside the convex quadrilateral rect (k, 4, 2)."""
    s = [_cross(rect[:, (i + 1) % 4] - rect[:, i], p - rect[:, i]) for i in range(4)]
    return (np.minimum.reduce(s) >= 0) | (np.maximum.reduce(s) <= 0)


def _round_rect(seg, r, rect) -> np.ndarray:
    d = np.minimum.reduce([_segment_segment(seg[:, 0], seg[:, 1], rect[:, i], rect[:, (i + 1) % 4]) for i in range(4)])
    inside = _inside(seg[:, 0], rect) | _inside(seg[:, 1], rect)
    return np.where(inside, 0.0, d) - r


def distances(pp: PlanarPairs, theta) -> np.ndarray:
    """(k, npairs) each pair's distance in the plane at joint angles ``theta`` (k, n), m; 0 or
    less where the shapes overlap (a lower bound of the depth: overlap reads as <= 0, not as
    MuJoCo's penetration figure)."""
    org, ang = body_frames(pp, theta)
    out = np.empty((len(org), len(pp.shapes)))
    for i, (sa, sb) in enumerate(pp.shapes):
        A, B = _place(sa, org, ang), _place(sb, org, ang)
        if sa.kind == "round" and sb.kind == "round":
            out[:, i] = _segment_segment(A[:, 0], A[:, 1], B[:, 0], B[:, 1]) - sa.radius - sb.radius
        elif sa.kind == "round":
            out[:, i] = _round_rect(A, sa.radius, B)
        elif sb.kind == "round":
            out[:, i] = _round_rect(B, sb.radius, A)
        else:  # two rectangles: the least of the edge pairs, 0 where a corner is inside the other
            d = np.minimum.reduce([_segment_segment(A[:, i1], A[:, (i1 + 1) % 4], B[:, i2], B[:, (i2 + 1) % 4])
                                   for i1 in range(4) for i2 in range(4)])
            inside = np.logical_or.reduce([_inside(A[:, q], B) for q in range(4)] + [_inside(B[:, q], A) for q in range(4)])
            out[:, i] = np.where(inside, 0.0, d)
    return out


def prune_collisions(kin, grid, free, attitudes, elbow: float, pp: PlanarPairs, margin_m: float):
    """The cells of ``free`` whose configuration on elbow branch ``elbow`` (3 joints) keeps every
    measured pair at least ``margin_m`` apart at every base-attitude sample, and how many were
    removed (rsplan.planar.spaces.prune_free, as the joint ranges prune)."""
    from rsplan.planar.ik import ik3
    from rsplan.planar.spaces import prune_free

    def keeps(centres, psi0):
        th, ok = ik3(kin, centres, np.full(len(centres), psi0), elbow)
        good = ok.copy()
        if np.any(ok):
            good[ok] = distances(pp, th[ok]).min(axis=1) >= margin_m
        return good

    return prune_free(grid, free, attitudes, keeps)
