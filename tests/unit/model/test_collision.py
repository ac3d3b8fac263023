"""Collision geometry (rsplan.model.collision) against independent computations.

- distances of spheres, capsules and boxes against their closed forms;
- the pair set against MuJoCo's own contacts: every geom overlapping every other, contacts on,
  mj_forward, and the contacting pairs are exactly collision_pairs' (random trees, welds,
  contype/conaffinity bits, <exclude>, <pair>, the parent filter on or off);
- the motion bound against dense sampling of the straight interpolation, on a planar chain with
  an appendage on its bus and a target in the world, and on the spatial 6-joint arm;
- certification: a collision between two samples is caught, a clear path is certified and
  stays clear when sampled densely;
- bad names, an obstacle fixed to a link, a body with its own joint: one line each.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rs_helpers import PAPER_MJCF, ROOT
from rsplan.core.errors import ModelError, TaskError
from rsplan.model import collision as C

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _quat(axis, angle) -> np.ndarray:
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])


# --- distances against closed forms ---------------------------------------------------------------

TWO_FREE = """<mujoco><option gravity="0 0 0"/><worldbody>
<body name="a"><freejoint/><geom name="A" type="{ta}" size="{sa}"/></body>
<body name="b"><freejoint/><geom name="B" type="{tb}" size="{sb}"/></body>
</worldbody></mujoco>"""


def _two(ta, sa, tb, sb):
    m = mujoco.MjModel.from_xml_string(TWO_FREE.format(ta=ta, sa=sa, tb=tb, sb=sb))
    return m, mujoco.MjData(m)


def _place(m, pa, qa, pb, qb) -> np.ndarray:
    q = np.zeros(m.nq)
    q[0:3], q[3:7], q[7:10], q[10:14] = pa, qa, pb, qb
    return q


def _point_segment(p, a, b) -> float:
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def _point_box(p, half) -> float:
    """Signed distance from a point (box frame) to a box of half-sizes ``half``."""
    q = np.abs(p) - half
    outside = np.linalg.norm(np.maximum(q, 0.0))
    return float(outside if np.any(q > 0) else q.max())


def _pair_of(m):
    return C.collision_pairs(C.all_colliding(m))


def test_sphere_sphere_apart_and_overlapping():
    m, d = _two("sphere", "0.3", "sphere", "0.5")
    pairs = _pair_of(m)
    for gap in (1.7, 0.5, -0.2):
        q = _place(m, [0, 0, 0], [1, 0, 0, 0], [0.8 + gap, 0.3, 0], [1, 0, 0, 0])
        c = C.clearance(m, d, pairs, q, 10.0)
        assert c.distance_m == pytest.approx(math.hypot(0.8 + gap, 0.3) - 0.8, abs=1e-9)
    c = C.clearance(m, d, pairs, _place(m, [0, 0, 0], [1, 0, 0, 0], [5, 0, 0], [1, 0, 0, 0]), 1.0)
    assert c.distance_m == 1.0 and c.pair is None  # capped at distmax


@given(st.tuples(*[st.floats(-2, 2)] * 3), st.tuples(*[st.floats(-1, 1)] * 3), st.floats(0, math.pi))
@SETTINGS
def test_sphere_capsule_is_point_to_segment(p, axis, angle):
    if np.linalg.norm(axis) < 1e-3:
        axis = (0, 0, 1)
    m, d = _two("sphere", "0.2", "capsule", "0.1 0.6")
    q = _place(m, p, [1, 0, 0, 0], [0.1, -0.2, 0.3], _quat(axis, angle))
    c = C.clearance(m, d, _pair_of(m), q, 10.0)
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, _quat(axis, angle))
    z = R.reshape(3, 3)[:, 2]
    c0 = np.array([0.1, -0.2, 0.3])
    want = _point_segment(np.asarray(p), c0 - 0.6 * z, c0 + 0.6 * z) - 0.3
    if want > -0.25:  # a sphere's centre on the axis has no unique normal; depth up to the radius
        assert c.distance_m == pytest.approx(want, abs=1e-7)


@given(st.tuples(*[st.floats(-2.5, 2.5)] * 3))
@SETTINGS
def test_sphere_box_is_point_to_box(p):
    m, d = _two("sphere", "0.25", "box", "1.0 0.6 0.4")
    q = _place(m, p, [1, 0, 0, 0], [0, 0, 0], [1, 0, 0, 0])
    c = C.clearance(m, d, _pair_of(m), q, 10.0)
    assert c.distance_m == pytest.approx(_point_box(np.asarray(p), np.array([1.0, 0.6, 0.4])) - 0.25, abs=1e-6)


@pytest.mark.parametrize("height", [0.5, 0.21, 0.1])
def test_crossed_capsules_are_apart_by_their_height(height):
    m, d = _two("capsule", "0.07 1.0", "capsule", "0.05 0.8")
    q = _place(m, [0, 0, 0], _quat([0, 1, 0], math.pi / 2), [0.2, 0, height], _quat([1, 0, 0], math.pi / 2))
    assert C.clearance(m, d, _pair_of(m), q, 10.0).distance_m == pytest.approx(height - 0.12, abs=1e-9)


def test_boxes_face_to_edge_and_a_capsule_deep_in_a_box():
    m, d = _two("box", "1 1 1", "box", "0.5 0.5 0.5")
    for x in (2.5, 1.8):  # box b turned 45 deg about z: its edge faces a's face
        q = _place(m, [0, 0, 0], [1, 0, 0, 0], [x, 0.1, 0], _quat([0, 0, 1], math.pi / 4))
        assert C.clearance(m, d, _pair_of(m), q, 10.0).distance_m == pytest.approx(x - 0.5 * math.sqrt(2) - 1, abs=1e-5)
    # the paper's case: a link's capsule in the bus's mid-plane, inside its footprint. The least
    # way out is through the nearer face, 0.5 + 0.08 m; MuJoCo's capsule-box collider reports a
    # depth, not that one (0.38 m at the centre): a negative distance is a penetration, its size
    # is MuJoCo's figure
    m, d = _two("box", "1.2 1.2 0.5", "capsule", "0.08 0.9")
    q = _place(m, [0, 0, 0], [1, 0, 0, 0], [0.0, 0.0, 0], _quat([0, 1, 0], math.pi / 2))
    assert -0.58 <= C.clearance(m, d, _pair_of(m), q, 10.0).distance_m == pytest.approx(-0.38, abs=1e-6)
    q = _place(m, [0, 0, 0], [1, 0, 0, 0], [2.2, 0.2, 0], _quat([0, 1, 0], math.pi / 2))  # a tip 0.1 m from the face
    assert C.clearance(m, d, _pair_of(m), q, 10.0).distance_m == pytest.approx(0.1 - 0.08, abs=1e-6)


@given(st.tuples(*[st.floats(-3, 3)] * 3), st.tuples(*[st.floats(-1, 1)] * 3), st.floats(0, math.pi))
@SETTINGS
def test_capsule_box_apart_is_segment_to_box(p, axis, angle):
    """Apart, the distance is exact (what certification relies on): the least point-to-box
    distance along the capsule's segment (a convex function), less its radius."""
    from scipy.optimize import minimize_scalar

    if np.linalg.norm(axis) < 1e-3:
        axis = (1, 0, 0)
    m, d = _two("box", "1.0 0.6 0.4", "capsule", "0.1 0.5")
    q = _place(m, [0, 0, 0], [1, 0, 0, 0], p, _quat(axis, angle))
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, _quat(axis, angle))
    a, b = np.asarray(p) + 0.5 * R.reshape(3, 3)[:, 2], np.asarray(p) - 0.5 * R.reshape(3, 3)[:, 2]
    best = minimize_scalar(lambda t: _point_box(a + t * (b - a), np.array([1.0, 0.6, 0.4])), bounds=(0, 1),
                           method="bounded", options={"xatol": 1e-10})
    want = min(best.fun, _point_box(a, np.array([1.0, 0.6, 0.4])), _point_box(b, np.array([1.0, 0.6, 0.4]))) - 0.1
    if want > 0.01:
        assert C.clearance(m, d, _pair_of(m), q, 10.0).distance_m == pytest.approx(want, abs=1e-6)


# --- the pair set against MuJoCo's contacts -------------------------------------------------------


@st.composite
def trees(draw):
    """A random MJCF: bodies in a tree (a hinge or welded to their parent), spheres that all
    overlap, random contype/conaffinity bits, excludes, explicit pairs, the parent filter."""
    nb = draw(st.integers(1, 6))
    parents = [draw(st.integers(0, i)) for i in range(nb)]  # body i+1's parent (0: the world)
    hinge = [draw(st.booleans()) for _ in range(nb)]
    geoms = []  # (body, contype, conaffinity)
    for b in range(nb + 1):
        for _ in range(draw(st.integers(0 if b == 0 else 1, 2))):
            geoms.append((b, draw(st.integers(0, 3)), draw(st.integers(0, 3))))
    pairs_b = [(a, b) for a in range(nb + 1) for b in range(a + 1, nb + 1)]
    excludes = draw(st.lists(st.sampled_from(pairs_b), unique=True, max_size=3)) if pairs_b else []
    gpairs = [(a, b) for a in range(len(geoms)) for b in range(a + 1, len(geoms))]
    explicit = draw(st.lists(st.sampled_from(gpairs), unique=True, max_size=3)) if gpairs else []
    filterparent = draw(st.booleans())
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    xml_geoms = {b: "" for b in range(nb + 1)}
    for i, (b, ct, ca) in enumerate(geoms):
        pos = " ".join(f"{x:.3f}" for x in 0.05 * rng.standard_normal(3))
        xml_geoms[b] += f'<geom name="g{i}" type="sphere" size="1" pos="{pos}" contype="{ct}" conaffinity="{ca}"/>'

    def body(i):  # body i (1..nb)
        kids = "".join(body(j + 1) for j in range(nb) if parents[j] == i)
        joint = f'<joint name="j{i}" axis="0 0 1"/>' if hinge[i - 1] else ""
        return f'<body name="b{i}">{joint}<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>{xml_geoms[i]}{kids}</body>'

    world = xml_geoms[0] + "".join(body(j + 1) for j in range(nb) if parents[j] == 0)
    name = lambda b: "world" if b == 0 else f"b{b}"
    contact = "".join(f'<exclude body1="{name(a)}" body2="{name(b)}"/>' for a, b in excludes)
    contact += "".join(f'<pair geom1="g{a}" geom2="g{b}"/>' for a, b in explicit)
    flag = '<flag filterparent="disable"/>' if not filterparent else ""
    return (f'<mujoco><option gravity="0 0 0">{flag}</option><worldbody>{world}</worldbody>'
            f'<contact>{contact}</contact></mujoco>')


def _contacting(m) -> set[tuple[int, int]]:
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return {tuple(sorted((int(c.geom[0]), int(c.geom[1])))) for c in d.contact[:d.ncon]}


@given(trees())
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_the_pairs_are_the_ones_mujoco_collides(xml):
    m = mujoco.MjModel.from_xml_string(xml)
    assert {(p.geom1, p.geom2) for p in C.collision_pairs(m)} == _contacting(m)


def test_a_body_fixed_to_the_world_and_a_hinge_to_the_world():
    xml = """<mujoco><option gravity="0 0 0"/><worldbody><geom name="floor" type="sphere" size="1"/>
    <body name="post"><geom name="post" type="sphere" size="1"/></body>
    <body name="arm"><joint axis="0 0 1"/><geom name="arm" type="sphere" size="1"/></body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    got = {p.label for p in C.collision_pairs(m)}
    assert got == {"floor / arm", "post / arm"} and got == {f"{C.geom_label(m, a)} / {C.geom_label(m, b)}"
                                                          for a, b in _contacting(m)}
    assert C.untested_reason(m, 0, 1) == "welded together (no joint between their bodies)"


# --- the paper model: names, excludes, explicit pairs ---------------------------------------------


@pytest.fixture(scope="module")
def paper():
    return C.all_colliding(mujoco.MjModel.from_xml_path(str(PAPER_MJCF)))


def test_paper_pairs_are_those_not_parent_and_child(paper):
    pairs = C.collision_pairs(paper)
    assert [p.label for p in pairs] == ["base_box / link2_geom", "base_box / link3_geom", "link1_geom / link3_geom"]
    assert pairs[0].body1 == "base" and pairs[0].body2 == "link2" and not pairs[0].explicit
    assert C.untested_reason(paper, 0, 1) == "parent and child (MuJoCo's parent-child filter)"
    m = C.all_colliding(paper)
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_FILTERPARENT
    assert len(C.collision_pairs(m)) == 6


def test_pairs_and_exclude_narrow_by_geom_or_body_name(paper):
    assert [p.label for p in C.collision_pairs(paper, pairs=[["link3", "base"]])] == ["base_box / link3_geom"]
    assert [p.label for p in C.collision_pairs(paper, pairs=[["link3_geom", "link1"], ["base", "link2_geom"]])] == \
        ["base_box / link2_geom", "link1_geom / link3_geom"]
    assert [p.label for p in C.collision_pairs(paper, exclude=[["base_box", "link3"], ["link1", "link3"]])] == \
        ["base_box / link2_geom"]


@pytest.mark.parametrize("kw, words", [
    (dict(pairs=[["link3", "solar_array"]]), "pairs: no geom or body named 'solar_array' in the model"),
    (dict(exclude=[["nowhere", "base"]]), "exclude: no geom or body named 'nowhere' in the model"),
    (dict(pairs=[["link1", "base"]]), "pairs: link1 / base: MuJoCo never tests this pair (link1_geom / base_box: "
                                      "parent and child (MuJoCo's parent-child filter))"),
    (dict(pairs=["link1"]), "pairs: each entry is a pair [a, b] of geom or body names, not 'link1'"),
])
def test_bad_names_are_one_line(paper, kw, words):
    with pytest.raises(TaskError) as e:
        C.collision_pairs(paper, **kw)
    assert str(e.value) == words and "\n" not in str(e.value)


SERVICER = """<mujoco><compiler angle="radian"/><option gravity="0 0 0"/>
<worldbody>
 <body name="target" pos="4 2 0"><geom name="target" type="box" size="0.3 0.3 0.3"/></body>
 <body name="base"><freejoint/><inertial pos="0 0 0" mass="100" diaginertia="50 50 50"/>
  <geom name="bus" type="box" size="0.6 0.6 0.4"/>
  <body name="solar_array" pos="0 -1.6 0"><geom name="panel" type="box" size="0.2 1.0 0.02"/></body>
  <body name="link1" pos="0.8 0 0"><joint name="j1" axis="0 0 1"/><inertial pos="0.5 0 0" mass="5" diaginertia="1 1 1"/>
   <geom name="l1" type="capsule" fromto="0 0 0 1 0 0" size="0.05"/>
   <body name="link2" pos="1 0 0"><joint name="j2" axis="0 0 1"/><inertial pos="0.5 0 0" mass="5" diaginertia="1 1 1"/>
    <geom name="l2" type="capsule" fromto="0 0 0 1 0 0" size="0.05"/>
    <body name="link3" pos="1 0 0"><joint name="j3" axis="0 0 1"/><inertial pos="0.4 0 0" mass="5" diaginertia="1 1 1"/>
     <geom name="l3" type="capsule" fromto="0 0 0 0.8 0 0.1" size="0.04"/>
     <geom name="tool" type="sphere" pos="0.8 0 0.1" size="0.08"/>
     {extra}
</body></body></body></body></worldbody>
<contact><pair geom1="panel" geom2="l1"/><exclude body1="link3" body2="target"/></contact></mujoco>"""
SERVICER_CHAIN = ("base", "link1", "link2", "link3")


@pytest.fixture(scope="module")
def servicer():
    return mujoco.MjModel.from_xml_string(SERVICER.format(extra=""))


def test_an_explicit_pair_passes_the_parent_filter_and_an_exclude_removes(servicer):
    labels = [p.label for p in C.collision_pairs(servicer)]
    assert "panel / l1" in labels  # <pair>: the panel is on the base, link1's parent
    assert not any("target" in x and ("l3" in x or "tool" in x) for x in labels)  # <exclude>
    assert {"target / l1", "target / l2", "target / bus", "target / panel", "bus / l2", "panel / l2"} <= set(labels)
    explicit = [p for p in C.collision_pairs(servicer) if p.explicit]
    assert [p.label for p in explicit] == ["panel / l1"]
    assert {(p.geom1, p.geom2) for p in C.collision_pairs(servicer)} == _contacting(_overlapping())


def _overlapping():
    """The servicer with its geoms all at the origin, large enough to overlap: every tested pair
    then touches (the set MuJoCo finds is the set it tests)."""
    spec = mujoco.MjSpec.from_string(SERVICER.format(extra=""))
    for g in spec.geoms:
        g.type, g.size, g.fromto = mujoco.mjtGeom.mjGEOM_SPHERE, [5.0, 0, 0], [np.nan] * 6
    for b in spec.bodies:
        if b.name:
            b.pos = [0, 0, 0]
    for g in spec.geoms:
        g.pos = [0, 0, 0]
    return spec.compile()


def test_body_roles_and_an_obstacle_fixed_to_a_link(servicer):
    roles = C.body_roles(servicer, SERVICER_CHAIN)
    assert roles.chain == SERVICER_CHAIN and roles.base_fixed == ("solar_array",) and roles.world_fixed == ("target",)
    assert roles.role("solar_array") == "base" and roles.role("target") == "world"
    bad = mujoco.MjModel.from_xml_string(SERVICER.format(
        extra='<body name="camera"><geom name="cam" type="sphere" size="0.05"/></body>'))
    with pytest.raises(ModelError, match=r"^body 'camera' is fixed to the link 'link3': an obstacle must be fixed "
                                         r"to the base or to the world$"):
        C.body_roles(bad, SERVICER_CHAIN)
    loose = mujoco.MjModel.from_xml_string(SERVICER.format(
        extra='<body name="finger"><joint axis="0 1 0"/><geom type="sphere" size="0.05"/></body>'))
    with pytest.raises(ModelError, match=r"^body 'finger' moves on its own joints"):
        C.motion_bound(loose, SERVICER_CHAIN, C.collision_pairs(loose))


# --- the motion bound against dense sampling ------------------------------------------------------


def _points_in(m, g, rng, n=24) -> np.ndarray:
    """Points of geom ``g`` in its own frame: its extreme points and random ones inside."""
    kind = mujoco.mjtGeom(int(m.geom_type[g])).name
    s = m.geom_size[g]
    u = rng.standard_normal((n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    if kind == "mjGEOM_SPHERE":
        return s[0] * u * rng.random((n, 1)) ** (1 / 3)
    if kind == "mjGEOM_CAPSULE":
        ends = np.array([[0, 0, s[1]], [0, 0, -s[1]]]) + s[0] * u[:2]
        axis = np.c_[np.zeros((n, 2)), rng.uniform(-s[1], s[1], n)]
        return np.vstack([ends, axis + s[0] * u * rng.random((n, 1))])
    corners = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]) * s
    return np.vstack([corners, rng.uniform(-1, 1, (n, 3)) * s])


def _common_frame(m, ids, g1, g2) -> int:
    """The deepest body both geoms move with (their welds' common ancestor), 0 for the world."""
    w1, w2 = (int(m.body_weldid[m.geom_bodyid[g]]) for g in (g1, g2))
    if 0 in (w1, w2):
        return 0
    return ids[min(ids.index(w1), ids.index(w2))]


def _true_motion(m, ids, pair, qs, rng) -> float:
    """The largest displacement of geom 1's points plus geom 2's, in their common frame, along
    the configurations ``qs`` (dense samples from s = 0)."""
    d = mujoco.MjData(m)
    pts = {g: _points_in(m, g, rng) for g in (pair.geom1, pair.geom2)}
    cf = _common_frame(m, ids, pair.geom1, pair.geom2)
    track = {g: [] for g in pts}
    for q in qs:
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        for g, p in pts.items():
            world = d.geom_xpos[g] + p @ d.geom_xmat[g].reshape(3, 3).T
            track[g].append(world if cf == 0 else (world - d.xpos[cf]) @ d.xmat[cf].reshape(3, 3))
    return sum(float(np.max(np.linalg.norm(np.array(t) - t[0], axis=-1))) for t in track.values())


def _random_qpos(m, chain, rng, dtheta, dbase) -> tuple[np.ndarray, np.ndarray]:
    ids = [m.body(b).id for b in chain]
    qa = np.array(m.qpos0, float)
    qa[0:3] = rng.uniform(-1, 1, 3)
    qa[3:7] = _quat(rng.standard_normal(3), rng.uniform(0, math.pi))
    jq = [int(m.jnt_qposadr[m.body_jntadr[b]]) for b in ids[1:]]
    qa[jq] = rng.uniform(-math.pi, math.pi, len(jq))
    qb = qa.copy()
    qb[jq] += rng.uniform(-dtheta, dtheta, len(jq))
    qb[0:3] += rng.uniform(-dbase, dbase, 3)
    dq = np.zeros(4)
    mujoco.mju_mulQuat(dq, qa[3:7], _quat(rng.standard_normal(3), rng.uniform(0, dbase)))
    qb[3:7] = dq
    return qa, qb


@pytest.mark.parametrize("which", ["planar servicer", "spatial 6 joints"])
def test_the_bound_covers_every_point_along_the_segment(which, servicer):
    if which == "planar servicer":
        m, chain = servicer, SERVICER_CHAIN
    else:
        m = C.all_colliding(mujoco.MjModel.from_xml_path(str(ROOT / "mjcf" / "spatial_6dof.xml")))
        chain = ("base", "shoulder", "upper_arm", "forearm", "wrist1", "wrist2", "hand")
    pairs = C.collision_pairs(m)
    mb = C.motion_bound(m, chain, pairs)
    ids = [m.body(b).id for b in chain]
    rng = np.random.default_rng(7)
    s = np.linspace(0.0, 1.0, 41)
    d = mujoco.MjData(m)
    for _ in range(3):
        qa, qb = _random_qpos(m, chain, rng, 0.6, 0.3)
        B = mb.bound(qa, qb)
        qs = C.interpolate(m, qa, qb, s)
        dist = C.clearances(m, pairs, qs, 50.0, data=d)
        for i, p in enumerate(pairs):
            assert _true_motion(m, ids, p, qs, rng) <= B[i] + 1e-9, p.label
            # the signed distance moves by at most s B from either end
            assert np.all(np.abs(dist[:, i] - dist[0, i]) <= s * B[i] + 1e-6), p.label
            assert np.all(np.abs(dist[:, i] - dist[-1, i]) <= (1 - s) * B[i] + 1e-6), p.label


def test_the_bound_is_tight_for_a_stretched_arm_turning_at_its_shoulder(servicer):
    pairs = C.collision_pairs(servicer, pairs=[["tool", "bus"]])
    mb = C.motion_bound(servicer, SERVICER_CHAIN, pairs)
    # joint 1's lever arm to the tool: 1 + 1 + |(0.8, 0.1)| in the plane, plus its radius
    assert mb.coefficients[0, 2] == pytest.approx(2.0 + math.hypot(0.8, 0.1) + 0.08)
    assert mb.coefficients[0, :2].tolist() == [0.0, 0.0]  # the bus moves with the base: no base terms
    qa = np.array(servicer.qpos0, float)
    qb = qa.copy()
    qb[7] = 0.01
    s = np.linspace(0, 1, 11)
    true = _true_motion(servicer, [servicer.body(b).id for b in SERVICER_CHAIN], pairs[0],
                        C.interpolate(servicer, qa, qb, s), np.random.default_rng(0))
    assert 0.97 * mb.bound(qa, qb)[0] <= true <= mb.bound(qa, qb)[0]


def test_the_base_terms_count_against_the_world_only(servicer):
    pairs = C.collision_pairs(servicer, pairs=[["target", "bus"], ["target", "l2"], ["bus", "l2"]])
    mb = C.motion_bound(servicer, SERVICER_CHAIN, pairs)
    by = {p.label: row for p, row in zip(pairs, mb.coefficients)}
    assert by["target / bus"][0] == 1.0 and by["target / bus"][1] == pytest.approx(math.sqrt(0.36 + 0.36 + 0.16))
    assert by["target / l2"][2] > by["target / l2"][3] > 0 and by["target / l2"][4] == 0
    assert by["bus / l2"][:2].tolist() == [0.0, 0.0]
    qa = np.array(servicer.qpos0, float)
    qb = qa.copy()
    qb[0:3] = [0.3, 0.4, 0]
    assert mb.travel(qa, qb)[:2].tolist() == pytest.approx([0.5, 0.0])


# --- certification --------------------------------------------------------------------------------


def test_certify_uses_both_ends():
    cert = C.certify([[1.0], [1.0], [0.2]], [[0.5], [0.4]], margin_m=0.4)
    assert cert.lower_m.tolist() == pytest.approx([0.75, 0.2]) and cert.failing == (1,) and cert.below == (2,)
    assert not cert.certified and cert.first_failure == 1
    assert C.certify([[1.0], [1.0]], [[0.5]], 0.7).certified
    with pytest.raises(ValueError, match="margin_m"):
        C.certify([[1.0], [1.0]], [[0.5]], -0.1)


def test_a_collision_between_two_samples_is_caught(servicer):
    """The bent arm turns 218 deg at its shoulder in one segment, both ends clear of the solar
    array: link 2 passes through it in between. The certificate fails, and bisecting finds a
    configuration inside the margin."""
    pairs = C.collision_pairs(servicer, pairs=[["l2", "panel"], ["l3", "panel"], ["tool", "panel"]])
    mb = C.motion_bound(servicer, SERVICER_CHAIN, pairs)
    qa = np.array(servicer.qpos0, float)
    qa[7:10] = [0.6, -math.pi / 2, 0.0]
    qb = qa.copy()
    qb[7] = -3.2
    d = C.clearances(servicer, pairs, np.array([qa, qb]), 10.0)
    assert d.min() > 0.1
    dense = C.clearances(servicer, pairs, C.interpolate(servicer, qa, qb, np.linspace(0, 1, 201)), 10.0)
    assert dense.min() < 0  # the arm does pass through the panel
    cert = C.certify_path(servicer, mb, np.array([qa, qb]), 0.05)
    assert not cert.certified and cert.failing == (0,) and cert.below == () and cert.lower_m[0] < 0.05
    assert cert.evaluations > 2 and cert.violations
    seg, s, clear, j = cert.violations[0]
    assert seg == 0 and 0 < s < 1 and clear < 0.05 and pairs[j].name1 == "panel"
    again = C.clearances(servicer, pairs, C.interpolate(servicer, qa, qb, [s]), 10.0)[0]
    assert again.min() == pytest.approx(clear)


def test_a_clear_path_is_certified_and_is_clear_densely(servicer):
    pairs = C.collision_pairs(servicer)
    mb = C.motion_bound(servicer, SERVICER_CHAIN, pairs)
    qa = np.array(servicer.qpos0, float)
    qa[7:10] = [0.9, -0.5, -0.6]
    qb = qa.copy()
    qb[7:10] = [0.4, -0.9, -0.9]
    qs = C.interpolate(servicer, qa, qb, np.linspace(0, 1, 5))
    cert = C.certify_path(servicer, mb, qs, 0.05)
    assert cert.certified, cert
    dense = C.clearances(servicer, pairs, C.interpolate(servicer, qa, qb, np.linspace(0, 1, 401)), 10.0)
    assert dense.min() >= 0.05 and cert.lower_m.min() <= dense.min()


def test_chain_qpos_puts_the_centre_of_mass_at_the_origin(paper):
    chain = ("base", "link1", "link2", "link3")
    q = C.chain_qpos(paper, chain, np.radians([[30.0, 90.0, -30.0]]), [1, 0, 0, 0])
    key = paper.key("paper_start").qpos
    assert np.allclose(q[0], key, atol=1e-12)
