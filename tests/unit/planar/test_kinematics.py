"""Forward map (Eq. 27-28), generalized Jacobian J_g (Eq. 54) and base coupling J_bm (Eq. 53)
against MuJoCo and finite differences, on random configurations of random planar chains."""
from __future__ import annotations

import numpy as np
import pytest

from rs_helpers import MjOracle, paper_kin, random_chain, wrap
from rsplan.planar.kinds import make_kinematics
from rsplan.planar.kinematics import angular_momentum_inertia, centroids, forward, jacobians
from rsplan.planar.chain import chain_from_mjmodel

SEEDS = range(24)  # alternately free and planar bases, n = 2..5


def _case(seed):
    rng = np.random.default_rng(1000 + seed)
    rc = random_chain(rng, base="free" if seed % 2 == 0 else "planar")
    o = MjOracle.of(rc)
    kin = make_kinematics(chain_from_mjmodel(o.m))
    return rng, rc, o, kin


def _configs(rng, n, k=8):
    return rng.uniform(-np.pi, np.pi, (k, n)), rng.uniform(-np.pi, np.pi, k)


def test_random_chains_cover_the_intended_variety():
    ns, signs, kinds = set(), set(), set()
    for seed in SEEDS:
        _, rc, _, kin = _case(seed)
        ns.add(kin.n)
        signs.update(kin.chain.signs.tolist())
        kinds.add(kin.chain.base_kind)
        assert np.any(np.abs(kin.chain.link_vectors[:, 1]) > 1e-3)  # not all along x
    assert ns == {2, 3, 4, 5} and signs == {-1.0, 1.0} and kinds == {"free", "planar"}


@pytest.mark.parametrize("seed", SEEDS)
def test_forward_matches_mujoco(seed):
    rng, rc, o, kin = _case(seed)
    th, ps = _configs(rng, rc.n)
    got = forward(kin, th, ps)  # batched
    for i in range(len(ps)):
        o.set_state(th[i], ps[i], base_xy=rng.uniform(-3, 3, 2))
        want = o.pose()
        np.testing.assert_allclose(got[i, :2], want[:2], atol=1e-12)
        assert abs(wrap(got[i, 2] - want[2])) < 1e-12
        assert -np.pi <= got[i, 2] < np.pi
        np.testing.assert_allclose(forward(kin, th[i], ps[i]), got[i], atol=1e-15)  # unbatched


@pytest.mark.parametrize("seed", SEEDS)
def test_centroids_match_mujoco(seed):
    rng, rc, o, kin = _case(seed)
    th, ps = _configs(rng, rc.n, 4)
    got = centroids(kin, th, ps)
    for i in range(len(ps)):
        o.set_state(th[i], ps[i])
        np.testing.assert_allclose(got[i], o.centroids(), atol=1e-12)
        # And the centroids' mass-weighted sum is the CoM itself (Eq. 57).
        np.testing.assert_allclose(kin.chain.masses @ got[i], 0.0, atol=1e-10)


@pytest.mark.parametrize("seed", SEEDS)
def test_jacobians_match_mujoco_momentum(seed):
    """J_g and J_bm against a Jacobian assembled from mj_jacSubtreeCom (P = M J_com qvel),
    mj_angmomMat (L about the system CoM) and mj_jacSite: zero momentum H qvel = 0 fixes the
    base rates, and the site velocity must equal J_g theta_dot."""
    rng, rc, o, kin = _case(seed)
    th, ps = _configs(rng, rc.n, 4)
    J = jacobians(kin, th, ps)
    for i in range(len(ps)):
        o.set_state(th[i], ps[i])
        Jg, Jpsi, Jv = o.generalized_jacobian()
        np.testing.assert_allclose(J.Jg[i], Jg, atol=1e-11)
        np.testing.assert_allclose(J.Jbm_psi[i], Jpsi, atol=1e-12)
        np.testing.assert_allclose(J.Jbm_v[i], Jv, atol=1e-12)
        # One random joint rate, end to end, including the out-of-plane base rates.
        td = rng.standard_normal(rc.n)
        qvel = o.zero_momentum(td)
        if rc.base == "free":
            np.testing.assert_allclose(qvel[[2, 3, 4]], 0.0, atol=1e-12)  # vz, wx, wy
        np.testing.assert_allclose(np.abs(o.momentum_matrix() @ qvel).max(), 0.0, atol=1e-9)
        np.testing.assert_allclose(o.site_velocity(qvel), J.Jg[i] @ td, atol=1e-11)
        assert o.base_yaw_rate(qvel) == pytest.approx(J.Jbm_psi[i] @ td, abs=1e-12)


def test_mujoco_angular_momentum_matrix_is_about_the_com():
    """Guard the oracle: mj_angmomMat's rows are the subtree angular momentum mj_subtreeVel
    reports, for an arbitrary (not momentum-free) qvel."""
    import mujoco

    rng, rc, o, kin = _case(1)
    o.set_state(rng.uniform(-3, 3, rc.n), 0.4)
    qv = rng.standard_normal(o.m.nv)
    o.d.qvel[:] = qv
    mujoco.mj_forward(o.m, o.d)
    mujoco.mj_subtreeVel(o.m, o.d)
    L = o.momentum_matrix()[3:]
    np.testing.assert_allclose(L @ qv, o.d.subtree_angmom[o.base], atol=1e-10)


def _fd_along_momentum(kin, th, ps, td, eps=1e-6):
    """Central difference of xi along theta + e td, Psi0 + e (J_bm_psi . td)."""
    J = jacobians(kin, th, ps)
    pd = J.Jbm_psi @ td
    f = lambda e: forward(kin, th + e * td, ps + e * pd, wrap=False)  # noqa: E731
    return (f(eps) - f(-eps)) / (2 * eps), J


@pytest.mark.parametrize("seed", SEEDS)
def test_jg_against_finite_differences(seed):
    rng, rc, o, kin = _case(seed)
    th, ps = _configs(rng, rc.n, 4)
    for i in range(len(ps)):
        td = rng.standard_normal(rc.n)
        fd, J = _fd_along_momentum(kin, th[i], ps[i], td)
        np.testing.assert_allclose(J.Jg @ td, fd, atol=1e-7)
        # The partial Jacobians too.
        e = 1e-6
        dpsi = (forward(kin, th[i], ps[i] + e, wrap=False) - forward(kin, th[i], ps[i] - e, wrap=False)) / (2 * e)
        np.testing.assert_allclose(J.J_psi, dpsi, atol=1e-7)


@pytest.mark.parametrize("seed", SEEDS[:8])
def test_zero_angular_momentum_by_finite_differences(seed):
    """Independently of MuJoCo: move along (td, J_bm_psi . td), differentiate the centroids
    numerically, and sum I_i phi_dot_i + m_i r_i x r_i_dot: it must vanish (Eq. 51-52)."""
    rng, rc, o, kin = _case(seed)
    ch = kin.chain
    th = rng.uniform(-np.pi, np.pi, rc.n)
    ps = rng.uniform(-np.pi, np.pi)
    td = rng.standard_normal(rc.n)
    J = jacobians(kin, th, ps)
    pd = J.Jbm_psi @ td
    e = 1e-6
    r = centroids(kin, th, ps)
    rdot = (centroids(kin, th + e * td, ps + e * pd) - centroids(kin, th - e * td, ps - e * pd)) / (2 * e)
    phidot = pd + np.concatenate([[0.0], np.cumsum(ch.signs * td)])
    L = ch.inertias @ phidot + np.sum(ch.masses * (r[:, 0] * rdot[:, 1] - r[:, 1] * rdot[:, 0]))
    scale = ch.inertias.sum() + ch.masses @ (r ** 2).sum(axis=1)
    assert abs(L) < 1e-7 * scale
    # Linear momentum too: the CoM does not move.
    np.testing.assert_allclose(ch.masses @ rdot, 0.0, atol=1e-7 * ch.masses.sum())
    # The base centroid moves with J_bm_v.
    np.testing.assert_allclose(rdot[0], J.Jbm_v @ td, atol=1e-7)
    H_psi, H_theta = angular_momentum_inertia(kin, th, ps)
    assert H_psi * pd + H_theta @ td == pytest.approx(0.0, abs=1e-9 * scale)


def test_jacobians_do_not_depend_on_base_attitude_except_by_rotation():
    """Rotating the base by a rotates J_g's position rows by a and leaves J_bm_psi alone."""
    kin = paper_kin()
    rng = np.random.default_rng(7)
    th = rng.uniform(-np.pi, np.pi, 3)
    a = 0.9
    J0, J1 = jacobians(kin, th, 0.0), jacobians(kin, th, a)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    np.testing.assert_allclose(J1.Jg[:2], R @ J0.Jg[:2], atol=1e-14)
    np.testing.assert_allclose(J1.Jg[2], J0.Jg[2], atol=1e-14)
    np.testing.assert_allclose(J1.Jbm_psi, J0.Jbm_psi, atol=1e-15)


@pytest.mark.parametrize("seed", range(4))
def test_forward_is_the_stacked_sum_bit_for_bit(seed):
    """forward adds the rotated link vectors one after another: the (..., k, 2) stack summed over
    its link axis, exactly (random chains of 2-6 joints, batched shapes)."""
    from rsplan.planar.kinematics import link_angles, wrap_angle

    rng, _, _, kin = _case(seed)
    theta = rng.uniform(-np.pi, np.pi, (7, 5, kin.n))
    psi0 = rng.uniform(-np.pi, np.pi, (7, 5))
    phi = link_angles(kin, theta, psi0)
    c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]
    v = kin.vm.vectors
    p = np.concatenate([c * v[:, :1] - s * v[:, 1:], s * v[:, :1] + c * v[:, 1:]], axis=-1).sum(axis=-2)
    want = np.concatenate([p, wrap_angle(phi[..., -1] + kin.chain.ee_offset)[..., None]], axis=-1)
    assert np.array_equal(forward(kin, theta, psi0), want)
