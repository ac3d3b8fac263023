"""The ``limits`` law of a planar chain: each segment's joint path theta(sigma) integrated in the
path parameter with the chain's own joint rates (rsplan.planar.redundancy, Eq. 53-55) and timed
by TOPP-RA (rsplan.timing.toppra) under the chain's free-floating dynamics (rsplan.planar.dynamics)."""
from __future__ import annotations

import numpy as np
from rsplan.core.ode import solve_ivp

from rsplan.core.errors import PlanningError
from rsplan.planar import dynamics
from rsplan.planar.kinematics import Kinematics
from rsplan.planar.redundancy import joint_rates
from rsplan.planar.trajectory import (ATOL, RTOL, SINGULAR_SIGMA, JointLimitError, Segment, SingularityError,
    Trajectory, limit_events)
from rsplan.timing.toppra import (JointLimits, SampledProfile, SigmaPath, joint_limits,  # noqa: F401
    limits_profile, segment_samples)


class PlanarDynamics:
    """The planar chain's free-floating joint-space dynamics (rsplan.planar.dynamics) in the form
    rsplan.timing.toppra asks for; no damping (the planar models have none on their joints)."""

    def __init__(self, kin: Kinematics):
        self.kin = kin
        self.damping = np.zeros(kin.n)

    def mass_matrix(self, q):
        return dynamics.mass_matrix(self.kin, q)

    def bias(self, q, qd):
        return dynamics.bias(self.kin, q, qd)

    def inverse_dynamics(self, q, qd, qdd):
        return dynamics.inverse_dynamics(self.kin, q, qd, qdd)


class _JointPath(SigmaPath):
    """theta(sigma) of one segment for TOPP-RA (toppra's geometric-path interface): the dense
    solution of d theta / d sigma = rates(theta, Psi0, end - start) (Eq. 53-55 in the path
    parameter), exact first derivative from the rates, second by central differences of it.
    Integration stops, as rsplan.planar.trajectory's does in time, where J_g turns singular
    (SingularityError) or a joint reaches the end of its range (JointLimitError); the time those
    give is ``t0``, the segment's start (the segment is not timed until its path is known)."""

    def __init__(self, kin: Kinematics, a, b, theta0, psi0: float, t0: float = 0.0):
        self.kin, self.d = kin, np.asarray(b, float) - np.asarray(a, float)
        self.names, self.dynamics = kin.chain.joint_names, PlanarDynamics(kin)
        n = kin.n

        def rhs(s, y):
            td, pd, sigma = joint_rates(kin, y[:n], y[n], self.d)
            if sigma < SINGULAR_SIGMA:
                raise SingularityError(t0, float(sigma))
            return np.concatenate([td, [pd]])

        events = limit_events(kin)
        y0 = np.concatenate([np.asarray(theta0, float), [float(psi0)]])
        sol = solve_ivp(rhs, (0.0, 1.0), y0, method="DOP853", rtol=RTOL, atol=ATOL, dense_output=True,
                        events=[e for e, _ in events] or None)
        if sol.status == 1:
            k = next(i for i, te_ in enumerate(sol.t_events) if len(te_))
            j, side, bound = events[k][1]
            raise JointLimitError(t0, j, kin.chain.joint_names[j], bound, side,
                                  where=f"at {100 * float(sol.t_events[k][0]):.1f} % of the segment that starts at "
                                        f"t = {t0:.3f} s (timed by the joint limits)")
        if not sol.success:
            raise PlanningError(f"integration of a segment's joint path failed: {sol.message}")
        self.sol = sol.sol
        self.end = sol.y[:, -1]
        # TOPP-RA's path parameter is s = L sigma: L = 1 first; where TOPP-RA finds no profile
        # (a short segment needs a d sigma / dt beyond what its solver handles: a 0.1 mm segment
        # failed), limits_profile retries with L the largest joint travel rate along sigma.
        self.length = 1.0

    def travel_rate(self) -> float:
        """The largest |d theta_k / d sigma| along the segment (sampled)."""
        return float(np.max(np.abs(self._rate(np.linspace(0.0, 1.0, 33)))))

    def _rate(self, s):
        y = self.sol(np.clip(s, 0.0, 1.0)).T
        return joint_rates(self.kin, y[:, :-1], y[:, -1], self.d, with_sigma=False)[0]

    def __call__(self, ss, order: int = 0):
        ss = np.atleast_1d(np.asarray(ss, dtype=float))
        if order == 0:
            return self.sol(np.clip(ss, 0.0, 1.0)).T[:, :-1]
        if order == 1:
            return self._rate(ss)
        h = 1e-5
        return (self._rate(ss + h) - self._rate(ss - h)) / (2 * h)



class _TimedPath:
    """A segment's (theta, Psi0) as a function of absolute time: the joint path at sigma(t - t0),
    shaped like an OdeSolution's output ((n + 1, k))."""

    def __init__(self, path: _JointPath, profile, t0: float):
        self.path, self.profile, self.t0 = path, profile, t0

    def __call__(self, t):
        return self.path.sol(self.profile.progress(np.asarray(t, dtype=float) - self.t0))


def limits_trajectory(kin: Kinematics, waypoints, theta0, psi0_start: float, limits: JointLimits,
                      interval_s: float, quantum_s: float = 0.0) -> Trajectory:
    """The straight segments between ``waypoints``, each a joint path integrated in sigma from
    the state the previous one ends in and timed by TOPP-RA (:func:`limits_profile`), sampled
    every ``interval_s`` within each segment as rsplan.planar.trajectory samples the quintic's."""
    waypoints = np.asarray(waypoints, dtype=float)
    segs, sols, ts, ys, xi_dot = [], [], [], [], []
    t0, th, ps = 0.0, np.asarray(theta0, float), float(psi0_start)
    for idx, (a, b) in enumerate(zip(waypoints[:-1], waypoints[1:])):
        path = _JointPath(kin, a, b, th, ps, t0)
        prof = limits_profile(path, limits, quantum_s)
        seg = Segment(start=a, end=b, profile=prof, t0=t0)
        te = prof.duration_s
        tt = segment_samples(t0, te, interval_s, first=idx == 0)
        sol = _TimedPath(path, prof, t0)
        segs.append(seg)
        sols.append(sol)
        ts.append(tt)
        ys.append(sol(tt).T)
        xi_dot.append(seg.pose_rate(tt))
        th, ps, t0 = path.end[:-1], float(path.end[-1]), t0 + te
    t, y, xi_dot = np.concatenate(ts), np.concatenate(ys), np.concatenate(xi_dot)
    theta, psi0 = y[:, :-1], y[:, -1]
    theta_dot, _, sigma = joint_rates(kin, theta, psi0, xi_dot)
    return Trajectory(segments=tuple(segs), t=t, theta=theta, theta_dot=theta_dot, psi0=psi0, sigma_min=sigma,
                      solutions=tuple(sols), kin=kin)
