"""The ``limits`` law of a spatial chain: each straight segment's joint path theta(sigma)
integrated in the path parameter with the trajectory's own joint rates (rsplan.spatial.path:
J_g^+ or J_p^+, the joint-limit push, the reaction null space; Eq. 49-55 in 3-D) and timed by
TOPP-RA (rsplan.timing.toppra) under the free-floating dynamics of the compiled model
(rsplan.model.dynamics: MuJoCo's mass matrix with the armature, its bias forces; the joints'
damping taken from the torque limit as rsplan.timing.toppra says).

The rates are homogeneous of degree one in the task rate (the null-space terms are linear in the
minimum-norm rates, the joint-limit push is scaled by the task speed), so d theta / d sigma and
d q / d sigma follow from the segment's geometry alone (v = p_b - p_a, omega = the slerp's axis u)
and the path is the quintic's, only travelled at another pace: the base attitude along it is the
same to the integrator's tolerance.
"""
from __future__ import annotations

import dataclasses

import numpy as np
from rsplan.core.ode import solve_ivp

from rsplan.core import rotation
from rsplan.core.errors import PlanningError, SingularityError
from rsplan.model.dynamics import free_base, reduced_dynamics
from rsplan.spatial.chain import SpatialChain, frames
from rsplan.spatial.path import (
    ATOL,
    RTOL,
    SINGULAR_SIGMA,
    SpatialTrajectory,
    joint_rates_batch,
    rates_at,
    rates_function,
)
from rsplan.timing.toppra import JointLimits, SigmaPath, limits_profile, segment_samples


class SpatialDynamics:
    """The chain's free-floating joint-space dynamics from the compiled model (the form
    rsplan.timing.toppra asks for): M~ (armature included), c~ without the passive forces, and
    the joints' damping (N m s/rad), which the torque constraint handles itself."""

    def __init__(self, model, base_body: str, joint_names):
        self.fb = free_base(model, base_body, joint_names)
        self.damping = np.asarray(model.dof_damping, dtype=float)[self.fb.joint_dof].copy()

    def mass_matrix(self, q):
        return reduced_dynamics(self.fb, np.atleast_2d(q), None)[0]

    def bias(self, q, qd):
        return reduced_dynamics(self.fb, q, qd, passive=False)[1]

    def inverse_dynamics(self, q, qd, qdd):
        M, c = reduced_dynamics(self.fb, q, qd, passive=False)
        return (M @ np.asarray(qdd, dtype=float)[..., None])[..., 0] + c


class _JointPath(SigmaPath):
    """theta(sigma) and the base attitude q(sigma) of one segment: the dense solution of
    d(theta, q)/d sigma at the task rate (p_b - p_a, u), from (``theta0``, ``quat0``); exact first
    derivative from the rates, second by central differences of it. A dynamic singularity stops it
    as it stops the integration in time (SingularityError at the segment's start ``t0``)."""

    def __init__(self, chain: SpatialChain, seg, theta0, quat0, mode: str, avoid: bool, dynamics, t0: float):
        self.chain, self.seg, self.mode, self.avoid = chain, seg, mode, avoid
        self.held = seg.q_a is not None
        self.d, self.u = np.asarray(seg.p_b - seg.p_a, dtype=float), np.asarray(seg.axis, dtype=float)
        self.names, self.dynamics = tuple(chain.joint_names), dynamics
        n = chain.n
        rates = rates_function(chain, self.held, mode, avoid)

        def rhs(s, y):
            q = y[n:] / np.linalg.norm(y[n:])
            td, w0, sigma = rates(y[:n], q, self.d, self.u)
            if not sigma > SINGULAR_SIGMA:
                raise SingularityError(t0, float(sigma))
            return np.concatenate([td, 0.5 * rotation.mul(np.concatenate([[0.0], w0]), q)])

        y0 = np.concatenate([np.asarray(theta0, dtype=float), np.asarray(quat0, dtype=float)])
        sol = solve_ivp(rhs, (0.0, 1.0), y0, method="DOP853", rtol=RTOL, atol=ATOL, dense_output=True)
        if not sol.success:
            raise PlanningError(f"integration of a segment's joint path failed: {sol.message}")
        self.sol = sol.sol
        self.end = sol.y[:, -1].copy()
        self.end[n:] /= np.linalg.norm(self.end[n:])
        self.length = 1.0

    def _state(self, s):
        y = self.sol(np.clip(np.atleast_1d(s), 0.0, 1.0)).T
        n = self.chain.n
        return y[:, :n], y[:, n:] / np.linalg.norm(y[:, n:], axis=1)[:, None]

    def _rate(self, s):
        theta, q = self._state(s)
        k = len(theta)
        return joint_rates_batch(self.chain, theta, q, np.broadcast_to(self.d, (k, 3)),
                                 np.broadcast_to(self.u, (k, 3)), held=self.held, mode=self.mode,
                                 avoid_limits=self.avoid)

    def travel_rate(self) -> float:
        return float(np.max(np.abs(self._rate(np.linspace(0.0, 1.0, 33)))))

    def __call__(self, ss, order: int = 0):
        ss = np.atleast_1d(np.asarray(ss, dtype=float))
        if order == 0:
            return self._state(ss)[0]
        if order == 1:
            return self._rate(ss)
        h = 1e-5
        return (self._rate(ss + h) - self._rate(ss - h)) / (2 * h)


class _TimedPath:
    """A segment's (theta, q) as a function of absolute time, shaped like an OdeSolution's output
    ((n + 4, k)): the joint path at sigma(t - t0)."""

    def __init__(self, path: _JointPath, profile, t0: float):
        self.path, self.profile, self.t0 = path, profile, t0

    def __call__(self, t):
        return self.path.sol(self.profile.progress(np.asarray(t, dtype=float) - self.t0))


def limits_trajectory(chain: SpatialChain, segments, theta0, quat0, limits: JointLimits, dynamics, interval_s: float,
                      *, mode: str, avoid_limits: bool, quantum_s: float = 0.0) -> SpatialTrajectory:
    """The straight segments of ``segments`` (their geometry; the quintic's timing is replaced),
    each a joint path integrated in sigma from the state the previous one ends in and timed by
    TOPP-RA (rsplan.timing.toppra.limits_profile), sampled every ``interval_s`` within each."""
    new, sols, ts, ys = [], [], [], []
    t0, th, q = 0.0, np.asarray(theta0, dtype=float), np.asarray(quat0, dtype=float)
    n = chain.n
    for idx, seg in enumerate(segments):
        path = _JointPath(chain, seg, th, q, mode, avoid_limits, dynamics, t0)
        prof = limits_profile(path, limits, quantum_s)
        te = prof.duration_s
        tt = segment_samples(t0, te, interval_s, first=idx == 0)
        sol = _TimedPath(path, prof, t0)
        new.append(dataclasses.replace(seg, t0=t0, profile=prof))
        sols.append(sol)
        ts.append(tt)
        ys.append(sol(tt).T)
        th, q, t0 = path.end[:n], path.end[n:], t0 + te
    t, Y = np.concatenate(ts), np.concatenate(ys)
    theta, quat = Y[:, :n], Y[:, n:] / np.linalg.norm(Y[:, n:], axis=1)[:, None]
    held = segments[0].q_a is not None
    v, w = rates_at(new, t)
    td = joint_rates_batch(chain, theta, quat, v, w, held=held, mode=mode, avoid_limits=avoid_limits)
    return SpatialTrajectory(chain=chain, segments=tuple(new), held=held, mode=mode, avoid_limits=avoid_limits, t=t,
                             theta=theta, theta_dot=td, quat=quat, ee_pos=frames(chain, theta, quat).ee_pos,
                             solutions=tuple(sols))
