"""Collision geometry as the model declares it: the geom pairs MuJoCo tests, their clearance, and a
motion bound that certifies a whole path segment, not only its samples.

Nothing here describes geometry of its own: every shape, size and pose is the compiled MjModel's,
and every pair is one that MuJoCo's collision pipeline (``mj_collision``) itself would test.

**Which pairs** (:func:`collision_pairs`), by MuJoCo's rules, as if contacts were switched on
(``mjDSBL_CONTACT`` is ignored: the models in mjcf/ switch contacts off, and the pairs are what
turning them on would test):

- a pair of bodies is a candidate unless both are welded to the same body (``body_weldid``; no
  joint between them, which includes two bodies fixed to the world), or one's weld body is the
  other's weld parent (the parent-child filter, off with ``mjDSBL_FILTERPARENT``, and never
  applied when either weld body is the world);
- the bodies' ``body_contype``/``body_conaffinity`` and then the geoms' must match: ``contype1 &
  conaffinity2`` or ``contype2 & conaffinity1`` non-zero;
- an ``<exclude>`` of the two bodies (``exclude_signature``) removes the pair;
- an explicit ``<pair>`` (``pair_geom1``/``pair_geom2``) is always tested, whatever the filters;
- MuJoCo has no collider for plane-plane, plane-heightfield and heightfield-heightfield pairs.

**Bodies** (:func:`body_roles`): the chain (the base and the links of the arm, as the chain
readers list them) and the obstacles, bodies that are not in the chain and are fixed to the base
(a solar array, an antenna) or to the world (a target). An obstacle that moves with a link, or
on joints of its own, is refused.

**Clearance** (:func:`clearance`, :func:`clearances`): the smallest signed distance over the
pairs at a configuration, by ``mj_geomDistance`` after ``mj_kinematics``. MuJoCo computes it
with its analytic colliders for sphere-sphere, sphere-capsule, capsule-capsule, sphere-box,
sphere-cylinder and capsule-box, and with its native GJK/EPA (``nativeccd``, on by default;
tolerance ``opt.ccd_tolerance``) for box-box and every pair with an ellipsoid, a mesh or a
cylinder otherwise. Apart, the distance is exact (to that tolerance); a negative one says the
geoms overlap, and its size is MuJoCo's penetration figure, which is not always the least
translation that separates them (a capsule deep inside a box gets the capsule-box collider's
depth: 0.38 m at the centre of the paper's bus, whose way out through a face is 0.58 m). A
distance above ``distmax`` is returned as ``distmax``.

**Between samples** (:class:`MotionBound`, :func:`certify`, :func:`certify_path`): an upper
bound on how far any point of one geom of a pair moves relative to the other along the straight
interpolation of two configurations, and the certificate that the clearance stays above a
margin over the whole segment. The bound and its proof are in :class:`MotionBound`.

Call order: everything that reads positions runs ``mj_kinematics`` on the configuration first.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rsplan.core.errors import ModelError, TaskError

NO_COLLIDER = {"plane", "hfield"}  # MuJoCo has no collider for a pair of these two (mjCOLLISIONFUNC)


def _name(model, objtype, i: int) -> str | None:
    import mujoco

    return mujoco.mj_id2name(model, objtype, int(i))


def body_name(model, b: int) -> str:
    """The body's name, ``world`` for body 0, ``body#<id>`` when it has none."""
    import mujoco

    if b == 0:
        return "world"
    return _name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body#{b}"


def geom_label(model, g: int) -> str:
    """The geom's name, or ``<body>/geom<k>`` (its k-th geom, from 0) when it has none."""
    import mujoco

    name = _name(model, mujoco.mjtObj.mjOBJ_GEOM, g)
    if name:
        return name
    b = int(model.geom_bodyid[g])
    return f"{body_name(model, b)}/geom{g - int(model.body_geomadr[b])}"


def _geom_type(model, g: int) -> str:
    import mujoco

    return mujoco.mjtGeom(int(model.geom_type[g])).name.removeprefix("mjGEOM_").lower()


@dataclass(frozen=True)
class GeomPair:
    """Two geoms that MuJoCo tests against each other.

    Attributes:
      geom1, geom2: geom ids, ``geom1 < geom2``.
      name1, name2: their names (``<body>/geom<k>`` when unnamed, :func:`geom_label`).
      body1, body2: the names of the bodies they belong to (``world`` for the world body).
      explicit: the pair is declared by an MJCF ``<pair>`` (tested whatever the filters say).
    """

    geom1: int
    geom2: int
    name1: str
    name2: str
    body1: str
    body2: str
    explicit: bool = False

    @property
    def label(self) -> str:
        """``name1 / name2``, the pair in words."""
        return f"{self.name1} / {self.name2}"


def _pair(model, g1: int, g2: int, explicit: bool) -> GeomPair:
    g1, g2 = sorted((int(g1), int(g2)))
    return GeomPair(g1, g2, geom_label(model, g1), geom_label(model, g2),
                    body_name(model, int(model.geom_bodyid[g1])), body_name(model, int(model.geom_bodyid[g2])),
                    explicit)


def _bits_match(ct1: int, ca1: int, ct2: int, ca2: int) -> bool:
    return bool((int(ct1) & int(ca2)) or (int(ct2) & int(ca1)))


def _explicit_pairs(model) -> set[tuple[int, int]]:
    return {tuple(sorted((int(a), int(b)))) for a, b in zip(model.pair_geom1, model.pair_geom2)}


def untested_reason(model, g1: int, g2: int) -> str | None:
    """Why MuJoCo's collision pipeline never tests geoms ``g1`` and ``g2`` against each other, in
    words, or None when it does (the rules of the module docstring, in the order MuJoCo applies
    them: collider, explicit pair, weld, parent filter, bitmasks, exclude)."""
    import mujoco

    g1, g2 = int(g1), int(g2)
    if g1 == g2:
        return "the same geom"
    if _geom_type(model, g1) in NO_COLLIDER and _geom_type(model, g2) in NO_COLLIDER:
        return "MuJoCo has no collider for two planes or heightfields"
    if tuple(sorted((g1, g2))) in _explicit_pairs(model):
        return None
    b1, b2 = sorted((int(model.geom_bodyid[g1]), int(model.geom_bodyid[g2])))
    w1, w2 = int(model.body_weldid[b1]), int(model.body_weldid[b2])
    if w1 == w2:
        return "the same body" if b1 == b2 else "welded together (no joint between their bodies)"
    p1, p2 = int(model.body_weldid[model.body_parentid[w1]]), int(model.body_weldid[model.body_parentid[w2]])
    filter_parent = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FILTERPARENT
    if filter_parent and w1 != 0 and w2 != 0 and (w1 == p2 or w2 == p1):
        return "parent and child (MuJoCo's parent-child filter)"
    if not _bits_match(model.body_contype[b1], model.body_conaffinity[b1],
                       model.body_contype[b2], model.body_conaffinity[b2]) or \
            not _bits_match(model.geom_contype[g1], model.geom_conaffinity[g1],
                            model.geom_contype[g2], model.geom_conaffinity[g2]):
        return "contype/conaffinity do not match"
    if model.nexclude and ((b1 << 16) + b2) in {int(s) for s in model.exclude_signature}:
        return "excluded by <exclude>"
    return None


def _resolve(model, name, what: str) -> set[int]:
    """Geom ids a name stands for: a geom's name (or its ``<body>/geom<k>`` label), else all geoms
    of the body of that name. TaskError with one line for an unknown name."""
    import mujoco

    if not isinstance(name, str) or not name:
        raise TaskError(f"{what}: {name!r} is not a geom or body name")
    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
    if g >= 0:
        return {g}
    b = 0 if name == "world" else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if b >= 0:
        geoms = set(range(int(model.body_geomadr[b]), int(model.body_geomadr[b]) + int(model.body_geomnum[b])))
        if not geoms:
            raise TaskError(f"{what}: body {name!r} has no geoms")
        return geoms
    labelled = [k for k in range(model.ngeom) if geom_label(model, k) == name]
    if labelled:
        return set(labelled)
    raise TaskError(f"{what}: no geom or body named {name!r} in the model")


def _entries(model, entries, what: str) -> list[tuple[str, str, set[int], set[int]]]:
    out = []
    for e in entries:
        if isinstance(e, str) or len(e) != 2:
            raise TaskError(f"{what}: each entry is a pair [a, b] of geom or body names, not {e!r}")
        a, b = e
        out.append((a, b, _resolve(model, a, what), _resolve(model, b, what)))
    return out


def _matches(p: GeomPair, ga: set[int], gb: set[int]) -> bool:
    return (p.geom1 in ga and p.geom2 in gb) or (p.geom1 in gb and p.geom2 in ga)


def collision_pairs(model, *, pairs=None, exclude=None) -> tuple[GeomPair, ...]:
    """The geom pairs MuJoCo itself would test (the rules of the module docstring), optionally
    narrowed.

    Args:
      model: a compiled MjModel.
      pairs: None (all), or a list of [a, b] names, each a geom name (or ``<body>/geom<k>``) or a
        body name (all its geoms): only the pairs with one geom in a and the other in b are kept.
        An entry that matches no pair MuJoCo tests is refused, with the reason.
      exclude: the same form: the pairs it matches are dropped.
    Returns:
      GeomPair tuple, sorted by (geom1, geom2); the explicit ``<pair>``s are marked.
    Raises:
      TaskError: an entry that is not two names, a name that is neither a geom nor a body, an
        entry of ``pairs`` that MuJoCo never tests. One line each.
    """
    explicit = _explicit_pairs(model)
    found = []
    for g1 in range(model.ngeom):
        for g2 in range(g1 + 1, model.ngeom):
            if untested_reason(model, g1, g2) is None:
                found.append(_pair(model, g1, g2, (g1, g2) in explicit))
    if pairs is not None:
        keep = []
        for a, b, ga, gb in _entries(model, pairs, "pairs"):
            hit = [p for p in found if _matches(p, ga, gb)]
            if not hit:
                g1, g2 = min(ga), min(gb)
                why = untested_reason(model, g1, g2) or "no geoms"
                raise TaskError(f"pairs: {a} / {b}: MuJoCo never tests this pair "
                                f"({geom_label(model, g1)} / {geom_label(model, g2)}: {why})")
            keep += [p for p in hit if p not in keep]
        found = sorted(keep, key=lambda p: (p.geom1, p.geom2))
    if exclude is not None:
        for _, _, ga, gb in _entries(model, exclude, "exclude"):
            found = [p for p in found if not _matches(p, ga, gb)]
    return tuple(found)


def all_colliding(model):
    """A copy of ``model`` in which every geom collides (``contype = conaffinity = 1`` on every
    geom and body; the parent-child filter and ``<exclude>`` kept): the pairs the model's
    geometry would give if all of it were declared collision geometry."""
    import copy

    m = copy.copy(model)
    for arr in (m.geom_contype, m.geom_conaffinity, m.body_contype, m.body_conaffinity):
        arr[:] = 1
    return m


# --- bodies ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BodyRoles:
    """The bodies that carry geoms, by role.

    Attributes:
      chain: the chain's bodies, base first (those given).
      base_fixed: obstacles fixed to the base (not in the chain, no joint between them and the base).
      world_fixed: obstacles fixed to the world (``world`` itself when it has geoms).
    """

    chain: tuple[str, ...]
    base_fixed: tuple[str, ...] = ()
    world_fixed: tuple[str, ...] = ()

    def role(self, body: str) -> str:
        """``chain``, ``base`` or ``world``; KeyError for a body without geoms or unknown."""
        for role, names in (("chain", self.chain), ("base", self.base_fixed), ("world", self.world_fixed)):
            if body in names:
                return role
        raise KeyError(body)


def _chain_ids(model, chain) -> list[int]:
    import mujoco

    ids = []
    for name in chain:
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if b <= 0:
            raise ModelError(f"the chain's body {name!r} is not a body of the model")
        ids.append(int(b))
    if not ids:
        raise ModelError("the chain has no bodies")
    return ids


def body_roles(model, chain, *, pairs=None) -> BodyRoles:
    """Classify the bodies with geoms (only those of ``pairs``, when given) as chain or obstacle.

    Args:
      model: compiled MjModel; chain: the chain's body names, base first (``Chain.body_names``).
      pairs: GeomPair sequence, or None for every body that carries a geom.
    Returns:
      :class:`BodyRoles`.
    Raises:
      ModelError: a body not in the chain that moves with a link of the chain (welded to it), or
        on joints of its own. rsplan.model.robot fuses bodies without a joint into their parents,
        so in the model it compiles a part fixed to a link is that link's geometry; this is for a
        body that could not be fused, or a model compiled without it.
    """
    ids = _chain_ids(model, chain)
    base, links = ids[0], set(ids[1:])
    if pairs is None:
        bodies = sorted({int(b) for b in model.geom_bodyid})
    else:
        bodies = sorted({int(model.geom_bodyid[g]) for p in pairs for g in (p.geom1, p.geom2)})
    base_fixed, world_fixed = [], []
    for b in bodies:
        if b in ids:
            continue
        w = int(model.body_weldid[b])
        name = body_name(model, b)
        if w == 0:
            world_fixed.append(name)
        elif w == int(model.body_weldid[base]):
            base_fixed.append(name)
        elif w in links:
            raise ModelError(f"body {name!r} is fixed to the link {body_name(model, w)!r}: an obstacle must be "
                             "fixed to the base or to the world")
        else:
            raise ModelError(f"body {name!r} moves on its own joints (on {body_name(model, w)!r}) and is not in "
                             "the chain: an obstacle must be fixed to the base or to the world")
    return BodyRoles(tuple(body_name(model, b) for b in ids), tuple(base_fixed), tuple(world_fixed))


# --- clearance ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Clearance:
    """The clearance of a configuration.

    Attributes:
      distance_m: the smallest signed distance over the pairs, m (negative: the depth of a
        penetration; ``distmax`` when no pair is closer, or there are no pairs).
      pair: the pair that gives it (None when no pair is closer than ``distmax``).
      distances_m: (npairs,) each pair's signed distance, capped at ``distmax``.
      fromto: (6,) the closest points, on pair.geom1 then pair.geom2, world frame, m (zeros
        when no pair is closer than ``distmax``).
    """

    distance_m: float
    pair: GeomPair | None
    distances_m: np.ndarray
    fromto: np.ndarray = field(default_factory=lambda: np.zeros(6))


def _distances(model, data, pairs, distmax: float) -> np.ndarray:
    import mujoco

    return np.array([mujoco.mj_geomDistance(model, data, p.geom1, p.geom2, distmax, None) for p in pairs],
                    dtype=float)


def clearance(model, data, pairs, qpos, distmax: float) -> Clearance:
    """The clearance of ``pairs`` at ``qpos`` (nq,): ``mj_kinematics`` then ``mj_geomDistance``
    for each pair, capped at ``distmax`` m. Writes ``data.qpos`` and its kinematics."""
    import mujoco

    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    d = _distances(model, data, pairs, float(distmax))
    if len(d) == 0 or d.min() >= distmax:
        return Clearance(float(distmax), None, d)
    i = int(np.argmin(d))
    fromto = np.zeros(6)
    mujoco.mj_geomDistance(model, data, pairs[i].geom1, pairs[i].geom2, float(distmax), fromto)
    return Clearance(float(d[i]), pairs[i], d, fromto)


def clearances(model, pairs, qpos, distmax: float, *, data=None) -> np.ndarray:
    """(k, npairs) signed distances of ``pairs`` at each row of ``qpos`` (k, nq), capped at
    ``distmax`` m; ``data`` (an MjData of ``model``) is made when not given."""
    import mujoco

    data = mujoco.MjData(model) if data is None else data
    qpos = np.atleast_2d(np.asarray(qpos, dtype=float))
    out = np.empty((len(qpos), len(pairs)))
    for k, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        out[k] = _distances(model, data, pairs, float(distmax))
    return out


def chain_qpos(model, chain, theta, base_quat) -> np.ndarray:
    """(k, nq) configurations of a chain on a free-joint base: joints ``theta`` (k, n) rad, base
    attitude ``base_quat`` (k, 4) wxyz, the system's centre of mass at the origin (the base
    placed by minus the CoM that ``mj_kinematics``/``mj_comPos`` give, as the sim starts a run).
    ``chain``: body names, base first, one hinge per link. Other joints keep ``qpos0``."""
    import mujoco

    ids = _chain_ids(model, chain)
    adr = _base_joints(model, ids[0])
    if len(adr) != 1 or adr[0][0] != "free":
        raise ModelError(f"the base {chain[0]!r} has no free joint")
    q0 = adr[0][1]
    jq = np.array([int(model.jnt_qposadr[_link_joint(model, b)]) for b in ids[1:]])
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    quat = np.broadcast_to(np.asarray(base_quat, dtype=float), (len(theta), 4))
    data = mujoco.MjData(model)
    out = np.tile(np.array(model.qpos0, dtype=float), (len(theta), 1))
    for k in range(len(theta)):
        q = out[k]
        q[jq] = theta[k]
        q[q0:q0 + 3] = 0.0
        q[q0 + 3:q0 + 7] = quat[k] / np.linalg.norm(quat[k])
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        q[q0:q0 + 3] -= data.subtree_com[ids[0]]
    return out


# --- the motion bound -----------------------------------------------------------------------------


def _base_joints(model, base: int) -> list[tuple[str, int, float]]:
    """(kind, qpos address, |jnt_pos| m) of the base body's joints; ModelError for a base that is
    not a free joint, or slides followed by at most one hinge (the planar base)."""
    import mujoco

    J = mujoco.mjtJoint
    kinds = {int(J.mjJNT_FREE): "free", int(J.mjJNT_SLIDE): "slide", int(J.mjJNT_HINGE): "hinge",
             int(J.mjJNT_BALL): "ball"}
    out = []
    for j in range(int(model.body_jntadr[base]), int(model.body_jntadr[base]) + int(model.body_jntnum[base])):
        out.append((kinds[int(model.jnt_type[j])], int(model.jnt_qposadr[j]), float(np.linalg.norm(model.jnt_pos[j]))))
    kinds_seen = [k for k, _, _ in out]
    ok = kinds_seen == ["free"] or (
        "free" not in kinds_seen and "ball" not in kinds_seen and kinds_seen.count("hinge") <= 1
        and ("hinge" not in kinds_seen or kinds_seen[-1] == "hinge"))
    if not ok or not out:
        raise ModelError(f"the base {body_name(model, base)!r} has joints [{', '.join(kinds_seen) or 'none'}]; the "
                         "motion bound needs a free joint, or slides followed by at most one hinge")
    return out


def _link_joint(model, b: int) -> int:
    import mujoco

    if int(model.body_jntnum[b]) != 1 or int(model.jnt_type[model.body_jntadr[b]]) != int(mujoco.mjtJoint.mjJNT_HINGE):
        raise ModelError(f"the link {body_name(model, b)!r} needs exactly one hinge joint")
    return int(model.body_jntadr[b])


def _extreme_points(model, data, g: int, frame: int) -> tuple[np.ndarray, float]:
    """(points (m, 3), pad m): geom ``g`` lies in the convex hull of the points padded by ``pad``;
    the points are in the frame of body ``frame`` (the world for 0), from the kinematics in ``data``.
    Sphere: its centre and radius; capsule: its two end centres and radius; any other geom: the
    corners of its bounding box (``geom_aabb``)."""
    kind = _geom_type(model, g)
    size = np.asarray(model.geom_size[g], dtype=float)
    if kind == "plane":
        raise ModelError(f"geom {geom_label(model, g)!r} is a plane on a moving body; it has no bound")
    if kind == "sphere":
        local, pad = np.zeros((1, 3)), float(size[0])
    elif kind == "capsule":
        local, pad = np.array([[0.0, 0.0, size[1]], [0.0, 0.0, -size[1]]]), float(size[0])
    else:
        c, h = np.asarray(model.geom_aabb[g][:3], dtype=float), np.asarray(model.geom_aabb[g][3:], dtype=float)
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        local, pad = c + signs * h, 0.0
    world = data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T
    if frame == 0:
        return world, pad
    return (world - data.xpos[frame]) @ data.xmat[frame].reshape(3, 3), pad


def _perp(v: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """|v| less its component along the unit ``axis``: the distance from the axis."""
    return np.linalg.norm(v - np.outer(v @ axis, axis), axis=-1)


@dataclass(frozen=True)
class MotionBound:
    """How far the geoms of each pair can move relative to each other between two configurations.

    The motions of a configuration change are ``travel``: the path length of the base origin
    (m; for a planar base, slides then a hinge, a bound of it), the base's rotation angle (rad) and each hinge's |delta theta_k| (rad), in that order.
    Along the straight interpolation of two configurations (the base position linear, its
    quaternion along the geodesic, each hinge linear: what ``mj_differentiatePos`` and
    ``mj_integratePos`` do) these are |delta p|, the angle of q_a^-1 q_b and |delta theta_k|.
    For another path between the two, the same bound holds with each joint's total variation in
    place of |delta theta_k|.

    **The bound.** For a pair (g1, g2): B = sum over motions m of ``coefficients[pair, m] *
    travel[m]``, where a motion counts only when it moves one of the two geoms and not the other
    (a joint between the pair's deepest common body C and one of them; the base motions only when
    one geom is fixed to the world), with coefficient, for the geom g it moves:

    - base translation: 1;
    - base rotation: rho_0(g), the largest distance from the base origin to a point of g;
    - hinge k: delta_k(g), the largest distance from joint k's axis to a point of g.

    They are computed once, from the geometry and the chain's fixed offsets, so they hold in every
    configuration. A geom lies in the convex hull of a few points padded by a radius (a sphere's
    centre, a capsule's two end centres, a box's or any other geom's bounding-box corners), and
    the largest distance from a point or a line to a convex set is reached at one of its extreme
    points. With a_k joint k's anchor and u_k its axis (fixed in link k and in its parent), for a
    geom g on link m >= k: when m = k, delta_k(g) = max |perp_k(e - a_k)| + pad over its points e
    (link k's frame); when m > k, delta_k(g) <= |perp_k(a_{k+1} - a_k)| + rho_{k+1}(g), where
    rho_j(g) = |a_{j+1} - a_j| + rho_{j+1}(g) bounds the distance from a_j (a_{j+1} - a_j is
    fixed in link j's frame) and rho_m(g) = max |e - a_m| + pad; rho_0(g) = |a_1| + rho_1(g)
    (a_1 in the base frame) for a link's geom, max |e| + pad for the base's own.

    **Proof.** Express both geoms in the frame of C (the world when one of them is fixed to it);
    the distance between them does not depend on the frame. A point x of g on link m moves in C's
    frame with velocity x' = sum_k theta_k' cross(u_k, x - a_k) over the hinges k between C and
    link m (plus v_0 + cross(w_0, x - p_0) of the base when C is the world), so |x'| <= sum_k
    |theta_k'| dist(x, axis_k) (+ |v_0| + |w_0| |x - p_0|) <= sum_k |theta_k'| delta_k(g)
    (+ |v_0| + |w_0| rho_0(g)). Integrated over the segment, no point of g moves by more than
    B_g = its share of B, and the same holds for the other geom: B = B_g1 + B_g2. While the two
    are apart their distance is the least distance between their points, so it changes by at
    most B; and they cannot touch while the distance at the start exceeds the motion so far. Over
    a fraction s of the straight interpolation every motion is s times its total, so the
    clearance at s is at least d_a - s B and at least d_b - (1 - s) B (:func:`certify`). Only
    the positive side is used: a negative distance is MuJoCo's penetration figure, not bounded
    here.

    Attributes:
      pairs: the pairs bounded; motions: their names ("base translation", "base rotation", then
        the hinges' names).
      coefficients: (npairs, 2 + n): m per m for the translation, m per rad for the others.
      base_joints: (kind, qpos address, |jnt_pos| m) of the base's joints.
      joint_qpos: (n,) qpos addresses of the chain's hinges.
    """

    pairs: tuple[GeomPair, ...]
    motions: tuple[str, ...]
    coefficients: np.ndarray
    base_joints: tuple[tuple[str, int, float], ...]
    joint_qpos: np.ndarray

    def travel(self, qpos_a, qpos_b) -> np.ndarray:
        """(..., 2 + n) the motions from ``qpos_a`` to ``qpos_b`` (..., nq) along the straight
        interpolation: base translation m, base rotation rad, |delta theta_k| rad."""
        qa, qb = np.asarray(qpos_a, dtype=float), np.asarray(qpos_b, dtype=float)
        shape = np.broadcast_shapes(qa.shape, qb.shape)[:-1]
        trans, rot = np.zeros(shape), np.zeros(shape)
        for kind, adr, lever in self.base_joints:
            if kind == "free":
                trans = trans + np.linalg.norm(qb[..., adr:adr + 3] - qa[..., adr:adr + 3], axis=-1)
                a, b = qa[..., adr + 3:adr + 7], qb[..., adr + 3:adr + 7]
                dot = np.abs(np.sum(a * b, axis=-1)) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
                rot = rot + 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))
            elif kind == "slide":
                trans = trans + np.abs(qb[..., adr] - qa[..., adr])
            else:  # the base's last joint, a hinge: it turns the frame and swings its origin
                dq = np.abs(qb[..., adr] - qa[..., adr])
                rot, trans = rot + dq, trans + dq * lever
        joints = np.abs(qb[..., self.joint_qpos] - qa[..., self.joint_qpos])
        return np.concatenate([trans[..., None], rot[..., None], joints], axis=-1)

    def bound(self, qpos_a, qpos_b) -> np.ndarray:
        """(..., npairs) the bound B of each pair between ``qpos_a`` and ``qpos_b`` (..., nq), m."""
        return self.travel(qpos_a, qpos_b) @ self.coefficients.T


def _lever_arms(model, ids: list[int], g: int, data, anchors, axes) -> tuple[np.ndarray, np.ndarray]:
    """(moved (2 + n,) bool, coefficient (2 + n,)) of geom ``g``: which motions move it and by how
    much per unit of each (see :class:`MotionBound`). ``anchors``/``axes``: (n, 3) each hinge's
    anchor and axis in its own link's frame; ``data`` holds the kinematics at ``qpos0``, from which
    the fixed offsets between consecutive anchors are read."""
    n = len(ids) - 1
    moved, coef = np.zeros(2 + n, bool), np.zeros(2 + n)
    w = int(model.body_weldid[model.geom_bodyid[g]])
    if w == 0:
        return moved, coef
    m = ids.index(w)  # 0: the base, k: link k
    pts, pad = _extreme_points(model, data, g, w)
    moved[:2 + m] = True
    coef[0] = 1.0
    if m == 0:
        coef[1] = float(np.max(np.linalg.norm(pts, axis=1))) + pad
        return moved, coef
    # rho[j]: the largest distance from a_j to g; up the chain from link m to link 1
    rho = np.zeros(m + 1)
    rho[m] = float(np.max(np.linalg.norm(pts - anchors[m - 1], axis=1))) + pad
    coef[1 + m] = float(np.max(_perp(pts - anchors[m - 1], axes[m - 1]))) + pad
    for j in range(m - 1, 0, -1):
        step = _anchor_in(model, data, ids, j + 1, ids[j]) - anchors[j - 1]  # a_{j+1} - a_j in link j
        rho[j] = float(np.linalg.norm(step)) + rho[j + 1]
        coef[1 + j] = float(_perp(step[None], axes[j - 1])[0]) + rho[j + 1]
    coef[1] = float(np.linalg.norm(_anchor_in(model, data, ids, 1, ids[0]))) + rho[1]
    return moved, coef


def _anchor_in(model, data, ids: list[int], k: int, frame: int) -> np.ndarray:
    """Link k's hinge anchor in body ``frame``'s coordinates (from the kinematics in ``data``)."""
    j = _link_joint(model, ids[k])
    return (data.xanchor[j] - data.xpos[frame]) @ data.xmat[frame].reshape(3, 3)


def motion_bound(model, chain, pairs) -> MotionBound:
    """The :class:`MotionBound` of ``pairs`` on the chain ``chain`` (body names, base first).

    Raises:
      ModelError: a base that is not a free joint or slides then one hinge; a link without
        exactly one hinge or not the child of the previous body of the chain; a geom that is on
        no body of the chain and not fixed to the world or the base (:func:`body_roles`); a plane
        on a moving body.
    """
    import mujoco

    ids = _chain_ids(model, chain)
    body_roles(model, chain, pairs=pairs)
    base_joints = tuple(_base_joints(model, ids[0]))
    joints = [_link_joint(model, b) for b in ids[1:]]
    for prev, b in zip(ids[:-1], ids[1:]):
        if int(model.body_weldid[model.body_parentid[b]]) != prev:
            raise ModelError(f"the link {body_name(model, b)!r} is not a child of {body_name(model, prev)!r}")
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    anchors = np.array([_anchor_in(model, data, ids, k, ids[k]) for k in range(1, len(ids))]).reshape(-1, 3)
    axes = np.array([(data.xaxis[j]) @ data.xmat[ids[k]].reshape(3, 3) for k, j in enumerate(joints, 1)]).reshape(-1, 3)
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    rows = []
    for p in pairs:
        (m1, c1), (m2, c2) = (_lever_arms(model, ids, g, data, anchors, axes) for g in (p.geom1, p.geom2))
        rows.append(np.where(m1 & ~m2, c1, 0.0) + np.where(m2 & ~m1, c2, 0.0))
    names = tuple(_name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint#{j}" for j in joints)
    return MotionBound(pairs=tuple(pairs), motions=("base translation", "base rotation") + names,
                       coefficients=np.array(rows).reshape(len(pairs), 2 + len(joints)), base_joints=base_joints,
                       joint_qpos=np.array([int(model.jnt_qposadr[j]) for j in joints], dtype=int))


# --- certificates ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Certificate:
    """Whether a sampled path keeps its clearance between the samples.

    Attributes:
      certified: every segment's lower bound is at least the margin.
      margin_m: the margin asked for, m.
      lower_m: (k - 1,) a lower bound of the clearance over each segment (all pairs), m.
      pair_index: (k - 1,) the pair that gives it.
      failing: indices of the segments whose lower bound is below the margin, in order.
      below: indices of the samples (segment ends) whose clearance itself is below the margin:
        a failure that no finer sampling removes.
      evaluations: configurations whose clearance was computed (:func:`certify_path`).
      violations: (segment, fraction s along it, clearance m, pair index) of each configuration
        that bisection found below the margin inside a segment (:func:`certify_path`): a
        collision the samples missed.
    """

    certified: bool
    margin_m: float
    lower_m: np.ndarray
    pair_index: np.ndarray
    failing: tuple[int, ...]
    below: tuple[int, ...]
    evaluations: int = 0
    violations: tuple[tuple[int, float, float, int], ...] = ()

    @property
    def first_failure(self) -> int | None:
        """The first failing segment, or None."""
        return self.failing[0] if self.failing else None


def segment_lower_bounds(d_a, d_b, bound) -> np.ndarray:
    """(...,) the least clearance a pair can have on a segment whose ends have clearance ``d_a``
    and ``d_b`` and whose points move by at most ``bound`` (all (...,), m), uniformly along it.

    At a fraction s the clearance is at least max(d_a - s B, d_b - (1 - s) B) (:class:`MotionBound`);
    its least value over s in [0, 1] is (d_a + d_b - B) / 2, where the two meet. It is never
    more than min(d_a, d_b) (those are clearances on the segment) and never less than
    min(d_a, d_b) - B, the plain rule.
    """
    d_a, d_b, bound = (np.asarray(x, dtype=float) for x in (d_a, d_b, bound))
    return np.minimum(0.5 * (d_a + d_b - bound), np.minimum(d_a, d_b))


def certify(distances, bounds, margin_m: float) -> Certificate:
    """Certify a path sampled at k configurations.

    Args:
      distances: (k, npairs) each pair's clearance at each sample, m (capped values are fine:
        a cap is a lower bound).
      bounds: (k - 1, npairs) each pair's motion bound on each segment (MotionBound.bound), m.
      margin_m: the clearance every pair must keep, m (>= 0).
    Returns:
      :class:`Certificate`: a segment passes when its lower bound (:func:`segment_lower_bounds`)
      is at least ``margin_m`` for every pair.
    Raises:
      ValueError: a negative margin or shapes that do not fit.
    """
    d = np.asarray(distances, dtype=float)
    b = np.asarray(bounds, dtype=float)
    if margin_m < 0 or not np.isfinite(margin_m):
        raise ValueError(f"margin_m must be finite and >= 0, got {margin_m}")
    if d.ndim != 2 or b.shape != (d.shape[0] - 1, d.shape[1]):
        raise ValueError(f"distances (k, npairs) and bounds (k - 1, npairs) do not fit: {d.shape}, {b.shape}")
    if d.shape[1] == 0:
        k = max(d.shape[0] - 1, 0)
        return Certificate(True, float(margin_m), np.full(k, np.inf), np.zeros(k, int), (), ())
    low = segment_lower_bounds(d[:-1], d[1:], b)
    idx = np.argmin(low, axis=1)
    lower = low[np.arange(len(low)), idx]
    failing = tuple(int(i) for i in np.flatnonzero(lower < margin_m))
    below = tuple(int(i) for i in np.flatnonzero(d.min(axis=1) < margin_m))
    return Certificate(not failing, float(margin_m), lower, idx, failing, below)


def interpolate(model, qpos_a, qpos_b, s) -> np.ndarray:
    """(len(s), nq) configurations at fractions ``s`` of the straight interpolation from
    ``qpos_a`` to ``qpos_b`` (``mj_differentiatePos`` then ``mj_integratePos``: quaternions
    along the geodesic, everything else linear)."""
    import mujoco

    qa, qb = np.asarray(qpos_a, dtype=float), np.asarray(qpos_b, dtype=float)
    v = np.zeros(model.nv)
    mujoco.mj_differentiatePos(model, v, 1.0, qa, qb)
    out = np.tile(qa, (len(np.atleast_1d(s)), 1))
    for row, si in zip(out, np.atleast_1d(s)):
        mujoco.mj_integratePos(model, row, v, float(si))
    return out


def certify_path(model, motion: MotionBound, qpos, margin_m: float, *, distmax: float | None = None,
                 max_depth: int = 8, data=None) -> Certificate:
    """Certify the straight interpolation through the configurations ``qpos`` (k, nq): the
    clearance of ``motion.pairs`` at each, :func:`certify`, and each failing segment whose ends
    keep the margin is bisected (:func:`interpolate`) up to ``max_depth`` times, until its
    pieces pass or a piece's end falls below the margin. ``distmax`` caps the distances (a cap is
    a lower bound, so any cap is sound); the default, the margin plus the largest segment bound
    plus 1 m, never fails a segment by itself.

    Returns:
      :class:`Certificate` over the k - 1 given segments (the lower bound of a refined segment is
      the least of its pieces'; ``below`` lists the given samples below the margin, and a refined
      segment with a piece below it stays failing); ``evaluations`` counts every configuration.
    """
    import mujoco

    qpos = np.atleast_2d(np.asarray(qpos, dtype=float))
    pairs = motion.pairs
    bounds = motion.bound(qpos[:-1], qpos[1:])
    if distmax is None:
        distmax = float(margin_m) + (float(bounds.max()) if bounds.size else 0.0) + 1.0
    data = mujoco.MjData(model) if data is None else data
    dist = clearances(model, pairs, qpos, distmax, data=data)
    cert = certify(dist, bounds, margin_m)
    lower, idx, failing, evals, found = cert.lower_m.copy(), cert.pair_index.copy(), [], len(qpos), []
    for i in cert.failing:
        ok, low, j, n, inside = _refine(model, motion, qpos[i], qpos[i + 1], dist[i], dist[i + 1],
                                        (margin_m, distmax, data), (0.0, 1.0), max_depth)
        evals += n
        lower[i], idx[i] = low, j
        found += [(int(i), *v) for v in inside]
        if not ok:
            failing.append(i)
    return Certificate(not failing, float(margin_m), lower, idx, tuple(failing), cert.below, evals, tuple(found))


def _refine(model, motion, qa, qb, da, db, how, span, depth) -> tuple[bool, float, int, int, list]:
    """(certified, lower bound, its pair, evaluations, violations (s, clearance, pair)) of one
    segment (fractions ``span`` of the given one), bisected while it fails; ``how``: (margin,
    distmax, data)."""
    margin, distmax, data = how
    low = segment_lower_bounds(da, db, motion.bound(qa, qb))
    j = int(np.argmin(low))
    if low[j] >= margin or depth <= 0 or min(da.min(), db.min()) < margin:
        return bool(low[j] >= margin), float(low[j]), j, 0, []
    qm = interpolate(model, qa, qb, [0.5])[0]
    dm = clearances(model, motion.pairs, qm[None], distmax, data=data)[0]
    sm = 0.5 * (span[0] + span[1])
    found = [(sm, float(dm.min()), int(np.argmin(dm)))] if dm.min() < margin else []
    ok1, l1, j1, n1, f1 = _refine(model, motion, qa, qm, da, dm, how, (span[0], sm), depth - 1)
    ok2, l2, j2, n2, f2 = _refine(model, motion, qm, qb, dm, db, how, (sm, span[1]), depth - 1)
    lo, jj = (l1, j1) if l1 <= l2 else (l2, j2)
    return ok1 and ok2, lo, jj, 1 + n1 + n2, f1 + found + f2


@dataclass(frozen=True)
class CollisionSet:
    """What a plan keeps clear and its run verifies: the geom ``pairs`` (each :class:`GeomPair`,
    by the model's own rules and the task's ``[collision]``), the clearance ``margin_m`` every
    pair must keep, and the pairs ruled out by a proof, (label, why) each (a planar chain's geoms
    whose heights never overlap cannot touch). Empty ``pairs``: nothing can collide (or the task
    turned checking off, ``enabled`` False)."""

    pairs: tuple[GeomPair, ...]
    margin_m: float = 0.0
    ruled_out: tuple[tuple[str, str], ...] = ()
    enabled: bool = True

    @property
    def labels(self) -> list[str]:
        return [p.label for p in self.pairs]
