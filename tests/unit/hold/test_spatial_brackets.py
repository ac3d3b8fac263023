"""The spatial reorientation distribution (rsplan.hold.spatial_brackets) against finite
differences and integrated loops: the connection A = J_b(theta, identity) and its complex-step
derivative, the frame invariance J_b(theta, R) = R A(theta), the curvature F_ij against a small
joint loop (which settles the sign of A_i x A_j), the depth-3 brackets against brackets of the
fields on (theta, R) taken by nested central differences, a flat one-joint chain, a planar chain
(rank 1, its curvature the planar curl), a two-joint chain that needs depth 3, and the spatial
models of the repo."""
from __future__ import annotations

import functools
from pathlib import Path

import mujoco
import numpy as np
import pytest

from rsplan.core import rotation
from rsplan.hold import spatial_brackets as S
from rsplan.spatial import chain as sp
from rsplan.spatial.motion import base_attitude_along

ROOT = Path(__file__).resolve().parents[3]


def _chain_xml(axes, base_mass=4.0) -> str:
    """A free-floating hinge chain with the hinge ``axes`` (one per link), a light base (so that
    A is of order 1 and A_i x A_j is a large part of F), off-axis centroids and tilted frames."""
    body = ('<body name="base"><freejoint/>'
            f'<inertial pos="0.02 -0.01 0.03" mass="{base_mass}" fullinertia="0.3 0.4 0.35 0.02 -0.01 0.03"/>')
    pos = "0.3 0.1 0.2"
    for k, ax in enumerate(axes):
        body += (f'<body name="l{k}" pos="{pos}" quat="0.98 0.1 -0.1 0.15">'
                 f'<joint name="j{k}" type="hinge" axis="{ax}" range="-2.5 2.5"/>'
                 f'<inertial pos="0.25 0.03 -0.02" mass="{1.5 - 0.3 * k}" diaginertia="0.02 0.05 0.06"/>')
        pos = "0.5 0.02 0.0"
    body += '<site name="end_effector" pos="0.4 0 0"/>' + "</body>" * (len(axes) + 1)
    return ('<mujoco><compiler angle="radian" inertiafromgeom="false" autolimits="true"/>'
            '<option gravity="0 0 0"><flag contact="disable"/></option>'
            f"<worldbody>{body}</worldbody></mujoco>")


@functools.cache
def chain_of(axes: tuple[str, ...]):
    return sp.spatial_chain_from_mjmodel(mujoco.MjModel.from_xml_string(_chain_xml(axes)))


@functools.cache
def repo_chain(name: str):
    from rsplan.model.robot import load_mjmodel

    return sp.spatial_chain_from_mjmodel(load_mjmodel(ROOT / "mjcf" / f"{name}.xml"))


SPATIAL3 = ("0 0 1", "0 1 0", "1 0 0")


def _rel(a, b) -> float:
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max())


@pytest.mark.parametrize("chain", [chain_of(SPATIAL3), repo_chain("spatial_7dof")], ids=["spatial3", "spatial_7dof"])
def test_the_connection_derivative_matches_central_differences(chain):
    th = np.random.default_rng(3).uniform(-2.5, 2.5, (6, chain.n))
    A, dA = S.connection(chain, th)
    assert np.abs(A - sp.spatial_jacobians(chain, th, rotation.IDENTITY).Jb).max() < 1e-15
    h = 1e-6
    fd = np.stack([(S.base_rate_map(chain, th + h * e) - S.base_rate_map(chain, th - h * e)) / (2 * h)
                   for e in np.eye(chain.n)], axis=-1)
    assert _rel(dA, fd) < 1e-8
    assert dA.shape == th.shape[:-1] + (3, chain.n, chain.n)


def test_the_base_rate_map_turns_with_the_base():
    chain = repo_chain("spatial_6dof")
    rng = np.random.default_rng(4)
    th = rng.uniform(-3, 3, (8, chain.n))
    q = rng.normal(size=(8, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    Jb = sp.spatial_jacobians(chain, th, q).Jb
    A = S.base_rate_map(chain, th)
    assert _rel(Jb, sp.quat_to_mat(q) @ A) < 1e-12
    assert _rel(Jb, A) > 1e-2  # the attitudes are not the identity: the check has teeth


def _square(th0, i, j, eps):
    W = [np.array(th0, dtype=float)]
    for d, s in ((i, eps), (j, eps), (i, -eps), (j, -eps)):
        t = W[-1].copy()
        t[d] += s
        W.append(t)
    return np.array(W)


def test_a_small_joint_loop_turns_the_base_by_the_curvature():
    chain = chain_of(SPATIAL3)
    th0 = np.array([0.4, -0.7, 1.1])
    pairs, F = S.curvature(chain, th0)
    A, _ = S.connection(chain, th0)
    for i, j in ((0, 1), (1, 2), (0, 2)):
        Fij = F[pairs.index((i, j))]
        cross = np.cross(A[:, i], A[:, j])
        assert np.linalg.norm(cross) > 0.05 * np.linalg.norm(Fij)  # the sign of A_i x A_j shows
        errs = []
        for eps in (2e-3, 1e-3):
            q = base_attitude_along(chain, _square(th0, i, j, eps), rotation.IDENTITY, substeps=8)
            turn = rotation.log(rotation.mul(q[-1], rotation.conj(rotation.IDENTITY))) / eps ** 2
            errs.append(np.linalg.norm(turn - Fij) / np.linalg.norm(Fij))
            # the other sign of the cross term misses by far more than the loop's O(eps) error
            assert np.linalg.norm(turn - (Fij - 2 * cross)) > 20 * np.linalg.norm(turn - Fij)
        assert errs[0] < 0.005 and 0.35 < errs[1] / errs[0] < 0.65  # error O(eps): the eps^2 scaling holds


def test_the_loop_turns_the_base_in_its_own_frame():
    """From a turned base, R_end = R_0 exp(eps^2 [F]x): the same F in the base frame, R_0 F in
    the inertial frame."""
    chain = chain_of(SPATIAL3)
    th0, eps = np.array([-0.9, 0.3, 0.6]), 1e-3
    pairs, F = S.curvature(chain, th0)
    q0 = rotation.exp([0.7, -1.1, 0.4])
    q = base_attitude_along(chain, _square(th0, 0, 2, eps), q0, substeps=8)[-1]
    Fij = F[pairs.index((0, 2))]
    body = rotation.log(rotation.mul(rotation.conj(q0), q)) / eps ** 2
    world = rotation.log(rotation.mul(q, rotation.conj(q0))) / eps ** 2
    assert np.linalg.norm(body - Fij) < 0.01 * np.linalg.norm(Fij)
    assert np.linalg.norm(world - rotation.rotate(q0, Fij)) < 0.01 * np.linalg.norm(Fij)
    assert np.linalg.norm(world - Fij) > 0.3 * np.linalg.norm(Fij)


def _fields(chain, n):
    """The horizontal fields X_j(theta, R) = (e_j, R [A_j]x) on R^n x R^(3x3) (R extended to
    any matrix: the fields are linear in R), flattened to R^(n+9)."""
    def X(j, x):
        th, R = x[:n], x[n:].reshape(3, 3)
        return np.concatenate([np.eye(n)[j], (R @ sp.skew(S.base_rate_map(chain, th)[:, j])).ravel()])
    return X


def _bracket(Xf, Yf, x, h):
    """[X, Y](x) = DY X - DX Y by central differences along the fields."""
    X, Y = Xf(x), Yf(x)
    return (Yf(x + h * X) - Yf(x - h * X)) / (2 * h) - (Xf(x + h * Y) - Xf(x - h * Y)) / (2 * h)


def _vertical(v, x, n):
    """The rotation vector w of a tangent vector (0, R [w]x) at x; and its joint part."""
    W = x[n:].reshape(3, 3).T @ v[n:].reshape(3, 3)
    return np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2, v[:n]


def test_depth2_and_depth3_brackets_match_brackets_of_the_fields():
    chain = chain_of(SPATIAL3)
    n = chain.n
    X = _fields(chain, n)
    th0 = np.array([0.5, 1.2, -0.8])
    R0 = sp.quat_to_mat(rotation.exp([0.3, 0.9, -0.5]))
    x = np.concatenate([th0, R0.ravel()])
    pairs, F = S.curvature(chain, th0)
    triples, G = S.depth3_brackets(chain, th0)
    assert G.shape == (n * len(pairs), 3)
    for i, j in pairs:
        w, joints = _vertical(_bracket(functools.partial(X, i), functools.partial(X, j), x, 1e-5), x, n)
        assert np.abs(joints).max() < 1e-8  # the bracket leaves the joints alone
        assert _rel(w, F[pairs.index((i, j))]) < 1e-7
    for k, i, j in [(0, 0, 1), (2, 0, 1), (1, 1, 2), (0, 0, 2)]:
        Y = functools.partial(lambda a, b, y: _bracket(functools.partial(X, a), functools.partial(X, b), y, 1e-4), i, j)
        w, joints = _vertical(_bracket(functools.partial(X, k), Y, x, 1e-4), x, n)
        Gk = G[triples.index((k, i, j))]
        assert np.abs(joints).max() < 1e-5 * np.linalg.norm(Gk)
        assert np.linalg.norm(w - Gk) < 1e-5 * np.linalg.norm(Gk)
        # without the A_k x F term (or with it reversed) the bracket would miss
        Ak_F = np.cross(S.connection(chain, th0)[0][:, k], F[pairs.index((i, j))])
        assert np.linalg.norm(w - (Gk - 2 * Ak_F)) > 1e-2 * np.linalg.norm(Gk)


def test_depth3_steps_agree():
    chain = repo_chain("spatial_7dof")
    th = np.random.default_rng(8).uniform(-2, 2, (3, chain.n))
    _, G = S.depth3_brackets(chain, th)
    _, G2 = S.depth3_brackets(chain, th, step=4 * S.FD_STEP)
    assert _rel(G, G2) < 1e-8


def test_one_hinge_is_flat_and_its_base_attitude_is_a_function_of_the_joint():
    chain = chain_of(("0.3 0.5 0.8",))
    pairs, F = S.curvature(chain, np.zeros((4, 1)))
    assert pairs == [] and F.shape == (4, 0, 3)
    assert (S.vertical_rank(chain, np.zeros((4, 1)), depth=3) == 0).all()
    m = S.spatial_bracket_map(chain, samples=64)
    assert m.flat and not m.reorientable and m.report()["flat_everywhere"] and m.rank3.max() == 0
    assert "flat" in m.summary()
    # the end attitude depends on where the joint ends, not on the way there
    q0 = rotation.exp([0.2, -0.4, 0.1])
    wandering = base_attitude_along(chain, np.array([[0.0], [1.5], [-0.7], [0.4]]), q0, substeps=40)[-1]
    direct = base_attitude_along(chain, np.array([[0.0], [0.4]]), q0, substeps=40)[-1]
    assert np.linalg.norm(rotation.log(rotation.mul(wandering, rotation.conj(direct)))) < 1e-9
    assert np.linalg.norm(rotation.log(rotation.mul(direct, rotation.conj(q0)))) > 1e-2


def _rotors_xml(n) -> str:
    """Coaxial rotors: every hinge on one line (tilted in the base), every link's centroid on it
    and its inertia symmetric about it. The locked inertia and the joint momenta do not change
    with theta: A is constant and parallel, so the connection is flat although there are pairs."""
    body = ('<body name="base"><freejoint/>'
            '<inertial pos="0.02 -0.01 0.03" mass="5" fullinertia="0.3 0.4 0.35 0.02 -0.01 0.03"/>')
    for k in range(n):
        place = 'pos="0.1 0.05 0.2" quat="0.9 0.3 -0.2 0.1"' if k == 0 else 'pos="0 0 0.2" quat="0.95 0 0 0.31"'
        body += (f'<body name="r{k}" {place}><joint name="j{k}" type="hinge" axis="0 0 1"/>'
                 f'<inertial pos="0 0 0.1" mass="{1.0 + 0.5 * k}" diaginertia="0.04 0.04 {0.02 + 0.01 * k}"/>')
    body += '<site name="end_effector" pos="0.3 0 0"/>' + "</body>" * (n + 1)
    return ('<mujoco><compiler angle="radian" inertiafromgeom="false"/><option gravity="0 0 0"/>'
            f"<worldbody>{body}</worldbody></mujoco>")


def test_coaxial_rotors_are_flat_and_a_joint_loop_returns_the_base():
    chain = sp.spatial_chain_from_mjmodel(mujoco.MjModel.from_xml_string(_rotors_xml(3)))
    th = S.joint_samples(chain, 64)
    A = S.base_rate_map(chain, th)
    pairs, F = S.curvature(chain, th)
    assert len(pairs) == 3 and np.abs(A).max() > 0.1 and np.abs(F).max() < 1e-15  # rounding only
    assert (S.vertical_rank(chain, th, depth=3) == 0).all()  # noise is not rank
    m = S.spatial_bracket_map(chain, samples=64)
    assert m.flat and not m.reorientable and not m.report()["flat_everywhere"]
    q0 = rotation.exp([0.2, -0.4, 0.1])
    q = base_attitude_along(chain, np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 1], [0, 0, 0.0]]), q0, substeps=10)
    swing = np.linalg.norm(rotation.log(rotation.mul(q, rotation.conj(q0))), axis=-1)
    assert swing.max() > 0.3 and swing[-1] < 1e-9  # the base swings on the way and comes back


def test_a_planar_chain_turns_its_base_about_z_only():
    """Every hinge about z: A = (0, 0, a), F_ij = (0, 0, C_ij) with C the planar curl of
    rsplan.hold.brackets, vertical rank 1 at every depth; reorientable about z only."""
    from rsplan.hold import brackets as B
    from rsplan.model.robot import load_mjmodel
    from rsplan.planar.chain import chain_from_mjmodel
    from rsplan.planar.kinds import make_kinematics

    model = load_mjmodel(ROOT / "mjcf" / "ffsm_3dof.xml")  # the paper's arm (tasks/paper_3dof.toml)
    planar, chain = chain_from_mjmodel(model), sp.spatial_chain_from_mjmodel(model)
    th = np.random.default_rng(6).uniform(-3, 3, (10, 3))
    a, Ja = B.jbm_derivative(make_kinematics(planar), th)
    C = np.swapaxes(Ja, -1, -2) - Ja
    A, _ = S.connection(chain, th)
    assert np.abs(A[:, :2]).max() < 1e-15 and _rel(A[:, 2], a) < 1e-12  # A = (0, 0, J_bm)
    pairs, F = S.curvature(chain, th)
    assert np.abs(F[..., :2]).max() < 1e-15
    assert _rel(F[..., 2], np.stack([C[:, i, j] for i, j in pairs], axis=-1)) < 1e-10
    assert (S.vertical_rank(chain, th, depth=2) == 1).all() and (S.vertical_rank(chain, th, depth=3) == 1).all()
    m = S.spatial_bracket_map(chain, samples=64)
    assert m.reorientable and not m.generating and m.rank3.max() == 1 and m.deficient_share == 1.0


def test_two_joints_need_depth_3():
    chain = chain_of(SPATIAL3[:2])
    th = S.joint_samples(chain, 64)
    assert (S.vertical_rank(chain, th, depth=2) == 1).all()  # one pair: one curvature vector
    r3 = S.vertical_rank(chain, th, depth=3)
    assert (r3 == 3).mean() > 0.9
    assert np.array_equal(S.vertical_rank(chain, th, depth=3, full=True), r3)
    m = S.spatial_bracket_map(chain, samples=64)
    assert m.deficient_share == 1.0 and (m.kappa == 0).all() and m.reorientable and (m.rank3 == r3).all()


@pytest.mark.parametrize("chain", [chain_of(SPATIAL3), repo_chain("spatial_6dof"), repo_chain("spatial_7dof")],
                         ids=["spatial3", "spatial_6dof", "spatial_7dof"])
def test_spatial_chains_have_vertical_rank_3_on_most_samples(chain):
    m = S.spatial_bracket_map(chain, samples=128)
    r = m.report()
    assert r["samples"] == 128 and r["joints"] == chain.n and r["pairs"] == chain.n * (chain.n - 1) // 2
    assert m.deficient_share < 0.05 and m.reorientable and not m.flat and m.generating
    assert r["kappa_per_rad"]["min"] > 0 and r["rank2_max"] == 3
    assert (S.vertical_rank(chain, m.theta[:16], depth=3, full=True) == 3).all()  # what the shortcut skips
    assert "Chow-Rashevskii" in m.summary()
    assert (m.theta >= chain.joint_ranges[:, 0]).all() and (m.theta <= chain.joint_ranges[:, 1]).all()
    # the same samples from the same seed, other ones from another
    assert np.array_equal(m.theta, S.joint_samples(chain, 128))
    assert not np.allclose(m.theta, S.joint_samples(chain, 128, seed=1))


def test_joint_samples_cover_one_turn_of_an_unlimited_joint():
    chain = chain_of(SPATIAL3)
    th = S.joint_samples(chain, 256, ranges=[[-np.inf, np.inf], [0.0, 10.0], [-np.inf, 1.0]])
    assert th[:, 0].min() >= -np.pi and th[:, 0].max() <= np.pi and np.ptp(th[:, 0]) > 6.0
    assert th[:, 1].min() >= 5.0 - np.pi and th[:, 1].max() <= 5.0 + np.pi  # a turn about the middle
    assert th[:, 2].min() >= 1.0 - 2 * np.pi and th[:, 2].max() <= 1.0
    # low discrepancy: every eighth of each range holds its share of the points, to within 2
    # (independent uniform points miss it by about 5)
    counts = [np.histogram(x, bins=8, range=(0.0, 1.0))[0] for x in S.joint_samples(chain, 256, ranges=[[0.0, 1.0]] * 3).T]
    assert np.abs(np.array(counts) - 32).max() <= 2
