"""Spatial representation spaces (rsplan.spatial.spaces, rsplan.spatial.reach): the exact
wrist-shell test of the 6-DOF arm against sampled forward kinematics and a numerical IK, the
closed-form wrist, the rotation ball's covering radius, Eq. 24's inclusions, certificates, and
the certified (7-DOF) spaces' miss rate against denser sampling (printed, not hard-coded)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsplan.core import rotation
from rsplan.spatial import chain as sp
from rsplan.spatial import reach as sr
from rsplan.spatial import spaces as ss
from rsplan.spatial.kinds import spatial_kind_of

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def six():
    return sp.load_spatial_chain(ROOT / "mjcf" / "spatial_6dof.xml")


@pytest.fixture(scope="module")
def seven():
    return sp.load_spatial_chain(ROOT / "mjcf" / "spatial_7dof.xml")


def _random(rng, n, count):
    q = rng.normal(size=(count, 4))
    return rng.uniform(-np.pi, np.pi, (count, n)), q / np.linalg.norm(q, axis=1, keepdims=True)


def _vm_wrist_point(chain, theta, R0):
    L = sp.spatial_vm(chain).vectors
    Rs = sr.chain_rotations(chain, theta, R0, upto=3)
    return sum(Rs[k] @ L[k] for k in range(4))


@pytest.mark.parametrize("name", ["six", "seven"])
def test_the_wrist_solution_reproduces_the_attitude(name, request):
    chain = request.getfixturevalue(name)
    rng = np.random.default_rng(1)
    theta, q = _random(rng, chain.n, 500)
    w = sr.wrist_of(chain)
    Rs = sr.chain_rotations(chain, theta, sp.quat_to_mat(q))
    sols, ok = sr.solve_wrist(w, np.swapaxes(Rs[w.first], -1, -2) @ Rs[-1])
    assert ok.all()
    for b in range(2):
        th = np.concatenate([theta[:, :w.first], sols[b]], axis=1)
        assert np.abs(sr.chain_rotations(chain, th, sp.quat_to_mat(q))[-1] - Rs[-1]).max() < 1e-12


def test_every_sampled_wrist_point_is_inside_the_shell(six):
    rng = np.random.default_rng(2)
    theta, q = _random(rng, 6, 5000)
    R0 = sp.quat_to_mat(q)
    shell = sr.shell_of(six)
    W = _vm_wrist_point(six, theta, R0)
    assert sr.in_shell(six, shell, W, R0).all()
    arm, ok = sr.arm_solutions(six, shell, W, R0)
    err = np.stack([np.linalg.norm(_vm_wrist_point(six, np.concatenate([arm[b], theta[:, 3:]], 1), R0) - W, axis=1)
                    for b in range(4)])
    assert ok.all() and err.max() < 1e-12
    f = sp.frames(six, theta, q)
    W0 = sr.wrist_centre(shell, f.ee_pos, f.ee_rot @ six.site_rot.T)
    gap = np.linalg.norm(W0 - W, axis=1)
    assert gap.max() <= shell.offset_m + 1e-12 and shell.offset_m < 1e-3
    agree = sr.in_shell(six, shell, W0, R0).mean()
    print(f"\nwrist point of the pose W_0 within {gap.max() * 1e3:.3f} mm of the VM wrist point "
          f"(bound {shell.offset_m * 1e3:.3f} mm); W_0 passes the shell test for {agree:.2%} of 5000 random poses")
    assert agree > 0.98


def _ik(chain, p, R_ee, quat, seeds, iters=60):
    """Damped Newton on the pose at a base held at ``quat`` (the CRS's own Jacobian J_theta):
    the smallest pose error reached from ``seeds`` (k, n), per target ((m, 3) positions)."""
    m, k = len(p), len(seeds)
    theta = np.repeat(seeds[None], m, 0).reshape(m * k, -1)
    P = np.repeat(p, k, 0)
    for _ in range(iters):
        f = sp.frames(chain, theta, quat)
        e = np.concatenate([P - f.ee_pos, rotation.log(_mat_quat(R_ee @ np.swapaxes(f.ee_rot, -1, -2)))], -1)
        J = sp.spatial_jacobians(chain, theta, quat).J_theta
        JT = np.swapaxes(J, -1, -2)
        step = JT @ np.linalg.solve(J @ JT + 1e-6 * np.eye(6), e[..., None])
        theta = theta + np.clip(step[..., 0], -0.3, 0.3)
    f = sp.frames(chain, theta, quat)
    err = np.linalg.norm(P - f.ee_pos, axis=1) + np.linalg.norm(f.ee_rot - R_ee, axis=(1, 2))
    return err.reshape(m, k).min(axis=1)


def _mat_quat(R):
    w = np.sqrt(np.maximum(1.0 + R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2], 1e-12)) / 2
    return np.stack([w, (R[..., 2, 1] - R[..., 1, 2]) / (4 * w), (R[..., 0, 2] - R[..., 2, 0]) / (4 * w),
                     (R[..., 1, 0] - R[..., 0, 1]) / (4 * w)], -1)


def test_outside_the_shell_no_ik_attempt_reaches_and_inside_it_does(six):
    rng = np.random.default_rng(3)
    reach = spatial_kind_of(six).reach(six, rotation.exp([0.3, -0.2, 0.1]))
    grid = ss.workspace_grid(six, cells=12)
    q = rotation.IDENTITY
    c = grid.centres()
    W = reach.wrist_points(c)
    R0 = sp.quat_to_mat(q)
    dirs = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)], float) * 0.03
    surely_out = ~np.any([sr.in_shell(six, reach.shell, W + d, R0) for d in dirs], axis=0)
    inside = reach.member_points(c, q)
    out_pts = c[surely_out][rng.choice(int(surely_out.sum()), 12, replace=False)]
    in_pts = c[inside][rng.choice(int(inside.sum()), 12, replace=False)]
    seeds = rng.uniform(-np.pi, np.pi, (8, 6))
    assert _ik(six, out_pts, reach.R_ee, q, seeds).min() > 1e-3
    assert np.median(_ik(six, in_pts, reach.R_ee, q, seeds)) < 1e-8


def test_certificates_reproduce_the_exact_cells(six):
    R_ee = sp.quat_to_mat(rotation.exp([0.0, 0.4, 0.2]))
    reach = spatial_kind_of(six).reach(six, R_ee)
    assert reach.method == "exact"
    grid = ss.workspace_grid(six, cells=16)
    q = rotation.exp([0.05, 0.02, -0.04])
    cells = reach.crs(grid, q)
    band = reach.band(grid, q)
    pts = grid.centres()[cells & ~band]
    theta, err = sr.certify(six, reach.shell, pts, R_ee, q)
    assert np.isfinite(err).all() and err.max() < 1e-9
    f = sp.frames(six, theta, q)
    assert np.abs(f.ee_pos - pts).max() < 1e-9 and np.abs(f.ee_rot - R_ee).max() < 1e-9
    print(f"\n{len(pts)} exact cells certified on 16^3 (pose error <= {err.max():.1e}); "
          f"{int(band.sum())} cells within the 0.35 mm wrist offset of the boundary")


def test_exact_and_sampled_6dof_agree(six):
    R_ee = np.eye(3)
    grid = ss.workspace_grid(six, cells=16)
    exact = spatial_kind_of(six).reach(six, R_ee).crs(grid, rotation.IDENTITY)
    sampled = ss.sampled_reach(six, R_ee, 8000).crs(grid, rotation.IDENTITY)
    # the sampled set holds cells containing a reachable point, the exact one cells whose centre
    # is reachable: they differ on the boundary only
    E = exact.reshape(grid.shape)
    near = np.zeros_like(E)
    for d in np.ndindex(3, 3, 3):
        near |= np.roll(E, np.array(d) - 1, axis=(0, 1, 2))
    assert (sampled & ~near.ravel()).sum() == 0
    both = (exact & sampled).sum()
    print(f"\n6-DOF on 16^3: exact {exact.sum()} cells, sampled (8000) {sampled.sum()}, "
          f"{both / exact.sum():.1%} of the exact cells found by sampling")
    assert both / exact.sum() > 0.9


def test_the_rotation_ball_covers_itself_within_its_margin():
    rng = np.random.default_rng(4)
    q0 = rotation.exp([0.2, -0.1, 0.3])
    a = np.radians(10.0)
    ball = ss.rotation_ball(q0, a, axes=64, levels=4)
    assert np.all(ss.rotation_distance(ball.quats, q0) <= a + 1e-12)
    u = rng.normal(size=(20000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    shells = a * np.arange(1, ball.levels + 1) / ball.levels
    t = np.concatenate([rng.uniform(0, a, 10000), np.full(5000, a), rng.choice(shells - a / (2 * ball.levels), 5000)])
    probe = rotation.mul(rotation.exp(u * t[:, None]), q0)
    d = np.min([ss.rotation_distance(probe, s) for s in ball.quats], axis=0)
    print(f"\nball of 10 deg, {len(ball.quats)} samples: margin {np.degrees(ball.margin_rad):.3f} deg, "
          f"worst of 20000 probes {np.degrees(d.max()):.3f} deg")
    assert d.max() <= ball.margin_rad
    assert d.max() > 0.4 * ball.margin_rad  # the bound is not vacuous
    cover = ss.axis_covering_angle(ss.fibonacci_axes(64))
    worst = np.arccos(np.clip(np.max(u @ ss.fibonacci_axes(64).T, axis=1), -1, 1)).max()
    assert 0.9 * cover <= worst <= cover


def test_bad_rules_and_balls_are_refused():
    with pytest.raises(ValueError):
        ss.orientation_matrix("any")
    with pytest.raises(ValueError):
        ss.orientation_matrix([1.0, 0.0, 0.0])
    with pytest.raises(ValueError):
        ss.orientation_matrix([2.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError):
        ss.rotation_ball(rotation.IDENTITY, 0.0)


def _check_eq24(s: ss.Spaces3):
    assert not (s.crs & ~s.mrs).any()
    assert not (s.grs & ~s.pgrs).any()
    assert not (s.pgrs & ~s.crs).any()
    assert s.pgrs.sum() < s.crs.sum() < s.mrs.sum()


def test_eq24_inclusions_exact_6dof(six):
    reach = spatial_kind_of(six).reach(six, rotation.exp([0.0, 0.5, 0.0]))
    grid = ss.workspace_grid(six, cells=20)
    ball = ss.rotation_ball(rotation.IDENTITY, np.radians(10), axes=32, levels=2)
    s = ss.spatial_spaces(reach, grid, ball, full=ss.so3_samples(axes=16, levels=3))
    _check_eq24(s)
    # the plain loop over the attitudes gives the same PGRS as the early-exit one
    plain = np.logical_and.reduce([reach.crs(grid, q) for q in s.practical_quats]).reshape(grid.shape)
    assert (plain == s.pgrs).all()


def test_eq24_and_certificates_sampled_7dof(seven):
    R_ee = np.eye(3)
    reach = spatial_kind_of(seven).reach(seven, R_ee, samples=4000)
    assert reach.method == "certified"
    grid = ss.workspace_grid(seven, cells=12)
    ball = ss.rotation_ball(rotation.IDENTITY, np.radians(10), axes=8, levels=1)
    s = ss.spatial_spaces(reach, grid, ball, full=ss.so3_samples(axes=8, levels=2))
    _check_eq24(s)
    q = ball.quats[3]
    theta, pos = reach.configurations(q)
    f = sp.frames(seven, theta[:2000], q)
    assert np.abs(f.ee_pos - pos[:2000]).max() < 1e-12 and np.abs(f.ee_rot - R_ee).max() < 1e-12


def test_the_practical_set_drops_attitudes_where_the_goal_is_out(six):
    reach = spatial_kind_of(six).reach(six, np.eye(3))
    grid = ss.workspace_grid(six, cells=12)
    ball = ss.rotation_ball(rotation.IDENTITY, np.radians(20), axes=16, levels=2)
    c = grid.centres()
    every = np.array([reach.member_points(c, q) for q in ball.quats])
    # a goal reachable at the start attitude but not at every sample of the ball
    edge = c[every[0] & ~every.all(axis=0)]
    assert len(edge), "no boundary goal found"
    kept, dropped = ss.practical_set(reach, grid, ball, [edge[0]])
    assert dropped > 0 and len(kept) + dropped == len(ball.quats)
    assert all(reach.member_points(np.array([edge[0]]), k)[0] for k in kept)


def test_the_7dof_miss_rate_is_measured(seven):
    grid = ss.workspace_grid(seven, cells=16)
    mr = ss.miss_rate(seven, grid, rotation.IDENTITY, np.eye(3), 5000, 20000)
    print(f"\n7-DOF CRS on 16^3: {mr.cells} cells from {mr.samples} samples, {mr.dense_cells} from {mr.dense}; "
          f"missed {mr.missed} ({mr.rate:.2%})")
    assert 0 < mr.cells and mr.dense_cells >= mr.cells and 0.0 <= mr.rate < 0.5


def test_each_spatial_chain_has_its_kind_and_the_kind_answers_for_it(six, seven):
    from rsplan.pipeline import kind_of_chain
    from rsplan.planar.kinds import CLOSED_FORM_3
    from rsplan.spatial.kinds import SPATIAL_SAMPLED, SPATIAL_SHELL
    from rsplan.planar.chain import load_chain
    assert kind_of_chain(six) is SPATIAL_SHELL and kind_of_chain(seven) is SPATIAL_SAMPLED
    assert kind_of_chain(load_chain(ROOT / "mjcf" / "ffsm_3dof.xml")) is CLOSED_FORM_3
    # joints to spare: J_g's null space at a regular configuration, measured by its rank
    rng = np.random.default_rng(5)
    for chain, kind in ((six, SPATIAL_SHELL), (seven, SPATIAL_SAMPLED)):
        theta, quat = _random(rng, chain.n, 1)
        Jg = sp.spatial_jacobians(chain, theta[0], quat[0]).Jg
        for held, J in ((True, Jg), (False, Jg[:3])):
            assert kind.spare_joints(chain.n, held) == chain.n - np.linalg.matrix_rank(J)
            assert (kind.null_space_problem(chain.n, held, "min_base_rotation") is None) == (
                kind.spare_joints(chain.n, held) > 0)
            assert kind.attitude_modes(chain.n, held, "pinv") == (
                ("min_base_rotation",) if kind.spare_joints(chain.n, held) > 0 else ())
    assert "orientation = \"free\" leaves three" in SPATIAL_SHELL.null_space_problem(6, True, "min_base_rotation")
    # the membership each kind gives: exact for the spherical wrist with a held attitude, else certified
    assert SPATIAL_SHELL.reach(six, np.eye(3)).method == "exact"
    assert SPATIAL_SHELL.reach(six, "free", samples=500).method == "certified"
    assert SPATIAL_SAMPLED.reach(seven, np.eye(3), samples=500).method == "certified"
