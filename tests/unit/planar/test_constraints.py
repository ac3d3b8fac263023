"""The dynamic-singularity margin: the fast J_g and sigma_min, the closed-form IK
that gives each cell its configuration, the cells it removes, and the margin the planned path
keeps.

Oracles: rsplan.planar.kinematics.jacobians (tested against MuJoCo in test_kinematics.py), MuJoCo's
own Jacobians (tests/rs_helpers.MjOracle), numpy's SVD, the forward map, and a numerical IK
(scipy least squares) that knows nothing of the elbow formula.
"""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.optimize import least_squares

from rs_helpers import PAPER_MJCF, ROOT, MjOracle, compile_xml, paper_kin, random_chain, wrap
from rsplan.planar.constraints import pose_sigma_min, segment_in_free, sigma_min_of
from rsplan.core.errors import TaskError
from rsplan.core.grid import GridSpec
from rsplan.planar.ik import elbow_of, ik3
from rsplan.planar.kinds import make_kinematics
from rsplan.planar.kinematics import forward, generalized_jacobian, jacobians, smallest_singular_value
from rsplan.planar.chain import chain_from_mjmodel
from rsplan.tasks.planar import load_task, parse_task

TASKS = ROOT / "tasks"


def _kin(n, seed):
    rng = np.random.default_rng(5100 + 31 * n + seed)
    return rng, make_kinematics(chain_from_mjmodel(compile_xml(random_chain(rng, n=n).xml)))


@pytest.mark.parametrize("n", range(2, 9))
def test_generalized_jacobian_is_that_of_jacobians(n):
    rng, kin = _kin(n, 0)
    th = rng.uniform(-np.pi, np.pi, (500, n))
    ps = rng.uniform(-np.pi, np.pi, 500)
    J = jacobians(kin, th, ps)
    Jg, Jb = generalized_jacobian(kin, th, ps)
    np.testing.assert_allclose(Jg, J.Jg, rtol=0, atol=1e-12)
    np.testing.assert_allclose(Jb, J.Jbm_psi, rtol=0, atol=1e-14)
    # Unbatched too.
    np.testing.assert_allclose(generalized_jacobian(kin, th[0], ps[0])[0], J.Jg[0], atol=1e-12)


def test_sigma_min_against_mujocos_jacobian():
    rng = np.random.default_rng(5200)
    for n in (2, 3, 4, 6):
        rc = random_chain(rng, n=n)
        o = MjOracle.of(rc)
        kin = make_kinematics(chain_from_mjmodel(o.m))
        for _ in range(4):
            th, ps = rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi)
            o.set_state(th, ps)
            Jg_mj, _, _ = o.generalized_jacobian()
            want = np.linalg.svd(Jg_mj, compute_uv=False)[-1]
            assert float(sigma_min_of(kin, th, ps)) == pytest.approx(want, abs=1e-10)


def test_smallest_singular_value_closed_form():
    rng = np.random.default_rng(5300)
    for n in (3, 4, 7):
        J = rng.normal(size=(2000, 3, n)) * rng.uniform(0.01, 10, (2000, 1, 1))
        want = np.linalg.svd(J, compute_uv=False)[..., -1]
        got = smallest_singular_value(J)
        scale = np.linalg.svd(J, compute_uv=False)[..., 0]
        assert np.all(np.abs(got - want) <= 1e-7 * scale)
    # Exactly rank-deficient and nearly singular matrices.
    A = rng.normal(size=(500, 3, 3))
    A[:, 2] = A[:, 0] + A[:, 1]
    assert np.all(smallest_singular_value(A) < 1e-6)
    U, _, Vt = np.linalg.svd(rng.normal(size=(3, 3)))
    for s3 in (1e-1, 1e-3, 1e-5):
        M = U @ np.diag([5.0, 2.0, s3]) @ Vt
        assert float(smallest_singular_value(M)) == pytest.approx(s3, rel=1e-3, abs=1e-7)
    assert float(smallest_singular_value(np.eye(3)[None])[0]) == pytest.approx(1.0, abs=1e-15)


# --- closed-form IK ------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(6))
def test_ik3_inverts_the_forward_map_on_both_branches(seed):
    rng, kin = _kin(3, seed)
    th = rng.uniform(-np.pi, np.pi, (400, 3))
    ps = rng.uniform(-np.pi, np.pi, 400)
    P = forward(kin, th, ps)
    e = elbow_of(kin, th)
    got, ok = ik3(kin, P, ps, e)
    assert ok.all()
    np.testing.assert_allclose(wrap(got - th), 0.0, atol=1e-9)
    # The other branch reaches the same pose with the elbow flipped.
    other, ok2 = ik3(kin, P, ps, -e)
    assert ok2.all()
    Q = forward(kin, other, ps)
    np.testing.assert_allclose(Q[:, :2], P[:, :2], atol=1e-9)
    np.testing.assert_allclose(wrap(Q[:, 2] - P[:, 2]), 0.0, atol=1e-9)
    assert np.all(elbow_of(kin, other) == -e)


def test_ik3_refuses_unreachable_poses():
    kin = paper_kin()
    far = np.array([[9.0, 0.0, 0.0], [0.0, -8.5, 1.0]])
    _, ok = ik3(kin, far, np.zeros(2), 1.0)
    assert not ok.any()


def _numeric_configs(kin, pose, psi0, rng, tries=12):
    """Every distinct numerical IK solution found from random starts (no elbow formula)."""
    def res(th):
        f = forward(kin, th, psi0, wrap=False)
        return np.array([f[0] - pose[0], f[1] - pose[1], wrap(f[2] - pose[2])])

    sols = []
    for _ in range(tries):
        s = least_squares(res, rng.uniform(-np.pi, np.pi, 3), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.abs(res(s.x)).max() < 1e-9:
            th = wrap(s.x)
            if not any(np.abs(wrap(th - t)).max() < 1e-6 for t in sols):
                sols.append(th)
    return sols


def _own_elbow(kin, th, psi0):
    """Sign of the turn from VM link 1 to VM link 2, from their inertial directions."""
    from rsplan.planar.kinematics import link_angles

    phi = link_angles(kin, th, psi0)
    v = kin.vm.vectors
    d1 = np.array([math.cos(phi[1]) * v[1, 0] - math.sin(phi[1]) * v[1, 1],
                   math.sin(phi[1]) * v[1, 0] + math.cos(phi[1]) * v[1, 1]])
    d2 = np.array([math.cos(phi[2]) * v[2, 0] - math.sin(phi[2]) * v[2, 1],
                   math.sin(phi[2]) * v[2, 0] + math.cos(phi[2]) * v[2, 1]])
    return float(np.sign(d1[0] * d2[1] - d1[1] * d2[0]))


# --- the cells the margin removes ----------------------------------------------------------------

def _margin_cut(kin, grid, free, attitudes, sigma, theta0):
    """The chain kind's singular-value rule on ``free``, with no pose to check first."""
    return kin.kind.singular_margin(kin, grid, free, attitudes, sigma, theta0, [])


@functools.lru_cache(maxsize=None)
def _coarse_margin(sigma):
    """The paper model on a coarse grid: PGRS over [-10, 10] deg and the margin applied."""
    from rsplan.planar.attitude import annulus
    from rsplan.planar.spaces import spaces

    kin = paper_kin()
    grid = GridSpec(size=(16.0, 16.0, 7.0), cells=(24, 24, 16), base_step=math.radians(5.0))
    lo, hi = math.radians(-10), math.radians(10)
    sp = spaces(grid, annulus(kin), (lo, hi))
    theta0 = np.radians([30.0, 90.0, -30.0])
    res = _margin_cut(kin, grid, sp.pgrs, sp.practical_attitudes, sigma, theta0)
    return kin, grid, sp, res


def test_margin_removes_exactly_the_cells_below_it():
    """Kept and removed cells against a numerical IK: on the start's elbow branch (told apart
    by the turn between VM links 1 and 2), the smallest singular value over the practical
    attitudes is >= sigma_min exactly for the kept cells."""
    sigma = 0.5
    kin, grid, sp, res = _coarse_margin(sigma)
    assert res.applied_to_grid and res.elbow == 1.0
    removed = sp.pgrs & ~res.free
    assert res.removed == int(removed.sum()) > 20
    assert not (res.free & ~sp.pgrs).any()  # a subset of PGRS
    rng = np.random.default_rng(5400)
    picks = []
    for mask in (res.free, removed):
        idx = np.argwhere(mask)
        picks += [(tuple(i), bool(mask is res.free)) for i in idx[rng.choice(len(idx), 4, replace=False)]]
    for cell, kept in picks:
        pose = grid.centre_of(cell)
        smin = np.inf
        for psi0 in sp.practical_attitudes:
            sols = [t for t in _numeric_configs(kin, pose, float(psi0), rng) if _own_elbow(kin, t, psi0) == res.elbow]
            assert len(sols) == 1, (cell, psi0, sols)  # one configuration per branch
            Jg = jacobians(kin, sols[0], float(psi0)).Jg
            smin = min(smin, np.linalg.svd(Jg, compute_uv=False)[-1])
        assert (smin >= sigma) == kept, (cell, smin)
    # pose_sigma_min is the same minimum.
    cell = picks[0][0]
    got = float(pose_sigma_min(kin, grid.centre_of(cell), sp.practical_attitudes, res.elbow)[0])
    assert got >= sigma


def test_margin_is_monotone_and_off_for_long_chains():
    _, _, sp, weak = _coarse_margin(0.2)
    _, _, _, strong = _coarse_margin(0.5)
    assert not (strong.free & ~weak.free).any() and strong.removed > weak.removed
    rng, kin4 = _kin(4, 0)
    grid = GridSpec(cells=(8, 8, 8))
    free = np.ones(grid.shape, dtype=bool)
    r = _margin_cut(kin4, grid, free, [0.0], 10.0, np.zeros(4))
    assert not r.applied_to_grid and r.removed == 0 and r.free is free


def test_segment_in_free_sees_a_removed_cell_between_the_ends():
    grid = GridSpec(size=(4.0, 4.0, 4.0), cells=(4, 4, 4))
    free = np.ones(grid.shape, dtype=bool)
    a, b = grid.centre_of((0, 0, 0)), grid.centre_of((3, 0, 0))
    assert segment_in_free(grid, free, a, b)
    free[2, 0, 0] = False
    assert not segment_in_free(grid, free, a, b)
    free[2, 0, 0] = True
    free[3, 0, 0] = False  # the end's own cell is not asked for
    assert segment_in_free(grid, free, a, b)


# --- the task key and the planner ----------------------------------------------------------------

def _text(extra: str) -> str:
    return (f'name = "t"\nmodel = "{PAPER_MJCF.as_posix()}"\n[start]\njoints_deg = [30.0, 90.0, -30.0]\n'
            'base_attitude_deg = 0.0\n[goal]\npose = [0.0, -4.0, -90.0]\n[limits]\n'
            'base_attitude_deg = [-20.0, 20.0]\n' + extra)


def test_task_key(tmp_path):
    assert parse_task(_text(""), "<t>", tmp_path).constraints.min_singular_value == 0.0
    t = parse_task(_text("[constraints]\nmin_singular_value = 0.05\n"), "<t>", tmp_path)
    assert t.constraints.min_singular_value == 0.05
    with pytest.raises(TaskError, match=r"constraints.min_singular_value: expected a number >= 0"):
        parse_task(_text("[constraints]\nmin_singular_value = -1\n"), "<t>", tmp_path)
    with pytest.raises(TaskError, match=r"constraints.sigma: unknown key"):
        parse_task(_text("[constraints]\nsigma = 1\n"), "<t>", tmp_path)


def test_start_below_the_margin_is_refused(tmp_path):
    from rsplan.planners.planar import REASON_START_SIGMA, plan

    s0 = float(sigma_min_of(paper_kin(), np.radians([30.0, 90.0, -30.0]), 0.0))
    p = plan(parse_task(_text(f"[constraints]\nmin_singular_value = {s0 * 1.01!r}\n"), "<t>", tmp_path),
             with_cross_check=False)
    assert not p.realizable and p.reason == REASON_START_SIGMA
    assert p.constraints.report()["start_singular_value"] == pytest.approx(s0, abs=1e-15)


@functools.lru_cache(maxsize=None)
def _margin_plan(planner: str, sigma: float = 0.1):
    """singular_margin.toml on a 40^3 grid (the suite runs it on the paper's 80^3)."""
    import dataclasses

    from rsplan.planners.planar import plan
    from rsplan.tasks.planar import ConstraintSpec

    t = load_task(TASKS / "singular_margin.toml")
    grid = GridSpec(size=t.grid.size, cells=(40, 40, 40), base_step=t.grid.base_step)
    return plan(dataclasses.replace(t, grid=grid, planner=planner,
                                    constraints=ConstraintSpec(min_singular_value=sigma)),
                with_cross_check=False)


def test_paper_planner_keeps_the_margin_along_the_path():
    """singular_margin.toml: without the margin the paper planner's shortest path runs into the
    singular surface; with it the planner routes around the singular region, and the sigma_min
    of every trajectory sample (numpy's SVD of J_g; MuJoCo's own Jacobians at the worst ones)
    stays above 0.1."""
    from rsplan.planners.planar import REASON_SINGULAR
    from rsplan.reports.planar import plan_report

    p0 = _margin_plan("paper", 0.0)
    assert not p0.realizable and p0.reason == REASON_SINGULAR
    p = _margin_plan("paper")
    assert p.realizable, p.reason
    tr = p.trajectory
    sv = np.linalg.svd(jacobians(p.kin, tr.theta, tr.psi0).Jg, compute_uv=False)[:, -1]
    assert sv.min() >= 0.1
    rep = plan_report(p)["constraints"]
    assert rep["min_singular_value"] == 0.1 and rep["applied_to_grid"] and rep["cells_removed"] > 0
    assert rep["path_min_singular_value"] == pytest.approx(sv.min(), abs=1e-9)
    assert rep["margin_kept"] == pytest.approx(sv.min() - 0.1, abs=1e-9)
    o = MjOracle(compile_xml(PAPER_MJCF.read_text()))
    for i in np.argsort(sv)[:3]:
        o.set_state(tr.theta[i], tr.psi0[i])
        assert np.linalg.svd(o.generalized_jacobian()[0], compute_uv=False)[-1] == pytest.approx(sv[i], abs=1e-9)
    # Each straight segment stays in the cells the margin kept.
    from rsplan.planar.attitude import annulus
    from rsplan.planar.spaces import spaces

    grid = p.task.grid
    sp = spaces(grid, annulus(p.kin), p.practical)
    kept = _margin_cut(p.kin, grid, sp.pgrs, sp.practical_attitudes, 0.1, p.task.start_joints).free
    for a, b in zip(p.waypoints[:-1], p.waypoints[1:]):
        assert segment_in_free(grid, kept, a, b)


def test_attitude_planner_keeps_the_margin_too():
    p = _margin_plan("attitude")
    assert p.realizable and p.task.planner == "attitude"
    sv = np.linalg.svd(jacobians(p.kin, p.trajectory.theta, p.trajectory.psi0).Jg, compute_uv=False)[:, -1]
    assert sv.min() >= 0.1
    assert p.constraints.report()["margin_kept"] == pytest.approx(sv.min() - 0.1, abs=1e-9)
