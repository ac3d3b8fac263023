"""The joint trajectory theta(t) and predicted base attitude Psi0(t) (Eq. 53-55) on the paper's
path: convergence in the integrator tolerance, the end pose, the base attitude of Fig. 45, an
independent RK4, and MuJoCo's momentum balance along the way."""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from rs_helpers import PAPER_MJCF, MjOracle, compile_xml, paper_kin
from rsplan.core.errors import PlanningError
from rsplan.planar.kinematics import forward, jacobians
from rsplan.timing.quintic import quintic
from rsplan.planar.trajectory import (ATOL, RTOL, SINGULAR_SIGMA, Segment, SingularityError, final_pose_error,
    integrate)

DEG = math.pi / 180
THETA0 = np.radians([30.0, 90.0, -30.0])
VIA = np.array([2.1, 0.7, -12.5363 * DEG])
GOAL = np.array([0.0, -4.0, -90.0 * DEG])
TE, DT = 20.0, 0.05


def paper_segments():
    kin = paper_kin()
    pts = [forward(kin, THETA0, 0.0), VIA, GOAL]
    segs = []
    for i, (a, b) in enumerate(zip(pts[:-1], pts[1:])):
        d = float(np.hypot(*(b[:2] - a[:2])))
        segs.append(Segment(start=a, end=b, profile=quintic(d, TE, DT), t0=i * TE))
    return segs


@functools.lru_cache(maxsize=None)
def traj_at(rtol, atol):
    return integrate(paper_kin(), paper_segments(), THETA0, 0.0, DT, rtol=rtol, atol=atol)


def test_stated_tolerances():
    tr = traj_at(RTOL, ATOL)
    assert len(tr.t) == 2 * 400 + 1
    np.testing.assert_allclose(np.diff(tr.t), DT, atol=1e-12)
    assert tr.duration_s == 40.0


def test_convergence_in_the_tolerance():
    a, b, c = traj_at(1e-8, 1e-10), traj_at(1e-10, 1e-12), traj_at(1e-12, 1e-14)
    d_ac = np.abs(a.theta - c.theta).max()
    d_bc = np.abs(b.theta - c.theta).max()
    assert d_bc < d_ac
    assert np.abs(b.theta[-1] - c.theta[-1]).max() < 1e-7
    assert np.abs(b.psi0 - c.psi0).max() < 1e-7
    assert np.abs(a.psi0 - c.psi0).max() > np.abs(b.psi0 - c.psi0).max()


def test_end_pose_and_tracking():
    tr = traj_at(RTOL, ATOL)
    kin = paper_kin()
    end = forward(kin, tr.theta[-1], tr.psi0[-1])
    assert np.hypot(*(end[:2] - GOAL[:2])) < 1e-8
    assert abs(end[2] - GOAL[2]) < 1e-8
    pos, att = final_pose_error(tr)
    assert pos < 1e-8 and att < 1e-8
    # The whole way: the integrated state reproduces the planned pose.
    got = forward(kin, tr.theta, tr.psi0, wrap=False)
    want = tr.desired_pose(tr.t)
    assert np.abs(got - want).max() < 1e-7
    # The via point is passed at t = 20 s.
    k = int(np.argmin(np.abs(tr.t - TE)))
    np.testing.assert_allclose(forward(kin, tr.theta[k], tr.psi0[k]), VIA, atol=1e-8)


def test_base_attitude_of_fig45():
    tr = traj_at(RTOL, ATOL)
    lo, hi = np.degrees(tr.psi0.min()), np.degrees(tr.psi0.max())
    assert -20.0 <= lo and hi <= 20.0  # the practical range
    assert max(abs(lo), abs(hi)) < 3.0  # "maximum base attitude deflection doesn't exceed 3 deg"
    # Pinned: computed here (the paper shows the curve, not the numbers).
    assert lo == pytest.approx(-2.1157, abs=1e-3)
    assert hi == pytest.approx(0.1793, abs=1e-3)
    assert tr.psi0[0] == 0.0


def own_rk4(kin, segs, theta0, psi0, h):
    """Classical RK4 of theta_dot = J_g^-1 xi_dot, Psi0_dot = J_bm theta_dot along the segments,
    with the path's rate from an own evaluation of the quintic (a0..a5) of each segment."""
    P = np.polynomial.polynomial

    def xi_dot(seg, t):
        a = seg.profile.coefficients
        sigma_dot = P.polyval(t - seg.t0, a) / P.polyval(TE, P.polyint(a))
        return sigma_dot * (seg.end - seg.start)

    def f(seg, t, y):
        J = jacobians(kin, y[:3], y[3])
        td = np.linalg.solve(J.Jg, xi_dot(seg, t))
        return np.concatenate([td, [J.Jbm_psi @ td]])

    y = np.concatenate([theta0, [psi0]])
    out = [y.copy()]
    for seg in segs:
        n = int(round(TE / h))
        for i in range(n):
            t = seg.t0 + i * h
            k1 = f(seg, t, y)
            k2 = f(seg, t + h / 2, y + h / 2 * k1)
            k3 = f(seg, t + h / 2, y + h / 2 * k2)
            k4 = f(seg, t + h, y + h * k3)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            out.append(y.copy())
    return np.array(out)


def test_psi0_against_an_independent_rk4():
    tr = traj_at(RTOL, ATOL)
    h = 0.05  # the sample interval, so the states line up
    ys = own_rk4(paper_kin(), paper_segments(), THETA0, 0.0, h)
    assert ys.shape == (len(tr.t), 4)
    assert np.abs(ys[:, 3] - tr.psi0).max() < 1e-8
    assert np.abs(ys[:, :3] - tr.theta).max() < 1e-8


def test_momentum_balance_in_mujoco_along_the_path():
    """At sample times: MuJoCo's zero-momentum base rates for the planned joint rates give the
    planned end-effector velocity and the rate of the predicted base attitude."""
    tr = traj_at(RTOL, ATOL)
    o = MjOracle(compile_xml(PAPER_MJCF.read_text()))
    ts = np.linspace(0.5, 39.5, 14)
    th, td, ps = tr.evaluate(ts)
    h = 1e-4
    _, _, ps_p = tr.evaluate(ts + h)
    _, _, ps_m = tr.evaluate(ts - h)
    for i, t in enumerate(ts):
        o.set_state(th[i], ps[i])
        qvel = o.zero_momentum(td[i])
        seg = tr.segments[0 if t < TE else 1]
        np.testing.assert_allclose(o.site_velocity(qvel), seg.pose_rate(t), atol=1e-8)
        assert o.base_yaw_rate(qvel) == pytest.approx((ps_p[i] - ps_m[i]) / (2 * h), abs=1e-7)
        Jg, _, _ = o.generalized_jacobian()
        assert np.linalg.svd(Jg, compute_uv=False)[-1] == pytest.approx(
            float(np.interp(t, tr.t, tr.sigma_min)), abs=5e-3)


def test_min_singular_value():
    """sigma_min of J_g along the path against a J_g assembled from MuJoCo's own Jacobians
    (mj_jacSite, mj_jacSubtreeCom, mj_angmomMat under zero momentum), every 40th sample."""
    tr = traj_at(RTOL, ATOL)
    oracle = MjOracle(compile_xml(PAPER_MJCF.read_text(encoding="utf-8")))
    for i in range(0, len(tr.t), 40):
        oracle.set_state(tr.theta[i], tr.psi0[i])
        Jg = oracle.generalized_jacobian()[0]
        assert tr.sigma_min[i] == pytest.approx(np.linalg.svd(Jg, compute_uv=False)[-1], rel=1e-8)
    assert tr.sigma_min.min() > SINGULAR_SIGMA
    assert tr.sigma_min.min() == pytest.approx(0.4186, abs=1e-3)  # pinned: the paper gives none


def test_singularity_is_reported():
    """A straight line out of the workspace must run into a dynamic singularity (the arm
    stretches out) and be refused, not integrated through."""
    kin = paper_kin()
    a = forward(kin, THETA0, 0.0)
    b = np.array([7.5, 0.0, 0.0])
    seg = Segment(start=a, end=b, profile=quintic(float(np.hypot(*(b - a)[:2])), TE, DT), t0=0.0)
    with pytest.raises(SingularityError) as ei:
        integrate(kin, [seg], THETA0, 0.0, DT)
    assert isinstance(ei.value, PlanningError)
    assert 0.0 < ei.value.t < TE and ei.value.sigma < SINGULAR_SIGMA
    assert "\n" not in str(ei.value)
