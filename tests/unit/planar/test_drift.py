"""The timing law a5 cannot steer the base (rsplan.planar.drift).

With zero momentum the system is driftless, so Psi0 at a given point of a fixed task-space path
does not depend on how fast the path is travelled. These tests measure that three ways:

- rsplan.planar.drift.a5_sweep (the code under test) at equal arc length;
- an independent fixed-step RK4 in *time* (theta_dot = Jg^-1 xi_dot(t)), once on nodes of equal
  arc length and once on nodes of equal time, to show that the timing really changed;
- MuJoCo physics (sim.physics.execute.simulate) for a5 in {min, 0, max}, compared at equal arc length
  and at equal time.

Measured on the paper path (with the via point), a5 over its whole admissible range:
  prediction, equal arc length: a5_sweep spread 9.0e-10 deg (1.4e-9 on the direct path); own RK4
                                6e-11 deg (1.5e-10 direct), 1000 steps per segment;
  prediction, equal time:       own RK4 spread 1.44 deg (3.26 deg on the direct path);
  MuJoCo, equal arc length:     8e-9 deg (5e-9 deg for a5 max), cubic interpolation in s;
  MuJoCo, equal time:           0.72 deg (a5 min) and 0.81 deg (a5 max) against a5 = 0.
"""
from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest
from numpy.polynomial import polynomial as P
from scipy.interpolate import CubicSpline

from rsplan.planar.drift import a5_sweep, eq41_search
from rsplan.planar.kinematics import jacobians
from rsplan.planar.trajectory import path_parameter
from rsplan.planners.planar import plan
from rsplan.tasks.planar import load_task
from rsplan.timing.quintic import a5_nonnegative_range, quintic

from rs_helpers import ROOT

DEG = math.pi / 180
TASKS = ROOT / "tasks"


@functools.lru_cache(maxsize=None)
def paper_plan(name: str):
    """The plain paper planner's plan of a suite task (cached: planning takes ~0.3 s)."""
    task = dataclasses.replace(load_task(TASKS / f"{name}.toml"), planner="paper")
    p = plan(task, with_cross_check=False)
    assert p.realizable and p.trajectory is not None
    return p


def seg_distances(waypoints):
    return [float(np.hypot(*(b[:2] - a[:2]))) for a, b in zip(waypoints[:-1], waypoints[1:])]


# ---------------------------------------------------------------------------------------------
# The admissible a5 range (v(t) >= 0).

def _v_over_double_roots(coef, te):
    """v(t) = t^2 (te - t)^2 (alpha + beta t) for every quintic with v(0) = v'(0) = v(te) =
    v'(te) = 0; return the linear factor's coefficients (alpha, beta) and the division remainder."""
    quad = P.polymul([0.0, 0.0, 1.0], P.polypow([te, -1.0], 2))
    q, r = P.polydiv(coef, quad)
    return np.pad(q, (0, 2 - len(q))), r  # polydiv drops a zero leading coefficient (a5 = 0)


def _v_min_sign_exact(coef, te):
    """min over [0, te] of the linear factor alpha + beta t: v >= 0 on [0, te] exactly when >= 0."""
    q, _ = _v_over_double_roots(coef, te)
    return min(P.polyval(0.0, q), P.polyval(te, q))


def _v_min_dense(coef, te, n=400_001):
    t = np.linspace(0.0, te, n)
    return float(P.polyval(t, coef).min())


DISTANCES = [3.929623834122426, 5.1478150704935, 4.0]  # the paper's two segments; the direct path


@pytest.mark.parametrize("d", DISTANCES)
def test_a5_range_ends_keep_v_nonnegative_and_just_beyond_do_not(d):
    te, dt = 20.0, 0.05
    lo, hi = a5_nonnegative_range(d, te, dt)
    assert lo < 0.0 < hi
    vmax = float(P.polyval(np.linspace(0, te, 2001), quintic(d, te, dt, 0.0).coefficients).max())
    for a5 in (lo, hi):
        coef = quintic(d, te, dt, a5).coefficients
        q, r = _v_over_double_roots(coef, te)
        assert np.abs(r).max() < 1e-12 * vmax  # the double-root factorisation holds
        # Measured: -5.6e-15 m/s at worst (rounding; the former grid bisection dipped to -2.2e-10).
        assert _v_min_dense(coef, te) >= -1e-12 * vmax
    for a5 in (lo * 1.01, hi * 1.01):
        coef = quintic(d, te, dt, a5).coefficients
        assert _v_min_sign_exact(coef, te) < 0
        assert _v_min_dense(coef, te) < -1e-8 * vmax  # clearly negative, not rounding
    # Inside the range v is non-negative exactly (the linear factor is positive at both ends).
    for a5 in (lo * 0.99, 0.0, hi * 0.99):
        assert _v_min_sign_exact(quintic(d, te, dt, a5).coefficients, te) > 0


@pytest.mark.parametrize("d", DISTANCES)
def test_a5_range_ends_match_the_closed_form_edges(d):
    """v = t^2 (te - t)^2 (alpha + beta t) and (alpha, beta) are affine in a5, so the exact edges
    are where alpha = 0 or alpha + beta te = 0 (a5_nonnegative_range now uses that closed form;
    its former bisection on a 2001-point grid put the ends 0.1 % outside)."""
    te, dt = 20.0, 0.05
    lo, hi = a5_nonnegative_range(d, te, dt)
    f0 = _v_over_double_roots(quintic(d, te, dt, 0.0).coefficients, te)[0]
    f1 = _v_over_double_roots(quintic(d, te, dt, 1e-6).coefficients, te)[0]
    slope = (f1 - f0) / 1e-6  # per unit a5, for alpha and beta
    edges = []
    for g0, g1 in ((f0[0], slope[0]), (f0[0] + f0[1] * te, slope[0] + slope[1] * te)):
        edges.append(-g0 / g1)
    exact_lo, exact_hi = min(edges), max(edges)
    assert exact_lo < 0 < exact_hi
    assert abs(lo - exact_lo) <= 1e-7 * abs(exact_lo)
    assert abs(hi - exact_hi) <= 1e-7 * abs(exact_hi)


@pytest.mark.parametrize("d", DISTANCES[:1])
def test_a5_range_ends_keep_v_nonnegative_exactly(d):
    lo, hi = a5_nonnegative_range(d, 20.0, 0.05)
    for a5 in (lo, hi):
        assert _v_min_sign_exact(quintic(d, 20.0, 0.05, a5).coefficients, 20.0) >= 0


# ---------------------------------------------------------------------------------------------
# Prediction: Psi0 at equal arc length vs at equal time.

def _invert_progress(coef, s, te):
    """Times at which the normalised progress of velocity coefficients ``coef`` reaches s."""
    ic = P.polyint(coef)
    total = P.polyval(te, ic)
    lo, hi = np.zeros_like(s), np.full_like(s, te)
    for _ in range(60):
        mid = (lo + hi) / 2
        below = P.polyval(mid, ic) / total < s
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return (lo + hi) / 2


def rk4_in_time(kin, waypoints, theta0, psi00, coefs, nodes):
    """Own fixed-step RK4 of theta_dot = Jg^-1 xi_dot(t), Psi0_dot = Jbm theta_dot in time.

    coefs: (k, segments, 6) velocity coefficients of k timing laws; nodes: (k, segments, q)
    the step times within each segment (0 .. te), per law. xi_dot(t) = v(t) / D (b - a), D the
    integral of v over the segment. Returns Psi0 (k, segments * (q - 1) + 1) at the nodes.
    """
    k = coefs.shape[0]
    th = np.broadcast_to(np.asarray(theta0, float), (k, kin.n)).copy()
    ps = np.full(k, float(psi00))
    out = [ps.copy()]
    for j, (a, b) in enumerate(zip(waypoints[:-1], waypoints[1:])):
        c = coefs[:, j]
        total = np.array([P.polyval(nodes[i, j, -1], P.polyint(c[i])) for i in range(k)])

        def f(t, th, ps):
            v = np.array([P.polyval(t[i], c[i]) for i in range(k)]) / total
            J = jacobians(kin, th, ps)
            td = np.linalg.solve(J.Jg, (v[:, None] * (b - a)[None])[..., None])[..., 0]
            return td, np.sum(J.Jbm_psi * td, axis=-1)

        T = nodes[:, j]
        for q in range(T.shape[1] - 1):
            t, h = T[:, q], T[:, q + 1] - T[:, q]
            k1t, k1p = f(t, th, ps)
            k2t, k2p = f(t + h / 2, th + h[:, None] / 2 * k1t, ps + h / 2 * k1p)
            k3t, k3p = f(t + h / 2, th + h[:, None] / 2 * k2t, ps + h / 2 * k2p)
            k4t, k4p = f(t + h, th + h[:, None] * k3t, ps + h * k3p)
            th = th + h[:, None] / 6 * (k1t + 2 * k2t + 2 * k3t + k4t)
            ps = ps + h / 6 * (k1p + 2 * k2p + 2 * k3p + k4p)
            out.append(ps.copy())
    return np.array(out).T


@functools.lru_cache(maxsize=None)
def own_sweep(name: str, q: int = 1001):
    """Own RK4 under a5 = (min, 0, max) of each segment: Psi0 at equal arc length (the arc
    length of the a5 = 0 law at q uniform times) and at equal time (q uniform times)."""
    p = paper_plan(name)
    te, dt = p.task.timing.segment_duration_s, p.task.timing.interval_s
    W = p.waypoints
    dists = seg_distances(W)
    ranges = [a5_nonnegative_range(d, te, dt) for d in dists]
    laws = [[r[0] for r in ranges], [0.0] * len(dists), [r[1] for r in ranges]]
    coefs = np.array([[quintic(d, te, dt, a5).coefficients for d, a5 in zip(dists, law)] for law in laws])
    tn = np.linspace(0.0, te, q)
    nodes_s = np.empty((3, len(dists), q))
    for j in range(len(dists)):
        ic = P.polyint(coefs[1, j])
        s = P.polyval(tn, ic) / P.polyval(te, ic)
        for i in range(3):
            nodes_s[i, j] = _invert_progress(coefs[i, j], s, te)
    nodes_t = np.broadcast_to(tn, (3, len(dists), q))
    th0, ps0 = p.task.start_joints, p.task.start_base_attitude
    return (rk4_in_time(p.kin, W, th0, ps0, coefs, nodes_s),
            rk4_in_time(p.kin, W, th0, ps0, coefs, nodes_t))


@pytest.mark.parametrize("name", ["paper_3dof", "paper_3dof_direct"])
def test_a5_sweep_psi0_at_equal_arc_length_is_the_same(name):
    p = paper_plan(name)
    tm = p.task.timing
    sw = a5_sweep(p.kin, p.waypoints, p.task.start_joints, p.task.start_base_attitude,
                  duration_s=tm.segment_duration_s, interval_s=tm.interval_s,
                  fractions=(-1.0, -0.5, 0.0, 0.5, 1.0))
    # The sweep spans each segment's whole admissible range.
    for i, d in enumerate(seg_distances(p.waypoints)):
        lo, hi = a5_nonnegative_range(d, tm.segment_duration_s, tm.interval_s)
        assert sw.a5[0, i] == pytest.approx(lo, rel=1e-12) and sw.a5[-1, i] == pytest.approx(hi, rel=1e-12)
        assert sw.a5[2, i] == 0.0
    # Measured: 9.1e-10 deg on the paper path.
    assert sw.spread < 1e-7 * DEG
    assert np.max(np.ptp(sw.psi0, axis=0)) == pytest.approx(sw.spread)
    # Independent: the end attitude and the drift agree with the own RK4 and with the plan.
    at_s, _ = own_sweep(name)
    np.testing.assert_allclose(sw.psi0[[0, 2, 4], -1], at_s[:, -1], atol=1e-8 * DEG)
    assert np.max(np.abs(sw.psi0 - sw.psi0[2])) < 1e-7 * DEG
    assert sw.psi0.min() == pytest.approx(p.trajectory.psi0.min(), abs=1e-4 * DEG)


@pytest.mark.parametrize("name,min_time_spread_deg", [("paper_3dof", 1.0), ("paper_3dof_direct", 2.0)])
def test_own_rk4_equal_arc_length_vs_equal_time(name, min_time_spread_deg):
    """The timing laws differ (Psi0 at equal time moves by over a degree), Psi0 at equal arc
    length does not (measured 6e-11 / 1.5e-10 deg, the RK4's own error, falling as h^4)."""
    at_s, at_t = own_sweep(name)
    spread_s = np.max(np.ptp(at_s, axis=0))
    spread_t = np.max(np.ptp(at_t, axis=0))
    assert spread_s < 1e-7 * DEG
    assert spread_t > 1e-3 * DEG
    assert spread_t > min_time_spread_deg * DEG  # measured 1.44 deg (via) and 3.26 deg (direct)
    # Both end at the same attitude: the end of the path is the same point.
    np.testing.assert_allclose(at_t[:, -1], at_s[:, -1], atol=1e-8 * DEG)
    # Own RK4 against the planner's DOP853 prediction for a5 = 0 at equal times.
    # Own nodes every 0.02 s, the plan's samples every 0.05 s: compare every 0.1 s.
    p = paper_plan(name)
    assert p.task.timing.interval_s == 0.05 and p.task.timing.segment_duration_s == 20.0
    np.testing.assert_allclose(at_t[1, ::5], p.trajectory.psi0[::2], atol=1e-8 * DEG)


# ---------------------------------------------------------------------------------------------
# MuJoCo: the same sweep through physics.

def _common_a5_range(p):
    tm = p.task.timing
    ranges = [a5_nonnegative_range(d, tm.segment_duration_s, tm.interval_s) for d in seg_distances(p.waypoints)]
    return max(r[0] for r in ranges), min(r[1] for r in ranges)


@pytest.fixture(scope="module")
def mujoco_sweep():
    from sim.physics.execute import simulate

    base = paper_plan("paper_3dof")
    lo, hi = _common_a5_range(base)
    assert lo < 0 < hi
    out = {}
    for a5 in (lo, 0.0, hi):
        task = dataclasses.replace(base.task, timing=dataclasses.replace(base.task.timing, a5=a5))
        p = plan(task, with_cross_check=False)
        assert p.realizable
        np.testing.assert_allclose(p.waypoints, base.waypoints, atol=0)  # the same path
        assert all(sg.profile.coefficients[5] == a5 for sg in p.trajectory.segments)
        r = simulate(p)
        out[a5] = (p, r.t, path_parameter(p.trajectory, r.t), r.base_attitude)
    return out


def test_mujoco_psi0_at_equal_arc_length_does_not_depend_on_a5(mujoco_sweep):
    (_, t_ref, s_ref, b_ref) = mujoco_sweep[0.0]
    nseg = int(round(s_ref[-1]))
    # Reference (a5 = 0) measured Psi0 as a function of s, one cubic spline per segment.
    splines = []
    for i in range(nseg):
        sel = (s_ref >= i) & (s_ref <= i + 1)
        ss, bb = s_ref[sel], b_ref[sel]
        keep = np.concatenate([[True], np.diff(ss) > 0])
        splines.append(CubicSpline(ss[keep], bb[keep]))
    for a5, (_, t, s, b) in mujoco_sweep.items():
        if a5 == 0.0:
            continue
        np.testing.assert_array_equal(t, t_ref)
        # The timing changed: the same time is a different point of the path.
        assert np.max(np.abs(s - s_ref)) > 1e-3
        # Equal time: measured 0.72 deg (a5 min) and 0.81 deg (a5 max).
        assert np.max(np.abs(b - b_ref)) > 0.1 * DEG
        # Equal arc length: measured 8.1e-9 deg (a5 min) and 5.2e-9 deg (a5 max).
        diff = 0.0
        for i in range(nseg):
            sel = (s >= i) & (s <= i + 1)
            diff = max(diff, float(np.max(np.abs(splines[i](s[sel]) - b[sel]))))
        assert diff < 1e-6 * DEG
    # The physics moved the base at all (this is not a comparison of constants).
    assert np.ptp(b_ref) > 1.0 * DEG


# ---------------------------------------------------------------------------------------------
# Eq. 41: the search over a5, done honestly.

def test_eq41_search_cannot_keep_the_direct_path_inside_a_tight_limit():
    p = paper_plan("paper_3dof_direct")
    tm = p.task.timing
    bounds = (-4.0 * DEG, 20.0 * DEG)
    assert p.trajectory.psi0.min() < bounds[0]  # the direct path drifts to about -5.85 deg
    res = eq41_search(p.kin, p.waypoints, p.task.start_joints, p.task.start_base_attitude, bounds,
                      duration_s=tm.segment_duration_s, interval_s=tm.interval_s).report()
    assert res["found"] is False and res["a5"] is None
    assert res["a5_tried"] >= 2
    lo, hi = a5_nonnegative_range(seg_distances(p.waypoints)[0], tm.segment_duration_s, tm.interval_s)
    assert res["a5_range_per_segment"][0] == pytest.approx([lo, hi], rel=1e-12)
    assert res["psi0_spread_at_equal_arc_deg"] < 1e-7
    # Every a5 gives the same peak drift: the direct path's, about 5.85 deg.
    peaks = np.array(res["peak_deg"])
    assert len(peaks) == res["a5_tried"]
    assert np.ptp(peaks) < 1e-7
    assert peaks[0] == pytest.approx(-np.degrees(p.trajectory.psi0.min()), abs=1e-4)
    assert "cannot steer the base" in res["conclusion"]
    assert "change the path" in res["conclusion"]


def test_eq41_search_finds_an_a5_when_the_limit_is_loose():
    p = paper_plan("paper_3dof_direct")
    tm = p.task.timing
    res = eq41_search(p.kin, p.waypoints, p.task.start_joints, p.task.start_base_attitude,
                      (-20.0 * DEG, 20.0 * DEG), duration_s=tm.segment_duration_s, interval_s=tm.interval_s).report()
    assert res["found"] is True
    lo, hi = res["a5_range_per_segment"][0]
    assert len(res["a5"]) == 1 and lo <= res["a5"][0] <= hi


def test_planner_attaches_eq41_only_when_the_shortest_path_leaves_the_range():
    tight = plan(dataclasses.replace(load_task(TASKS / "tight_limit.toml"), planner="paper"),
                 with_cross_check=False)
    assert tight.eq41 is not None and tight.eq41.found is False
    assert "cannot steer the base" in tight.eq41.conclusion
    assert paper_plan("paper_3dof").eq41 is None
