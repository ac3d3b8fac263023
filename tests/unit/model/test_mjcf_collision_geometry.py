"""Every model in mjcf/ declares collision geometry, and giving it that geometry changed neither its
mass properties nor its kinematics.

- each model has contacts on and geoms whose contype/conaffinity collide, so that MuJoCo tests
  some pair of them (rsplan.model.collision.collision_pairs);
- the planar arms are layered, each link in its own plane above the bus as their files' comments
  say: every pair MuJoCo tests is ruled out by its heights (rsplan.planners.collision_stage), and
  each link's capsule still runs, in the plane, from its joint to the next;
- the spatial arms start clear of themselves and their bus at their "start" keyframe;
- the mass properties (body_mass, body_ipos, body_inertia, body_iquat) and the kinematics
  (body_pos, body_quat, jnt_axis, site_pos) of the models whose geometry was changed are pinned
  below: the values MuJoCo compiled from these files when their geoms were visual only (contacts
  off, contype/conaffinity 0, every capsule in the joint plane z = 0), computed before the geoms
  were moved and given contype/conaffinity 1.
"""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from rs_helpers import ROOT

MODELS = sorted((ROOT / "mjcf").glob("*.xml"))

I = [1.0, 0.0, 0.0, 0.0]  # the identity quaternion
S = 0.7071067811865476  # cos 45 deg (MuJoCo's 0.7071067811865475 for sin 45 deg is within 1e-15)

# Compiled by MuJoCo from mjcf/<name>.xml as it was with visual-only geoms (see the docstring).
BEFORE = {
    "ffsm_4dof": {
        "body_mass": [0.0, 800.0, 14.0, 14.0, 8.0, 5.0],
        "body_ipos": [[0, 0, 0], [0, 0, 0], [1.0, 0, 0], [1.0, 0, 0], [0.6, 0, 0], [0.3, 0, 0]],
        "body_inertia": [[0, 0, 0], [493.3333333333333, 493.3333333333333, 645.3333333333334],
                         [0.02, 4.666666666666667, 4.666666666666667], [0.02, 4.666666666666667, 4.666666666666667],
                         [0.02, 0.96, 0.96], [0.02, 0.15, 0.15]],
        "body_iquat": [I] * 6,
        "body_pos": [[0, 0, 0], [0, 0, 0], [1.3, 0, 0], [2.0, 0, 0], [2.0, 0, 0], [1.2, 0, 0]],
        "body_quat": [I] * 6,
        "jnt_axis": [[0, 0, 1]] * 5,
        "site_pos": [[0.6, 0, 0]],
    },
    "ffsm_6dof": {
        "body_mass": [0.0, 1500.0, 12.0, 12.0, 9.0, 9.0, 6.0, 3.0],
        "body_ipos": [[0, 0, 0], [0, 0, 0], [0.75, 0, 0], [0.75, 0, 0], [0.6, 0, 0], [0.6, 0, 0], [0.4, 0, 0],
                      [0.2, 0, 0]],
        "body_inertia": [[0, 0, 0], [1345.0, 1345.0, 1690.0], [0.02, 2.25, 2.25], [0.02, 2.25, 2.25],
                         [0.02, 1.08, 1.08], [0.02, 1.08, 1.08], [0.02, 0.32, 0.32], [0.02, 0.04, 0.04]],
        "body_iquat": [I] * 8,
        "body_pos": [[0, 0, 0], [0, 0, 0], [1.5, 0, 0], [1.5, 0, 0], [1.5, 0, 0], [1.2, 0, 0], [1.2, 0, 0],
                     [0.8, 0, 0]],
        "body_quat": [I] * 8,
        "jnt_axis": [[0, 0, 1]] * 7,
        "site_pos": [[0.4, 0, 0]],
    },
    "servicer_5dof": {
        "body_mass": [0.0, 30.0, 2.0, 2.0, 1.5, 1.2, 1.0],
        "body_ipos": [[0, 0, 0], [0, 0, 0], [0.25, 0, 0], [0.25, 0, 0], [0.2, 0, 0], [0.175, 0, 0], [0.15, 0, 0]],
        "body_inertia": [[0, 0, 0], [1.525, 1.525, 1.8], [0.001, 0.041667, 0.041667], [0.001, 0.041667, 0.041667],
                         [0.001, 0.02, 0.02], [0.001, 0.01225, 0.01225], [0.001, 0.0075, 0.0075]],
        "body_iquat": [I] * 7,
        "body_pos": [[0, 0, 0], [0, 0, 0], [0.35, 0, 0], [0.5, 0, 0], [0.5, 0, 0], [0.4, 0, 0], [0.35, 0, 0]],
        "body_quat": [I] * 7,
        "jnt_axis": [[0, 0, 1]] * 6,
        "site_pos": [[0.3, 0, 0]],
    },
    "spatial_6dof": {
        "body_mass": [0.0, 2400.0, 25.0, 35.0, 28.0, 12.0, 10.0, 30.0],
        "body_ipos": [[0, 0, 0], [0.03, -0.02, -0.05], [0.0, 0.01, 0.1], [0.45, 0.02, 0.0], [0.38, 0.0, -0.015],
                      [0.03, 0.0, 0.01], [0.05, 0.01, 0.0], [0.2, 0.01, 0.01]],
        "body_inertia": [[0, 0, 0], [1768.0, 1768.0, 1600.0], [0.3, 0.3, 0.2], [0.15, 2.4, 2.4], [0.1, 1.5, 1.5],
                         [0.05, 0.06, 0.04], [0.04, 0.05, 0.05], [0.2, 0.4, 0.4]],
        "body_iquat": [I] * 8,
        "body_pos": [[0, 0, 0], [0, 0, 0], [0.7, 0.3, 1.1], [0, 0, 0.2], [0.9, 0, 0], [0.8, 0, 0], [0, 0, 0],
                     [0, 0, 0]],
        "body_quat": [I, I, I, [S, 0, -S, 0], I, [S, S, 0, 0], I, I],
        "jnt_axis": [[0, 0, 1], [0, 0, 1], [0, 1, 0], [0, 1, 0], [0, 0, 1], [0, 1, 0], [1, 0, 0]],
        "site_pos": [[0.35, 0, 0]],
    },
    "spatial_7dof": {
        "body_mass": [0.0, 250.0, 4.0, 4.0, 10.0, 8.0, 3.0, 3.0, 5.0],
        "body_ipos": [[0, 0, 0], [0.02, 0.01, -0.03], [0.0, 0.01, 0.075], [0.005, 0.0, 0.07], [0.55, 0.0, 0.02],
                      [0.5, -0.015, 0.0], [0.0, -0.07, 0.005], [0.005, -0.07, 0.0], [0.0, -0.09, 0.01]],
        "body_inertia": [[0, 0, 0], [37.71, 46.88, 50.83], [0.012, 0.012, 0.008], [0.012, 0.012, 0.008],
                         [0.02, 1.01, 1.01], [0.015, 0.67, 0.67], [0.006, 0.003, 0.006], [0.006, 0.003, 0.006],
                         [0.018, 0.006, 0.018]],
        "body_iquat": [I, [0.9961946980917455, 0.0, 0.0, 0.08715574274765817], I, I, I, I, I, I, I],
        "body_pos": [[0, 0, 0], [0, 0, 0], [0.3, 0.5, 0.2], [0, 0, 0.15], [0, 0, 0.15], [1.1, 0, 0], [1.0, 0, 0],
                     [0, -0.15, 0], [0, -0.15, 0]],
        "body_quat": [I, I, [S, -S, 0, 0], I, [S, 0, -S, 0], I, [S, 0, 0, S], I, I],
        "jnt_axis": [[0, 0, 1], [0, 0, 1], [1, 0, 0], [0, 1, 0], [0, 1, 0], [1, 0, 0], [0, 0, 1], [0, -1, 0]],
        "site_pos": [[0, -0.2, 0]],
    },
}
BEFORE["ffsm_4dof_limited"] = BEFORE["ffsm_4dof"]  # the same masses, inertias and geometry

# The planar arms, their chains (base first) and the least height gap of a pair MuJoCo tests.
PLANAR = {
    "ffsm_3dof": (("base", "link1", "link2", "link3"), 0.20),
    "ffsm_3dof_limited": (("base", "link1", "link2", "link3"), 0.20),
    "ffsm_4dof": (("base", "link1", "link2", "link3", "link4"), 0.18),
    "ffsm_4dof_limited": (("base", "link1", "link2", "link3", "link4"), 0.18),
    "ffsm_6dof": (("base", "link1", "link2", "link3", "link4", "link5", "link6"), 0.16),
    "servicer_5dof": (("hub", "upper_arm", "fore_arm", "wrist_a", "wrist_b", "tool"), 0.08),
}
SPATIAL = {"spatial_6dof": 12, "spatial_6dof_bus": 12, "spatial_7dof": 21}  # pairs MuJoCo tests


def _model(name: str):
    return mujoco.MjModel.from_xml_path(str(ROOT / "mjcf" / f"{name}.xml"))


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.name)
def test_every_model_declares_collision_geometry(path):
    from rsplan.model.collision import collision_pairs

    m = mujoco.MjModel.from_xml_path(str(path))
    assert not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT, "contacts are disabled"
    assert np.any((m.geom_contype != 0) | (m.geom_conaffinity != 0)), "no geom collides"
    assert collision_pairs(m), "MuJoCo tests no pair of geoms"


@pytest.mark.parametrize("name", sorted(BEFORE))
def test_mass_properties_and_kinematics_are_those_of_before(name):
    m = _model(name)
    for field, expected in BEFORE[name].items():
        np.testing.assert_allclose(getattr(m, field), np.array(expected, float), rtol=0, atol=1e-15, err_msg=field)


def _in_plane_segment(m, g):
    """The capsule's axis end points (x, y) in its body's frame, and its heights (z)."""
    half = float(m.geom_size[g][1])
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, m.geom_quat[g])
    axis = R.reshape(3, 3)[:, 2]
    p = m.geom_pos[g]
    return p - half * axis, p + half * axis


@pytest.mark.parametrize("name", sorted(PLANAR))
def test_the_planar_arms_are_layered_apart(name):
    from rsplan.planners.collision_stage import collision_set
    from rsplan.tasks.collision import CollisionSpec

    chain, gap = PLANAR[name]
    m = _model(name)
    cs = collision_set(m, chain, CollisionSpec(margin_m=gap - 1e-9), name, planar=True)
    assert cs.pairs == () and cs.ruled_out, cs  # every pair MuJoCo tests: heights apart
    tight = collision_set(m, chain, CollisionSpec(margin_m=gap + 1e-9), name, planar=True)
    assert tight.pairs, tight  # the least gap is the one stated

    heights, base_top = [], None
    ids = [m.body(b).id for b in chain]
    for k, b in enumerate(ids):
        (g,) = range(int(m.body_geomadr[b]), int(m.body_geomadr[b]) + int(m.body_geomnum[b]))
        if k == 0:
            assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
            base_top = float(m.geom_pos[g][2] + m.geom_size[g][2])
            continue
        assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE
        a, e = _in_plane_segment(m, g)
        assert a[2] == pytest.approx(e[2], abs=1e-12)  # lying in a plane z = const
        # In the plane, from its joint to the next (the child body's origin or the end-effector site).
        nxt = m.body_pos[ids[k + 1]] if k + 1 < len(ids) else m.site_pos[int(np.flatnonzero(m.site_bodyid == b)[0])]
        np.testing.assert_allclose(sorted([a[0], e[0]]), [0.0, nxt[0]], atol=1e-12)
        np.testing.assert_allclose([a[1], e[1]], [0.0, 0.0], atol=1e-12)
        r = float(m.geom_size[g][0])
        heights.append((a[2] - r, a[2] + r))
    # Each link in its own plane, above the bus and above the link before it.
    assert heights[0][0] > base_top
    for lo_hi, nxt in zip(heights, heights[1:]):
        assert nxt[0] > lo_hi[1]


@pytest.mark.parametrize("name", sorted(SPATIAL))
def test_the_spatial_arms_start_clear(name):
    from rsplan.model.collision import clearances, collision_pairs

    m = _model(name)
    pairs = collision_pairs(m)
    assert len(pairs) == SPATIAL[name], [p.label for p in pairs]
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    dist = clearances(m, pairs, d.qpos[None].copy(), 10.0, data=d)[0]
    assert dist.min() > 0.08, dict(zip([p.label for p in pairs], dist))


def test_the_through_bus_model_is_the_6dof_arm_under_its_own_name():
    def body(name):
        text = (ROOT / "mjcf" / f"{name}.xml").read_text()
        return text[text.index("<mujoco model="):].replace(f'<mujoco model="{name}">', "<mujoco>")

    assert body("spatial_6dof_bus") == body("spatial_6dof")
