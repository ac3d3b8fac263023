"""Every model in mjcf/ compiles and steps without MuJoCo warnings; the paper model matches
Tables 1-2 of the paper and its `paper_start` keyframe."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from rs_helpers import PAPER_MJCF, ROOT

MODELS = sorted((ROOT / "mjcf").glob("*.xml"))


def test_there_are_models():
    assert PAPER_MJCF in MODELS


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.name)
def test_compiles_and_steps_without_warnings(path):
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    if m.nkey:
        mujoco.mj_resetDataKeyframe(m, d, 0)
    # Some joint motion, so that stepping exercises the dynamics and not just a body at rest.
    rng = np.random.default_rng(0)
    d.qvel[:] = 0.05 * rng.standard_normal(m.nv)
    for _ in range(100):
        mujoco.mj_step(m, d)
    counts = {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(d.warning)}
    assert sum(counts.values()) == 0, counts
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))


@pytest.fixture(scope="module")
def paper():
    return mujoco.MjModel.from_xml_path(str(PAPER_MJCF))


def _body(m, name):
    i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
    assert i >= 0, name
    return i


def test_paper_start_keyframe(paper):
    m = paper
    d = mujoco.MjData(m)
    k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "paper_start")
    assert k >= 0
    mujoco.mj_resetDataKeyframe(m, d, k)
    np.testing.assert_allclose(d.qpos[7:10], np.radians([30.0, 90.0, -30.0]), rtol=0, atol=1e-12)
    w, x, y, z = d.qpos[3:7]
    assert abs(x) < 1e-15 and abs(y) < 1e-15
    assert abs(2 * math.atan2(z, w)) < 1e-15  # base yaw 0
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    base = _body(m, "base")
    assert base == 1
    assert np.linalg.norm(d.subtree_com[base]) < 1e-12
    # The CoM is the mass-weighted mean of the centroids (an independent recomputation).
    com = (m.body_mass[:, None] * d.xipos).sum(axis=0) / m.body_mass.sum()
    assert np.linalg.norm(com) < 1e-12


def _izz(m, b):
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, m.body_iquat[b])
    R = R.reshape(3, 3)
    return (R @ np.diag(m.body_inertia[b]) @ R.T)[2, 2]


def test_paper_tables_1_2(paper):
    m = paper
    names = ["base", "link1", "link2", "link3"]
    ids = [_body(m, n) for n in names]
    # Table 2: masses and inertias about z.
    np.testing.assert_allclose([m.body_mass[i] for i in ids], [600, 10, 10, 10], rtol=0, atol=1e-12)
    np.testing.assert_allclose([_izz(m, i) for i in ids], [900, 5 / 12, 11.25, 10 / 3], rtol=1e-15, atol=1e-12)
    assert m.body_mass.sum() == pytest.approx(630.0, abs=1e-12)  # M
    # Table 2: a_i = [1, 0] (joint -> centroid) and b_i (centroid -> next joint).
    for i in ids[1:]:
        np.testing.assert_allclose(m.body_ipos[i], [1.0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(m.body_ipos[ids[0]], [0, 0, 0], atol=1e-15)
    # Table 1: the joint spacings a_{i-1} = 1.5, 123/61, 123/62 m; the end link is 2 m.
    for i, a in zip(ids[1:], [1.5, 123 / 61, 123 / 62]):
        np.testing.assert_allclose(m.body_pos[i], [a, 0, 0], rtol=0, atol=1e-15)
        np.testing.assert_allclose(m.body_quat[i], [1, 0, 0, 0], atol=0)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
    assert site >= 0 and m.site_bodyid[site] == ids[3]
    np.testing.assert_allclose(m.site_pos[site], [2.0, 0, 0], atol=1e-15)


def test_paper_physics(paper):
    m = paper
    np.testing.assert_array_equal(m.opt.gravity, [0, 0, 0])
    assert not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT  # the geoms collide (layered apart)
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    for j in range(1, 4):
        assert m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_array_equal(m.jnt_axis[j], [0, 0, 1])
    np.testing.assert_array_equal(m.dof_damping, 0)
    np.testing.assert_array_equal(m.dof_armature, 0)
    np.testing.assert_array_equal(m.dof_frictionloss, 0)
    # Geoms are the collision geometry, with no mass of their own (explicit <inertial>), layered as
    # the file says: every pair MuJoCo tests is ruled out by its heights (0.2 m apart at least).
    np.testing.assert_array_equal(m.geom_contype, 1)
    np.testing.assert_array_equal(m.geom_conaffinity, 1)
    from rsplan.planners.collision_stage import collision_set
    from rsplan.tasks.collision import CollisionSpec

    cs = collision_set(m, ("base", "link1", "link2", "link3"), CollisionSpec(margin_m=0.19), "paper", planar=True)
    assert cs.pairs == () and len(cs.ruled_out) == 3, cs
    assert {lab for lab, _ in cs.ruled_out} == {"base_box / link2_geom", "base_box / link3_geom",
                                                 "link1_geom / link3_geom"}
    tight = collision_set(m, ("base", "link1", "link2", "link3"), CollisionSpec(margin_m=0.21), "paper", planar=True)
    assert [p.label for p in tight.pairs] == ["base_box / link2_geom", "link1_geom / link3_geom"], tight  # 0.20 m
    assert [lab for lab, _ in tight.ruled_out] == ["base_box / link3_geom"]  # 0.38 m apart
