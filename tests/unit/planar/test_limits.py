"""Joint limits: ranges from the MJCF, membership with limits (exact for 3 joints,
certified for more) against dense joint-space sampling and a numerical IK, the planning domain,
the trajectory stopping at a range end, and MuJoCo's limited joints.

Oracles: MuJoCo (the compiled ranges, the executed runs), the forward map sampled densely over
the joint ranges, and scipy least squares for inverse kinematics.
"""
from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import least_squares

from rs_helpers import ROOT, compile_xml, random_chain, wrap
from rsplan.planar.attitude import annulus, in_crs
from rsplan.planar.kinds import make_kinematics
from rsplan.planar.kinematics import forward
from rsplan.planar.limits import margin_to_limits, ranges_of, reachable_within_limits, representative, within
from rsplan.planar.chain import chain_from_mjmodel, load_chain
from rsplan.tasks.planar import load_task

MJCF = ROOT / "mjcf"
TASKS = ROOT / "tasks"
DEG = math.pi / 180


def _limited(n, seed, width=(1.0, 4.0)):
    """A random chain with random ranges (some joints unlimited when n > 3)."""
    rng = np.random.default_rng(8100 + 7 * n + seed)
    chain = chain_from_mjmodel(compile_xml(random_chain(rng, n=n).xml))
    centre = rng.uniform(-np.pi, np.pi, n)
    half = rng.uniform(*width, n) / 2
    r = np.column_stack([centre - half, centre + half])
    if n > 3:
        r[rng.integers(0, n)] = (-np.inf, np.inf)
    chain = dataclasses.replace(chain, joint_ranges=r)
    return rng, make_kinematics(chain)


def test_ranges_come_from_the_mjcf():
    lim = load_chain(MJCF / "ffsm_3dof_limited.xml")
    np.testing.assert_allclose(lim.joint_ranges, np.radians([[-170, 170], [-150, 150], [-150, 150]]), atol=1e-15)
    assert load_chain(MJCF / "ffsm_3dof.xml").joint_ranges is None
    four = load_chain(MJCF / "ffsm_4dof_limited.xml")
    np.testing.assert_allclose(np.degrees(four.joint_ranges), [[-170, 170], [-150, 150], [-140, 140], [-120, 120]],
                               atol=1e-12)
    # The limited models are the unlimited ones apart from the joints.
    for a, b in (("ffsm_3dof.xml", "ffsm_3dof_limited.xml"), ("ffsm_4dof.xml", "ffsm_4dof_limited.xml")):
        ca, cb = load_chain(MJCF / a), load_chain(MJCF / b)
        for f in ("masses", "inertias", "a", "b", "beta", "signs"):
            np.testing.assert_array_equal(getattr(ca, f), getattr(cb, f))
    # One limited joint in degrees (MJCF's default angle unit); the others are unbounded.
    xml = (MJCF / "ffsm_3dof.xml").read_text().replace('<compiler angle="radian"', '<compiler angle="degree"')
    xml = xml.replace('<joint name="joint2" type="hinge" axis="0 0 1" pos="0 0 0"/>',
                      '<joint name="joint2" type="hinge" axis="0 0 1" pos="0 0 0" limited="true" range="-45 60"/>')
    xml = xml.replace('<key name="paper_start"', '<key name="unused"').split("<keyframe>")[0] + "</mujoco>"
    ch = chain_from_mjmodel(compile_xml(xml))
    np.testing.assert_allclose(ch.joint_ranges[1], np.radians([-45, 60]), atol=1e-15)
    assert np.all(np.isinf(ch.joint_ranges[[0, 2]]))


def test_representative_takes_angles_modulo_two_pi_into_the_range():
    ok, rep = representative([350 * DEG, -350 * DEG, 200 * DEG, 0.5], [-20 * DEG] * 4, [20 * DEG] * 4)
    np.testing.assert_array_equal(ok, [True, True, False, False])
    np.testing.assert_allclose(rep[:2], [-10 * DEG, 10 * DEG], atol=1e-12)
    ok, rep = representative(5.0, -np.inf, np.inf)
    assert ok and rep == 5.0
    # A range wider than a turn holds every angle.
    ok, _ = representative(np.linspace(-10, 10, 101), -4.0, 4.0)
    assert ok.all()
    r = np.array([[-1.0, 1.0], [-np.inf, np.inf]])
    np.testing.assert_allclose(margin_to_limits(r, [0.25, 3.0]), [0.75, np.inf])


# --- membership with limits --------------------------------------------------------------------

def _numeric_solutions(kin, pose, psi0, rng, tries=16):
    """Distinct IK solutions of a 3-joint chain at fixed Psi0 (scipy least squares)."""
    def res(th):
        f = forward(kin, th, psi0, wrap=False)
        return np.array([f[0] - pose[0], f[1] - pose[1], wrap(f[2] - pose[2])])

    sols = []
    for _ in range(tries):
        s = least_squares(res, rng.uniform(-np.pi, np.pi, kin.n), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.abs(res(s.x)).max() < 1e-9:
            th = wrap(s.x)
            if not any(np.abs(wrap(th - t)).max() < 1e-6 for t in sols):
                sols.append(th)
    return sols


@pytest.mark.parametrize("seed", range(3))
def test_three_joint_membership_is_exact(seed):
    """Completeness against dense sampling within the ranges (every sampled configuration's
    pose is a member, with a certificate), and soundness against a numerical IK (a pose refused
    has no configuration within the ranges)."""
    rng, kin = _limited(3, seed, width=(2.5, 5.5))
    R = ranges_of(kin)
    th = rng.uniform(R[:, 0], R[:, 1], (3000, 3))
    ps = rng.uniform(-np.pi, np.pi, 3000)
    P = forward(kin, th, ps)
    member, cert = reachable_within_limits(kin, P, ps)
    assert member.all()
    np.testing.assert_allclose(forward(kin, cert, ps)[:, :2], P[:, :2], atol=1e-9)
    assert within(R, cert)[0].all()
    # Poses reachable without limits: refused ones have only out-of-range configurations.
    an = annulus(kin)
    th = rng.uniform(-np.pi, np.pi, (400, 3))
    ps = rng.uniform(-np.pi, np.pi, 400)
    P = forward(kin, th, ps)
    member, _ = reachable_within_limits(kin, P, ps)
    assert (~member).sum() > 20 and member.sum() > 20
    for i in np.flatnonzero(~member)[:12]:
        sols = _numeric_solutions(kin, P[i], ps[i], rng)
        assert 1 <= len(sols) <= 2
        assert not any(within(R, s)[0] for s in sols)
    assert in_crs(an, P, ps).all()


@pytest.mark.parametrize("n", [4, 5, 6])
def test_certified_membership_marks_only_members(n):
    """More joints: a marked pose comes with a configuration within the ranges that reproduces
    it; the fraction of sampled members it misses is small (measured against dense sampling)."""
    rng, kin = _limited(n, 0, width=(2.0, 5.0))
    R = ranges_of(kin)
    lo, hi = np.where(np.isfinite(R[:, 0]), R[:, 0], -np.pi), np.where(np.isfinite(R[:, 1]), R[:, 1], np.pi)
    th = rng.uniform(lo, hi, (600, n))
    ps = rng.uniform(-np.pi, np.pi, 600)
    P = forward(kin, th, ps)
    member, cert = reachable_within_limits(kin, P, ps)
    assert within(R, cert[member])[0].all()
    Q = forward(kin, cert[member], ps[member])
    np.testing.assert_allclose(Q[:, :2], P[member, :2], atol=1e-9)
    np.testing.assert_allclose(wrap(Q[:, 2] - P[member, 2]), 0.0, atol=1e-9)
    assert np.isnan(cert[~member]).all()
    assert member.mean() > 0.9  # every one of these poses is a member: misses are the method's


LIMIT_SETTINGS = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@LIMIT_SETTINGS
@given(n=st.integers(3, 6), seed=st.integers(0, 10_000), width=st.floats(0.3, 6.0), shrink=st.floats(0.2, 1.0))
def test_membership_with_limits_is_within_membership_without(n, seed, width, shrink):
    """Property: with limits ⊆ without (Eq. 3 only removes), and narrower ranges ⊆ wider
    ones (exactly so for 3 joints)."""
    rng = np.random.default_rng(seed)
    chain = chain_from_mjmodel(compile_xml(random_chain(rng, n=n).xml))
    c = rng.uniform(-np.pi, np.pi, n)
    wide = np.column_stack([c - width / 2, c + width / 2])
    narrow = np.column_stack([c - shrink * width / 2, c + shrink * width / 2])
    k_wide = make_kinematics(dataclasses.replace(chain, joint_ranges=wide))
    k_narrow = make_kinematics(dataclasses.replace(chain, joint_ranges=narrow))
    an = annulus(k_wide)
    R = an.L0 + an.r_out + an.lipschitz_psi
    poses = np.column_stack([rng.uniform(-R, R, (300, 2)), rng.uniform(-np.pi, np.pi, 300)])
    # Half the poses reachable for sure (from random configurations), half at random.
    th = rng.uniform(-np.pi, np.pi, (150, n))
    ps = rng.uniform(-np.pi, np.pi, 300)
    poses[:150] = forward(k_wide, th, ps[:150])
    m_wide, _ = reachable_within_limits(k_wide, poses, ps, samples=6)
    m_narrow, _ = reachable_within_limits(k_narrow, poses, ps, samples=6)
    free = in_crs(an, poses, ps)
    if n == 3:
        assert not (m_wide & ~free).any()
        assert not (m_narrow & ~m_wide).any()
    else:  # rounding at the annulus boundary aside (in_crs is exact there only to fp)
        d = np.hypot(*(np.array(_wrist_minus_base(an, poses, ps))))
        inside = (d >= an.r_in - 1e-9) & (d <= an.r_out + 1e-9)
        assert not (m_wide & ~inside).any() and not (m_narrow & ~inside).any()


def _wrist_minus_base(an, poses, ps):
    from rsplan.planar.attitude import wrist

    wx, wy = wrist(an, poses)
    g = ps + an.gamma0
    return wx - an.L0 * np.cos(g), wy - an.L0 * np.sin(g)


# --- the planning domain ----------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def _plans():
    from rsplan.planners.planar import plan

    t = load_task(TASKS / "limits_detour.toml")
    t = dataclasses.replace(t, planner="paper")
    free_model = dataclasses.replace(t, model_path=MJCF / "ffsm_3dof.xml")
    return plan(t, with_cross_check=False), plan(free_model, with_cross_check=False)


def test_planner_keeps_the_trajectory_within_the_ranges():
    """limits_detour.toml: the unlimited model's shortest PGRS path takes a joint past its range
    end; with the limits the path goes round and every trajectory sample keeps its margin."""
    limited, free = _plans()
    R = np.radians([[-170, 170], [-150, 150], [-150, 150]])
    assert free.realizable and margin_to_limits(R, free.trajectory.theta).min() < -0.5 * DEG
    assert limited.realizable, limited.reason
    m = margin_to_limits(R, limited.trajectory.theta)
    assert m.min() > 0
    jl = limited.joint_limits.report()
    assert jl["applied_to_grid"] and jl["cells_removed"] > 0
    assert jl["path_margin_deg"] == pytest.approx(np.degrees(m.min()), abs=1e-9)
    assert jl["path_margin_joint"] == int(np.argmin(m.min(axis=0))) + 1
    assert jl["start_margin_deg"] == pytest.approx(60.0, abs=1e-9)


def test_domain_cells_hold_a_configuration_within_limits():
    """Kept cells: the start's-branch configuration at the centre is within the ranges at every
    practical attitude; removed cells: at some attitude it is not (recomputed with a numerical
    IK whose two solutions are told apart by the turn between VM links 1 and 2)."""
    from rsplan.core.grid import GridSpec
    from rsplan.planar.kinematics import link_angles
    from rsplan.planar.spaces import spaces

    kin = make_kinematics(load_chain(MJCF / "ffsm_3dof_limited.xml"))
    grid = GridSpec(size=(16.0, 16.0, 7.0), cells=(20, 20, 16), base_step=math.radians(10.0))
    sp = spaces(grid, annulus(kin), (-20 * DEG, 20 * DEG))
    th0 = np.radians([30.0, 90.0, -30.0])
    dom = kin.kind.joint_limits(kin, grid, sp.pgrs, sp.practical_attitudes, th0, [])
    removed = sp.pgrs & ~dom.free
    assert not (dom.free & ~sp.pgrs).any() and removed.sum() == dom.removed > 10
    R = ranges_of(kin)
    v = kin.vm.vectors

    def elbow(th, psi0):
        phi = link_angles(kin, th, psi0)
        a1, a2 = phi[1] + math.atan2(v[1, 1], v[1, 0]), phi[2] + math.atan2(v[2, 1], v[2, 0])
        return math.copysign(1.0, math.sin(a2 - a1))

    rng = np.random.default_rng(8200)
    for mask, kept in ((dom.free, True), (removed, False)):
        idx = np.argwhere(mask)
        for cell in idx[rng.choice(len(idx), 4, replace=False)]:
            pose = grid.centre_of(cell)
            ok_all = True
            for psi0 in sp.practical_attitudes:
                sols = [s for s in _numeric_solutions(kin, pose, float(psi0), rng) if elbow(s, psi0) == dom.elbow]
                assert len(sols) == 1
                ok_all &= bool(within(R, sols[0])[0])
            assert ok_all == kept, cell


def test_integration_stops_where_a_joint_reaches_its_range_end():
    """The unlimited path integrated on the limited chain stops exactly where the unlimited
    trajectory crosses the range end, and says which joint, which end and when."""
    from rsplan.planar.trajectory import timed_trajectory
    from rsplan.core.errors import JointLimitError

    limited, free = _plans()
    R = np.radians([[-170, 170], [-150, 150], [-150, 150]])
    m = margin_to_limits(R, free.trajectory.theta)
    k = int(np.argmax(m.min(axis=1) < 0))
    j = int(np.argmin(m[k]))
    kin_lim = make_kinematics(load_chain(MJCF / "ffsm_3dof_limited.xml"))
    with pytest.raises(JointLimitError) as ei:
        timed_trajectory(kin_lim, free.waypoints, free.task.timing, free.task.start_joints, free.task.start_base_attitude)
    e = ei.value
    assert e.joint == j and e.name == f"joint{j + 1}"
    assert e.bound == pytest.approx(R[j, 0] if free.trajectory.theta[k, j] < 0 else R[j, 1], abs=1e-15)
    # The crossing time from the unlimited trajectory's dense output.
    from scipy.optimize import brentq

    def g(t):
        return margin_to_limits(R, free.trajectory.evaluate(np.array([t]))[0][0])[j]

    t_cross = brentq(g, free.trajectory.t[k - 1], free.trajectory.t[k], xtol=1e-10)
    assert e.t == pytest.approx(t_cross, abs=1e-6)
    assert f"joint {j + 1} ('joint{j + 1}') would leave its range" in str(e)


# --- MuJoCo --------------------------------------------------------------------------------------

def test_mujoco_measures_the_margin_and_enforces_the_limits():
    """The limited plan in MuJoCo (limited joints): the measured margin to the range ends is
    the planned one. The unlimited model's plan executed on the limited model drives a joint
    into its range end: MuJoCo's joint-limit constraint holds it there, the joint no longer
    follows the plan, and the verdict fails."""
    from sim.physics.execute import simulate
    from sim.physics.measure import measure
    from sim.physics.verdict import judge

    limited, free = _plans()
    r = simulate(limited)
    m = measure(r)
    assert m.joint_limit_margin_min == pytest.approx(math.radians(limited.joint_limits.report()["path_margin_deg"]), abs=1e-8)
    assert judge(limited, m).passed
    r2 = simulate(free, model_path=MJCF / "ffsm_3dof_limited.xml")
    m2 = measure(r2)
    R = np.radians([[-170, 170], [-150, 150], [-150, 150]])
    planned_past = -margin_to_limits(R, free.trajectory.theta).min()
    assert planned_past > 0.5 * DEG
    # The joint is stopped at the end of its range (within MuJoCo's soft-constraint give)...
    assert -m2.joint_limit_margin_min < 0.2 * planned_past
    # ... so it leaves the planned motion, and the verdict names what failed.
    assert m2.joint_error_max > 0.5 * planned_past
    v = judge(free, m2)
    assert not v.passed
    # Without limits in the executed model, the same plan runs clean.
    assert measure(simulate(free)).joint_limit_margin_min is None
