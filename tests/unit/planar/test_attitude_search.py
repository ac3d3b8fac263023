"""The attitude-aware planner (rsplan.planar.attitude_search and the planner's "attitude"
mode) keeps the predicted base attitude inside the practical range along the whole path.

Every path the planner returns is checked independently here: its waypoints are re-integrated
with an own RK4 of d theta / ds = Jg^-1 (b - a) along each straight segment (the system is
driftless, tests/unit/planar/test_drift.py), the exact trajectory is evaluated densely, and each segment is
sampled densely against the closed-form PGRS margin.

Measured (paper model, [-4, 20] deg, no via point): the paper planner's path drifts to
-5.8547 deg; the attitude-aware path ("length") stays in [-3.86, 0.23] deg; the "peak" objective
on the direct task ([-20, 20] deg) peaks at about 0.22 deg against 5.85 deg for "length".
Exact paths depend on A* tie-breaks, so only their properties are asserted.
"""
from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest

from rsplan.planar.attitude import annulus, pgrs_margin
from rsplan.planar.attitude_search import SIGMA_FLOOR, regular, attitude_astar, integrate_straight
from rsplan.planar.kinematics import forward, jacobians
from rsplan.planners.planar import REASON_ATTITUDE, REASON_NO_PATH, REASON_OK, REASON_SINGULAR, plan
from rsplan.reports.planar import plan_report
from rsplan.tasks.planar import load_task
from rsplan.timing.quintic import quintic
from rsplan.planar.trajectory import Segment, integrate

from rs_helpers import ROOT

DEG = math.pi / 180
TASKS = ROOT / "tasks"


def planned(name: str, planner: str = "attitude", objective: str = "length"):
    return _planned(name, planner, objective)


@functools.lru_cache(maxsize=None)
def _planned(name, planner, objective):
    task = dataclasses.replace(load_task(TASKS / f"{name}.toml"), planner=planner, objective=objective)
    return plan(task, with_cross_check=False)


def rk4_path(kin, waypoints, theta0, psi00, steps: int = 200):
    """Own RK4 of (theta, Psi0) along the straight segments, ``steps`` per segment, in the path
    parameter: d theta / ds = Jg^-1 (b - a), d Psi0 / ds = Jbm d theta / ds."""
    th, ps = np.asarray(theta0, float).copy(), float(psi00)
    ths, pss = [th.copy()], [ps]

    def f(th, ps, d):
        J = jacobians(kin, th, ps)
        td = np.linalg.solve(J.Jg, d)
        return td, float(J.Jbm_psi @ td)

    for a, b in zip(waypoints[:-1], waypoints[1:]):
        d = (b - a) / steps
        for _ in range(steps):
            k1 = f(th, ps, d)
            k2 = f(th + k1[0] / 2, ps + k1[1] / 2, d)
            k3 = f(th + k2[0] / 2, ps + k2[1] / 2, d)
            k4 = f(th + k3[0], ps + k3[1], d)
            th = th + (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]) / 6
            ps = ps + (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]) / 6
            ths.append(th.copy())
            pss.append(ps)
    return np.array(ths), np.array(pss)


def own(p):
    return rk4_path(p.kin, p.waypoints, p.task.start_joints, p.task.start_base_attitude)


def dense(p, n=20001):
    """The exact trajectory at n times: theta, Psi0, sigma_min(Jg), det(Jg)."""
    t = np.linspace(0.0, p.trajectory.duration_s, n)
    th, _, ps = p.trajectory.evaluate(t)
    Jg = jacobians(p.kin, th, ps).Jg
    return th, ps, np.linalg.svd(Jg, compute_uv=False)[:, -1], np.linalg.det(Jg)


def min_pgrs_margin(p, samples=4001):
    an = annulus(p.kin)
    s = np.linspace(0.0, 1.0, samples)[:, None]
    W = p.waypoints
    return min(float(pgrs_margin(an, a + s * (b - a), *p.practical).min()) for a, b in zip(W[:-1], W[1:]))


# ---------------------------------------------------------------------------------------------
# A tight limit: [-4, 20] deg on the paper's direct task.

def test_paper_planner_leaves_a_tight_limit():
    p = planned("tight_limit", "paper")
    assert p.realizable and p.reason == REASON_OK
    assert len(p.waypoints) == 2  # the straight line
    _, ps = own(p)
    assert ps.min() == pytest.approx(-5.8547 * DEG, abs=1e-3 * DEG)  # pinned: the paper path's drift
    assert p.trajectory.psi0.min() == pytest.approx(ps.min(), abs=1e-5 * DEG)
    assert ps.min() < p.practical[0] == pytest.approx(-4.0 * DEG)
    assert plan_report(p)["planner"] == "paper"


def test_attitude_planner_keeps_the_base_inside_a_tight_limit():
    p = planned("tight_limit")
    assert p.realizable and p.reason == REASON_OK
    assert plan_report(p)["planner"] == "attitude"
    lo, hi = p.practical
    assert lo == pytest.approx(-4.0 * DEG)
    assert len(p.waypoints) > 2  # not the straight line, which leaves the limit
    np.testing.assert_allclose(p.waypoints[0], p.start_pose, atol=1e-12)
    np.testing.assert_allclose(p.waypoints[-1], p.goal_pose, atol=1e-12)
    # The planner's own samples, the exact trajectory between them, and an own re-integration.
    assert lo <= p.trajectory.psi0.min() and p.trajectory.psi0.max() <= hi
    _, ps_exact, _, _ = dense(p)
    th_own, ps_own = own(p)
    assert lo <= ps_exact.min() and ps_exact.max() <= hi
    assert lo <= ps_own.min() and ps_own.max() <= hi
    assert ps_own.min() == pytest.approx(ps_exact.min(), abs=1e-5 * DEG)
    assert ps_own.max() == pytest.approx(ps_exact.max(), abs=1e-5 * DEG)
    # It goes somewhere: the own integration ends at the goal pose.
    end = forward(p.kin, th_own[-1], ps_own[-1])
    assert np.hypot(*(end[:2] - p.goal_pose[:2])) < 1e-6
    # Eq. 41's report belongs to the path a planner returns: this one stays inside, so none.
    assert p.eq41 is None


@pytest.mark.parametrize("case", [("tight_limit", "length"), ("paper_3dof_direct", "peak"),
                                  ("near_singularity", "length")])
def test_every_segment_of_an_attitude_path_lies_in_the_continuous_pgrs(case):
    p = planned(case[0], "attitude", case[1])
    assert p.realizable
    assert min_pgrs_margin(p) >= 0.0


def test_peak_objective_gives_a_smaller_peak_than_length():
    by_length = planned("paper_3dof_direct", "attitude", "length")
    by_peak = planned("paper_3dof_direct", "attitude", "peak")
    assert by_length.realizable and by_peak.realizable
    psi_start = by_peak.task.start_base_attitude
    peak_len = np.max(np.abs(own(by_length)[1] - psi_start))
    peak_pk = np.max(np.abs(rk4_path(by_peak.kin, by_peak.waypoints, by_peak.task.start_joints, psi_start,
                                     steps=2000)[1] - psi_start))
    _, ps_exact, _, _ = dense(by_peak)
    assert np.max(np.abs(ps_exact - psi_start)) == pytest.approx(peak_pk, abs=1e-5 * DEG)
    # Measured: 5.85 deg for "length" (the straight line), 0.22 deg for "peak".
    assert peak_len > 5.0 * DEG
    assert peak_pk < 0.5 * peak_len
    assert peak_pk < 1.0 * DEG
    # ... at the cost of length.
    def length(p):
        return sum(np.hypot(*(b[:2] - a[:2])) for a, b in zip(p.waypoints[:-1], p.waypoints[1:]))
    assert length(by_peak) > length(by_length)


# ---------------------------------------------------------------------------------------------
# Two different failures: no path under the limit, and no PGRS path at all.

def test_tight_limit_grid_search_says_what_it_searched():
    # The grid search alone (the hold fallback off): its reason is a search result, not a proof.
    task = dataclasses.replace(load_task(TASKS / "paper_3dof_hold.toml"), hold_fallback=False)
    p = plan(task, with_cross_check=False)
    assert not p.realizable and p.trajectory is None
    assert p.reason == REASON_ATTITUDE == "no path found that keeps the base limit"
    assert "attitude-aware grid search (80x80x80 cells) found none" in p.detail and "not a proof" in p.detail
    r = plan_report(p)
    assert r["reason"] == REASON_ATTITUDE and r["reason_kind"] == "search"
    # A PGRS path exists: the paper planner finds one, and it leaves +-0.2 deg.
    q = planned("paper_3dof_hold", "paper")
    assert q.realizable and q.waypoints is not None
    _, ps = own(q)
    assert ps.min() < q.practical[0]


DISCONNECTED_MJCF = """<mujoco model="pgrs_split">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 0" timestep="0.001" integrator="RK4"><flag contact="disable"/></option>
  <default><joint damping="0" armature="0" frictionloss="0" limited="false"/>
    <geom contype="0" conaffinity="0" density="0"/></default>
  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="base_free"/>
      <inertial pos="0 0 0" mass="2000" diaginertia="3000 3000 3000"/>
      <body name="link1" pos="3.0 0 0">
        <joint name="joint1" type="hinge" axis="0 0 1"/>
        <inertial pos="1.0 0 0" mass="1" diaginertia="0.01 0.4 0.4"/>
        <body name="link2" pos="2.0 0 0">
          <joint name="joint2" type="hinge" axis="0 0 1"/>
          <inertial pos="0.5 0 0" mass="1" diaginertia="0.01 0.1 0.1"/>
          <body name="link3" pos="1.0 0 0">
            <joint name="joint3" type="hinge" axis="0 0 1"/>
            <inertial pos="0.25 0 0" mass="1" diaginertia="0.01 0.05 0.05"/>
            <site name="end_effector" pos="0.5 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""

# A heavy base with joint 1 three metres out and middle links of 2 m and 1 m: the VM reaches an
# annulus 1 m <= |W - B(Psi0)| <= 3 m around B(Psi0) = R(Psi0) b0, |b0| = 3 m. Over Psi0 in
# [-40, 40] deg the chord of B's arc (3.9 m) exceeds r_out - r_in (2 m), so the holes around the
# arc cut the common region into an inner and an outer piece: PGRS is disconnected.
DISCONNECTED_TASK = """name = "pgrs-split"
model = "split.xml"
[start]
joints_deg = [25.7685, -145.4214, 119.6529]   # wrist at (4.3, 0) m: the outer piece
base_attitude_deg = 0.0
[goal]
pose = [1.5, 0.0, 0.0]                        # wrist at (1.0, 0) m: the inner piece
[limits]
base_attitude_deg = [-40.0, 40.0]
"""


@pytest.fixture(scope="module")
def split_task(tmp_path_factory):
    d = tmp_path_factory.mktemp("split")
    (d / "split.xml").write_text(DISCONNECTED_MJCF)
    (d / "split.toml").write_text(DISCONNECTED_TASK)
    return load_task(d / "split.toml")


def _wrist(an, pose):
    c, s = math.cos(pose[2] - an.ee_offset), math.sin(pose[2] - an.ee_offset)
    return np.array(pose[:2]) - np.array([c * an.last[0] - s * an.last[1], s * an.last[0] + c * an.last[1]])


def test_disconnected_pgrs_gives_no_connected_path(split_task):
    from scipy import ndimage

    results = {}
    for planner in ("attitude", "paper"):
        p = plan(dataclasses.replace(split_task, planner=planner), with_cross_check=False)
        results[planner] = p
        assert not p.realizable and p.trajectory is None
        assert p.reason == REASON_NO_PATH == "no connected path in PGRS"
        assert p.reason != REASON_ATTITUDE
    p = results["attitude"]
    lo, hi = p.practical
    assert (lo, hi) == pytest.approx((-40 * DEG, 40 * DEG))
    an = annulus(p.kin)
    assert an.r_in > 0.9 and 2 * an.L0 * math.sin((hi - lo) / 2) > an.r_out - an.r_in
    # Start and goal are in PGRS, with room to spare.
    assert np.all(pgrs_margin(an, np.array([p.start_pose, p.goal_pose]), lo, hi) > 0.2)
    # Independently: the wrist points of PGRS in the plane, from the annulus distances to
    # B(Psi0) at 201 base attitudes, fall into two pieces, start and goal in different ones.
    xs = np.linspace(-8.0, 8.0, 401)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    inside = np.ones(X.shape, dtype=bool)
    for psi in np.linspace(lo, hi, 201):
        bx, by = an.L0 * math.cos(psi + an.gamma0), an.L0 * math.sin(psi + an.gamma0)
        dist = np.hypot(X - bx, Y - by)
        inside &= (dist >= an.r_in) & (dist <= an.r_out)
    lab, n = ndimage.label(inside, structure=np.ones((3, 3)))
    assert n == 2

    def piece(pose):
        w = _wrist(an, pose)
        return lab[int(round((w[0] + 8) / 0.04)), int(round((w[1] + 8) / 0.04))]

    assert piece(p.start_pose) > 0 and piece(p.goal_pose) > 0
    assert piece(p.start_pose) != piece(p.goal_pose)
    # ... and so do the planner's PGRS cells (26-connected).
    lab3, _ = ndimage.label(p.spaces.pgrs, structure=np.ones((3, 3, 3)))
    g = split_task.grid
    assert lab3[g.index_of(p.start_pose)] != lab3[g.index_of(p.goal_pose)]


# ---------------------------------------------------------------------------------------------
# The search's integrator and its guard against dynamic singularities.

def test_integrate_straight_matches_the_trajectory_integrator():
    p = planned("paper_3dof", "paper")
    a, b = p.waypoints[0], p.waypoints[1]
    theta0, psi00 = p.task.start_joints, p.task.start_base_attitude
    steps = 200
    ths, pss = integrate_straight(p.kin, theta0, psi00, a, b[None], steps=steps)
    assert ths.shape == (1, steps + 1, 3) and pss.shape == (1, steps + 1)
    prof = quintic(float(np.hypot(*(b[:2] - a[:2]))), 20.0, 0.05)
    tr = integrate(p.kin, [Segment(start=a, end=b, profile=prof, t0=0.0)], theta0, psi00, 0.05)
    np.testing.assert_allclose(ths[0, -1], tr.theta[-1], atol=1e-9)
    assert pss[0, -1] == pytest.approx(tr.psi0[-1], abs=1e-9)
    # Half way along the segment: the time where the profile's progress is 1/2 (symmetric law).
    t_half = 10.0
    assert prof.progress(t_half) == pytest.approx(0.5, abs=1e-12)
    y = tr.solutions[0](t_half)
    np.testing.assert_allclose(ths[0, steps // 2], y[:3], atol=1e-9)
    assert pss[0, steps // 2] == pytest.approx(y[3], abs=1e-9)
    # Batched over several ends = one by one.
    ends = np.array([b, p.waypoints[2], (a + b) / 2])
    tb, pb = integrate_straight(p.kin, theta0, psi00, a, ends, steps=20)
    for j, e in enumerate(ends):
        t1, p1 = integrate_straight(p.kin, theta0, psi00, a, e[None], steps=20)
        np.testing.assert_allclose(tb[j], t1[0], atol=1e-14)
        np.testing.assert_allclose(pb[j], p1[0], atol=1e-14)


def test_regular_states_need_the_floor_and_the_start_side_of_the_singular_surface():
    kin = planned("paper_3dof", "paper").kin
    thetas = np.radians([[30, 90, -30], [30, -90, -30], [30, 180, -30], [0, 0, 0]])
    Jg = jacobians(kin, thetas, np.zeros(4)).Jg
    sig = np.linalg.svd(Jg, compute_uv=False)[:, -1]
    det = np.linalg.det(Jg)
    # Own figures: regular with det > 0; regular with det < 0; close to singular; singular.
    assert sig[0] > 0.4 and det[0] > 0 and sig[1] > 0.3 and det[1] < 0
    assert 0.01 < sig[2] < 0.03 and sig[3] < 1e-12
    np.testing.assert_array_equal(regular(kin, Jg, SIGMA_FLOOR, 1.0), [True, False, True, False])
    np.testing.assert_array_equal(regular(kin, Jg, SIGMA_FLOOR, -1.0), [False, True, False, False])
    np.testing.assert_array_equal(regular(kin, Jg, 0.05, 1.0), [True, False, False, False])


def test_paper_planner_meets_the_dynamic_singularity():
    p = planned("near_singularity", "paper")
    assert not p.realizable and p.trajectory is None
    assert p.reason == REASON_SINGULAR == "dynamic singularity on the path"
    # Independently: along the paper's straight path an own RK4 runs into sigma_min(Jg) ~ 0.
    W = p.waypoints
    assert W is not None
    th, ps = rk4_path(p.kin, W, p.task.start_joints, p.task.start_base_attitude, steps=400)
    sig = np.linalg.svd(jacobians(p.kin, th, ps).Jg, compute_uv=False)[:, -1]
    det = np.linalg.det(jacobians(p.kin, th, ps).Jg)
    # Measured: sigma_min falls to 0.0011 and det(Jg) changes sign (the surface is crossed).
    assert sig.min() < SIGMA_FLOOR
    assert det[0] > 0 and np.any(det < 0)


def test_attitude_planner_keeps_clear_of_the_dynamic_singularity():
    p = planned("near_singularity")
    assert p.realizable and p.reason == REASON_OK
    assert "singularity" in p.detail
    _, ps, sig, det = dense(p)
    # Measured: 0.092 on the exact trajectory (20001 times), det(Jg) > 0 throughout.
    assert sig.min() >= SIGMA_FLOOR == 0.01
    assert np.all(np.sign(det) == np.sign(det[0]))
    th_own, ps_own = own(p)
    Jg = jacobians(p.kin, th_own, ps_own).Jg
    assert np.linalg.svd(Jg, compute_uv=False)[:, -1].min() >= SIGMA_FLOOR
    assert np.all(np.linalg.det(Jg) > 0)
    lo, hi = p.practical
    assert lo <= ps.min() and ps.max() <= hi


def test_attitude_astar_refuses_a_start_outside_the_shrunk_range():
    p = planned("paper_3dof", "paper")
    grid = p.task.grid
    lo, hi = p.practical
    # The start's Psi0 (0) lies outside [lo + margin, hi - margin] when the margin is 21 deg.
    assert attitude_astar(p.kin, grid, p.spaces.pgrs, annulus(p.kin), p.start_pose, p.task.start_joints,
                          0.0, p.goal_pose, (lo, hi), margin=21 * DEG, bin_width=0.25 * DEG) is None
