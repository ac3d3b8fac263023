"""rsplan.planar.clearance: a planar chain's pair distances in its plane, against MuJoCo's
mj_geomDistance where the shapes are apart and against a brute-force sampling of the shapes
where they overlap, and the cells it prunes."""
from __future__ import annotations

import functools
from pathlib import Path

import mujoco
import numpy as np
import pytest

from rsplan.core import rotation
from rsplan.model.collision import chain_qpos, clearances
from rsplan.planar.chain import chain_from_mjmodel
from rsplan.planar.clearance import distances, planar_pairs
from rsplan.planners.collision_stage import collision_set
from rsplan.tasks.collision import CollisionSpec

PAPER = Path(__file__).resolve().parents[3] / "mjcf" / "ffsm_3dof.xml"
# The paper arm with link 1 lifted into link 3's plane (a self-collision pair), and three
# obstacles on the bus in the links' planes: an upright cylinder, a box turned about z and a ball.
OBSTACLES = ('<geom name="antenna" type="cylinder" pos="0.3 0.6 0.85" size="0.15 0.35"/>'
             '<geom name="panel" type="box" pos="-0.6 -0.5 0.9" size="0.3 0.1 0.4" euler="0 0 0.5"/>'
             '<geom name="ball" type="sphere" pos="0.7 -0.7 0.96" size="0.12"/>')


@functools.lru_cache(maxsize=None)
def _model():
    text = PAPER.read_text().replace('<geom name="base_box"', OBSTACLES + '<geom name="base_box"')
    text = text.replace('fromto="0 0 0.6 2.0163934426229506 0 0.6"', 'fromto="0 0 0.96 2.0163934426229506 0 0.96"')
    m = mujoco.MjModel.from_xml_string(text.replace('file="', 'file="'))
    chain = chain_from_mjmodel(m, "base", "end_effector")
    pairs = collision_set(m, chain.body_names, CollisionSpec(), "test", planar=True).pairs
    return m, chain, pairs, planar_pairs(m, chain, pairs)


def _configs(n=1500, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, (n, 3)), rng.uniform(-1, 1, n)


def test_every_pair_whose_heights_meet_is_measured():
    m, chain, pairs, pp = _model()
    assert set(pp.labels) == {p.label for p in pairs} and not pp.skipped
    assert {"antenna / link2_geom", "panel / link3_geom", "ball / link3_geom", "link1_geom / link3_geom"} <= set(pp.labels)


def test_apart_the_distances_are_mujocos_or_a_lower_bound():
    """Equal to MuJoCo's where each shape's middle height lies inside the other's heights (the
    closest points then share a height); a lower bound where they only partly overlap in height
    (the ball's bottom against link 2's top: seen from above, the distance only shrinks)."""
    m, chain, pairs, pp = _model()
    theta, yaw = _configs()
    ours = distances(pp, theta)
    theirs = clearances(m, list(pairs), chain_qpos(m, chain.body_names, theta, rotation.from_yaw(yaw)), 10.0)
    apart = (ours > 1e-6) & (theirs > 1e-6)
    assert apart.mean() > 0.8
    assert np.all(ours[apart] <= theirs[apart] + 1e-9)
    same = np.array([p.label != "ball / link2_geom" for p in pairs])
    sel = apart & same[None]
    np.testing.assert_allclose(ours[sel], theirs[sel], atol=1e-9)
    assert np.abs(ours - theirs)[apart & ~same[None]].max() > 1e-3  # the partial-height pair differs


def _brute(m, data, g1, g2, samples=1201) -> float:
    """The least distance between the two geoms, from points along each one's axis (a capsule's
    segment, a sphere's or an upright cylinder's centre, every point of a box's or cylinder's
    solid seen from the other's axis): exact for the round shapes, a sampling for the box."""
    def axis_points(g):
        c, R, s = data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3), m.geom_size[g]
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
            t = np.linspace(-1, 1, samples)[:, None]
            return c + t * s[1] * R[:, 2], s[0]
        return c[None], s[0]

    def to_solid(g, P):
        c, R, s = data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3), m.geom_size[g]
        loc = (P - c) @ R
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
            return np.linalg.norm(np.maximum(np.abs(loc) - s, 0), axis=1)
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER:
            radial = np.maximum(np.hypot(loc[:, 0], loc[:, 1]) - s[0], 0)
            return np.hypot(radial, np.maximum(np.abs(loc[:, 2]) - s[1], 0))
        P2, r2 = axis_points(g)
        return np.min(np.linalg.norm(P[:, None] - P2[None], axis=2), axis=1) - r2

    a_round = m.geom_type[g1] in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_SPHERE)
    ga, gb = (g1, g2) if a_round else (g2, g1)
    P, r = axis_points(ga)
    return float(to_solid(gb, P).min() - r)


def test_overlap_is_what_a_brute_force_sampling_finds():
    """Near contact and inside, rsplan's distance against a brute-force sampling of the shapes:
    never apart where they overlap, and equal for the pairs that share a height (MuJoCo's own
    capsule-box distance reports some capsules that cross a thin box as apart, 0.08% of these
    configurations: the reason for this check)."""
    m, chain, pairs, pp = _model()
    theta, yaw = _configs(200, seed=3)
    ours = distances(pp, theta)
    q = chain_qpos(m, chain.body_names, theta, rotation.from_yaw(yaw))
    data = mujoco.MjData(m)
    checked = 0
    for k in range(len(theta)):
        for i, p in enumerate(pairs):
            if ours[k, i] > 0.05:
                continue
            data.qpos[:] = q[k]
            mujoco.mj_kinematics(m, data)
            brute = _brute(m, data, p.geom1, p.geom2)
            assert ours[k, i] <= brute + 1e-6, (p.label, ours[k, i], brute)  # never apart where they overlap
            if p.label != "ball / link2_geom":
                assert (ours[k, i] <= 1e-9) == (brute <= 1e-6), (p.label, ours[k, i], brute)
                if ours[k, i] > 1e-9:
                    assert abs(ours[k, i] - brute) < 1e-6
            checked += 1
    assert checked > 40


def test_a_box_rotated_out_of_the_plane_is_left_to_the_certification():
    text = PAPER.read_text().replace('<geom name="base_box"', '<geom name="tilted" type="box" pos="0 0 0.8" '
                                     'size="0.2 0.2 0.2" euler="0.3 0 0"/><geom name="base_box"')
    m = mujoco.MjModel.from_xml_string(text)
    chain = chain_from_mjmodel(m, "base", "end_effector")
    pairs = collision_set(m, chain.body_names, CollisionSpec(), "test", planar=True).pairs
    pp = planar_pairs(m, chain, pairs)
    assert "tilted / link2_geom" in pp.skipped and "tilted / link2_geom" not in pp.labels


@pytest.mark.parametrize("margin", [0.0, 0.2])
def test_the_pruned_cells_are_the_ones_whose_configuration_comes_too_close(margin):
    from rsplan.planar.attitude import annulus
    from rsplan.planar.clearance import prune_collisions
    from rsplan.planar.ik import ik3
    from rsplan.planar.kinds import make_kinematics
    from rsplan.core.grid import GridSpec

    m, chain, pairs, pp = _model()
    kin = make_kinematics(chain)
    grid = GridSpec(size=(16.0, 16.0, 2 * np.pi), cells=(24, 24, 12), base_step=np.radians(5.0))
    free = np.ones(grid.shape, dtype=bool)
    attitudes = np.radians([-5.0, 0.0, 5.0])
    kept, removed = prune_collisions(kin, grid, free, attitudes, 1.0, pp, margin)
    assert removed == int((~kept).sum()) and 0 < removed < kept.size
    flat = np.arange(grid.total)
    centres = grid.centre_of(np.stack(np.unravel_index(flat, grid.shape), axis=-1))
    ok_all = np.ones(len(flat), dtype=bool)
    for psi0 in attitudes:
        th, ok = ik3(kin, centres, np.full(len(centres), psi0), 1.0)
        d = np.full(len(flat), -1.0)
        d[ok] = distances(pp, th[ok]).min(axis=1)
        ok_all &= ok & (d >= margin)
    np.testing.assert_array_equal(kept.reshape(-1), ok_all)
    assert annulus(kin) is not None
