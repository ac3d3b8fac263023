"""Cartesian paths of a spatial chain at zero momentum: straight segments of the end-effector,
timed by the quintic (Eq. 35-41), joint rates from the generalized Jacobian (Eq. 49-55 in 3-D),
the base attitude integrated with them.

Each segment moves the end-effector position on the straight line p(s) = p_a + s (p_b - p_a)
and, when the orientation is held, its attitude by the slerp q(s) = exp(s u) q_a with
u = log(q_b q_a^*) (constant in the inertial frame); s = sigma(t) is the quintic's progress
(rsplan.timing.quintic.quintic over the segment's length, or its angle for a pure turn). The task rates
are v = sigma_dot (p_b - p_a) and omega = sigma_dot u. The joint rates are (rsplan.spatial.chain):

- orientation held: theta_dot = J_g^+ [v; omega] (J_g^-1 for a 6-joint arm);
- orientation ``None`` ("free"): theta_dot = J_p^+ v with J_p the position rows of J_g;
- ``redundancy = "min_base_rotation"`` (7 joints with a held orientation, or any arm with a
  free one): the minimum-norm rates corrected in the null space N = I - J^+ J so that the base
  turns as little as the null space allows, theta_dot = theta_dot_0 - N (J_b N)^+ J_b theta_dot_0
  (the reaction null space's least-squares form, damped: J theta_dot is unchanged, and
  |J_b theta_dot| is as small as range N allows without unbounded rates, :func:`_null_correct`);

and the base attitude follows dq/dt = 1/2 [0, J_b theta_dot] q (wxyz, inertial frame).
(theta, q) is integrated by DOP853 (rtol 1e-10); a smallest singular value of the used Jacobian
below :data:`SINGULAR_SIGMA` stops it with rsplan.planar.trajectory.SingularityError (a dynamic
singularity, the Appendix after Eq. 55). The threshold is 1e-3, not the planar core's 1e-6: at
1e-3 m/rad the joints already move a thousand times faster than the end-effector in the worst
direction, and the integrator's steps shrink so fast as sigma falls (rates grow as 1/sigma) that
reaching 1e-6 on a line out of reach took 40 s of integration on the 6-DOF arm, 5 s to 1e-3.

:class:`SpatialTrajectory` has the interface sim's controller reads (``segments`` with ``t0``
and ``profile``, ``duration_s``, ``theta``, ``evaluate``), so MuJoCo executes it as it executes
a planar plan (sim.physics.spatial).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from rsplan.core.ode import solve_ivp

from rsplan.core import rotation
from rsplan.core.errors import PlanningError
from rsplan.core.joint_limits import LIMIT_GAIN, limit_push
from rsplan.spatial import kernel
from rsplan.spatial.chain import SpatialChain, frames, spatial_jacobians, spatial_vm
from rsplan.timing.quintic import Profile, quintic
from rsplan.core.errors import SingularityError
from rsplan.timing.quintic import sample_times

SINGULAR_SIGMA = 1e-3  # smallest singular value of the used Jacobian, m/rad or rad/rad: below it, singular
RTOL, ATOL = 1e-10, 1e-12
MODES = ("pinv", "min_base_rotation")


@dataclass(frozen=True)
class SpatialSegment:
    """One straight segment from ``p_a`` to ``p_b`` (m), attitude ``q_a`` -> ``q_b`` (wxyz) or
    None when the orientation is free, timed by ``profile`` from ``t0``."""

    t0: float
    profile: Profile
    p_a: np.ndarray
    p_b: np.ndarray
    q_a: np.ndarray | None
    q_b: np.ndarray | None

    @property
    def axis(self) -> np.ndarray:
        """u = log(q_b q_a^*), rad (zero when the orientation is free)."""
        if self.q_a is None:
            return np.zeros(3)
        return rotation.log(rotation.mul(self.q_b, rotation.conj(self.q_a)))

    def pose(self, t):
        """(positions (k, 3), attitudes (k, 4) or None) at times ``t`` (k,)."""
        s = self.profile.progress(np.asarray(t, dtype=float) - self.t0)
        p = self.p_a + s[..., None] * (self.p_b - self.p_a)
        if self.q_a is None:
            return p, None
        return p, rotation.mul(rotation.exp(s[..., None] * self.axis), self.q_a)

    def rates(self, t):
        """(v (..., 3), omega (..., 3)) at times ``t``."""
        sd = self.profile.progress_rate(np.asarray(t, dtype=float) - self.t0)
        return sd[..., None] * (self.p_b - self.p_a), sd[..., None] * self.axis


def segments_through(points, quats, duration_s: float, interval_s: float) -> tuple[SpatialSegment, ...]:
    """Segments through ``points`` (m, 3) with attitudes ``quats`` (m, 4) (None: free), each of
    ``duration_s`` and timed by the quintic with a5 = 0 on the ``interval_s`` grid (Eq. 39)."""
    points = np.asarray(points, dtype=float)
    segs, t0 = [], 0.0
    for i in range(len(points) - 1):
        qa = None if quats is None else np.asarray(quats[i], dtype=float)
        qb = None if quats is None else np.asarray(quats[i + 1], dtype=float)
        d = float(np.linalg.norm(points[i + 1] - points[i]))
        if d == 0.0 and qa is not None:
            d = float(np.linalg.norm(rotation.log(rotation.mul(qb, rotation.conj(qa)))))
        if d == 0.0:
            raise PlanningError(f"segment {i + 1} has zero length and no turn")
        segs.append(SpatialSegment(t0, quintic(d, duration_s, interval_s), points[i], points[i + 1], qa, qb))
        t0 += duration_s
    return tuple(segs)


NULL_DAMPING = 0.05  # damping of the null-space step, relative to the largest singular value of J_b


def _null_correct(J, Jb, td0, yield_=0.0):
    """theta_dot_0 - (1 - yield_) N (J_b N)^+_mu J_b theta_dot_0, N = I - J^+ J, with the damped
    inverse A^T (A A^T + mu^2 I)^-1, mu = NULL_DAMPING sigma_max(J_b). The damping's scale is the
    base's coupling to the whole arm, not to its null space: where J_b N is small or loses rank (the
    base could be held still only by ever faster joints, as by a UR5e's wrist with the end-effector's
    attitude free) the step stays within about |J_b theta_dot_0| / (2 mu) instead of driving those
    joints at 5 rad/s for a base rotation 1 % smaller (measured, with mu relative to sigma_max(J_b N)).
    ``yield_`` (the joint-limit term's activation w) lets the base term give way."""
    N = np.eye(J.shape[1]) - np.linalg.pinv(J) @ J
    A = Jb @ N
    if float(np.linalg.norm(A, 2)) == 0.0:
        return td0
    mu2 = (NULL_DAMPING * float(np.linalg.norm(Jb, 2))) ** 2
    return td0 - (1.0 - yield_) * (N @ (A.T @ np.linalg.solve(A @ A.T + mu2 * np.eye(A.shape[0]), Jb @ td0)))


def _task_speed(chain: SpatialChain, v, omega, held: bool):
    """|xi_dot|_L: the task rate with the attitude rate scaled by the arm's reach L (m/s)."""
    reach = float(spatial_vm(chain).lengths[1:].sum())
    v = np.asarray(v, dtype=float)
    if not held:
        return np.linalg.norm(v, axis=-1), reach
    return np.sqrt(np.sum(v * v, axis=-1) + reach ** 2 * np.sum(np.asarray(omega) ** 2, axis=-1)), reach


def joint_rates(chain: SpatialChain, theta, quat, v, omega, *, held: bool, mode: str = "pinv",
                avoid_limits: bool = False):
    """(theta_dot (n,), base angular velocity (3,), sigma_min of the Jacobian used) at one state.
    ``avoid_limits``: a null space also pushes the joints away from their range ends
    (rsplan.core.joint_limits; the base-rotation term yields to it as a joint nears its end)."""
    if mode not in MODES:
        raise ValueError(f"unknown redundancy resolution {mode!r}; expected one of {', '.join(MODES)}")
    jac = spatial_jacobians(chain, theta, quat)
    J = jac.Jg if held else jac.Jg[:3]
    xd = np.concatenate([v, omega]) if held else np.asarray(v, dtype=float)
    sigma = float(np.linalg.svd(J, compute_uv=False)[-1])
    if J.shape[0] == J.shape[1]:
        td = np.linalg.solve(J, xd) if sigma > 0 else np.full(chain.n, np.nan)
    else:
        Jp = np.linalg.pinv(J)
        td = Jp @ xd
        w = 0.0
        if avoid_limits:
            g, w = limit_push(theta, chain.joint_ranges)
            w = float(w)
            if w > 0:
                speed, reach = _task_speed(chain, v, omega, held)
                td = td + (np.eye(chain.n) - Jp @ J) @ g * (LIMIT_GAIN / reach * float(speed))
        if mode == "min_base_rotation" and J.shape[0] < chain.n:  # a null space to spend
            td = _null_correct(J, jac.Jb, td, w)
    return td, jac.Jb @ td, sigma


def right_inverse(J):
    """(J^+ (k, n, m), N = I - J^+ J (k, n, n)) of the wide J (k, m, n), m < n, by the QR
    decomposition of J^T = Q R: J^+ = Q R^-T and N = I - Q Q^T, without squaring J's condition
    number (and three times faster here than the SVD of np.linalg.pinv). Where R is singular
    (J loses rank) the states are done by np.linalg.pinv instead."""
    Q, R = np.linalg.qr(np.swapaxes(J, -1, -2))
    diag = np.abs(np.diagonal(R, axis1=-2, axis2=-1))
    bad = ~(diag.min(axis=-1) > 1e-12 * np.maximum(diag.max(axis=-1), 1e-300))
    Rs = np.where(bad[..., None, None], np.eye(R.shape[-1]), R)  # any regular matrix where bad
    Jp = np.swapaxes(np.linalg.solve(Rs, np.swapaxes(Q, -1, -2)), -1, -2)  # Q R^-T = (R^-1 Q^T)^T
    N = np.eye(J.shape[-1]) - Q @ np.swapaxes(Q, -1, -2)
    if np.any(bad):
        Jp[bad] = np.linalg.pinv(J[bad])
        N[bad] = np.eye(J.shape[-1]) - Jp[bad] @ J[bad]
    return Jp, N


def joint_rates_batch(chain: SpatialChain, theta, quat, v, omega, *, held: bool, mode: str = "pinv",
                      avoid_limits: bool = False) -> np.ndarray:
    """(k, n) theta_dot at k states at once (:func:`joint_rates`' rule, batched over the states;
    the pseudo-inverse by QR, :func:`right_inverse`)."""
    jac = spatial_jacobians(chain, theta, quat)
    J = jac.Jg if held else jac.Jg[..., :3, :]
    xd = np.concatenate([v, omega], axis=-1) if held else np.asarray(v, dtype=float)
    if J.shape[-2] == J.shape[-1]:
        return np.linalg.solve(J, xd[..., None])[..., 0]
    Jp, N = right_inverse(J.reshape((-1,) + J.shape[-2:]))
    Jp, N = Jp.reshape(J.shape[:-2] + Jp.shape[-2:]), N.reshape(J.shape[:-2] + N.shape[-2:])
    td = (Jp @ xd[..., None])[..., 0]
    w = np.zeros(td.shape[:-1])
    if avoid_limits:
        g, w = limit_push(theta, chain.joint_ranges)
        if np.any(w > 0):
            speed, reach = _task_speed(chain, v, omega, held)
            td = td + (N @ g[..., None])[..., 0] * (LIMIT_GAIN / reach * speed)[..., None]
    if mode == "min_base_rotation" and J.shape[-2] < J.shape[-1]:  # a null space to spend
        A = jac.Jb @ N
        AAt = A @ np.swapaxes(A, -1, -2)
        smax = np.sqrt(np.maximum(np.linalg.eigvalsh(AAt)[..., -1], 0.0))  # sigma_max(A), from the 3x3 A A^T
        JbJbt = jac.Jb @ np.swapaxes(jac.Jb, -1, -2)
        sb2 = np.maximum(np.linalg.eigvalsh(JbJbt)[..., -1], 0.0)  # sigma_max(J_b)^2
        mu2 = np.where(smax > 0, NULL_DAMPING ** 2 * sb2, 1.0)  # (1.0: any, where the step is masked off)
        G = AAt + mu2[..., None, None] * np.eye(A.shape[-2])
        r = np.linalg.solve(G, (jac.Jb @ td[..., None]))
        step = (N @ (np.swapaxes(A, -1, -2) @ r))[..., 0]
        td = np.where((smax > 0)[..., None], td - (1.0 - w)[..., None] * step, td)
    return td


def segment_of(segments, t) -> np.ndarray:
    """(k,) the index of the segment each of the times ``t`` (k,) falls on (the last one past its end)."""
    starts = np.array([s.t0 for s in segments])
    return np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segments) - 1)


def rates_at(segments, t):
    """(v (k, 3), omega (k, 3)) of ``segments`` at times ``t`` (k,) (each time on its segment)."""
    which = segment_of(segments, t)
    v, w = np.empty((len(t), 3)), np.empty((len(t), 3))
    for i, seg in enumerate(segments):
        sel = which == i
        if np.any(sel):
            v[sel], w[sel] = seg.rates(np.clip(t[sel], seg.t0, seg.t0 + seg.profile.duration_s))
    return v, w


@dataclass(frozen=True)
class SpatialTrajectory:
    """The integrated path. ``t`` (k,) s on each segment's interval grid; ``theta`` (k, n) rad,
    ``theta_dot`` (k, n), ``quat`` (k, 4) the base attitude, ``ee_pos`` (k, 3) the planned
    end-effector position; ``solutions`` the dense output of each segment (theta, q)."""

    chain: SpatialChain
    segments: tuple
    held: bool
    mode: str
    avoid_limits: bool
    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    quat: np.ndarray
    ee_pos: np.ndarray
    solutions: tuple

    @property
    def duration_s(self) -> float:
        s = self.segments[-1]
        return float(s.t0 + s.profile.duration_s)

    @property
    def rotation_deg(self) -> np.ndarray:
        """(k,) the base's rotation angle from its start attitude along the path, deg."""
        return rotation_angle_deg(self.quat, self.quat[0])

    def state(self, t):
        """(theta (k, n), quat (k, 4)) at times ``t`` from the dense solutions."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        which = segment_of(self.segments, t)
        theta, quat = np.empty((len(t), self.chain.n)), np.empty((len(t), 4))
        for i, (seg, sol) in enumerate(zip(self.segments, self.solutions)):
            sel = which == i
            if np.any(sel):
                y = sol(np.clip(t[sel], seg.t0, seg.t0 + seg.profile.duration_s)).T
                theta[sel], quat[sel] = y[:, :-4], y[:, -4:] / np.linalg.norm(y[:, -4:], axis=1)[:, None]
        return theta, quat

    def evaluate(self, t):
        """(theta, theta_dot, base rotation angle rad) at times ``t``: the interface of
        rsplan.planar.trajectory.Trajectory.evaluate that sim's controller reads."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        theta, quat = self.state(t)
        v, w = rates_at(self.segments, t)
        td = joint_rates_batch(self.chain, theta, quat, v, w, held=self.held, mode=self.mode,
                               avoid_limits=self.avoid_limits)
        return theta, td, np.radians(rotation_angle_deg(quat, self.quat[0]))


def rotation_angle_deg(q, q_ref) -> np.ndarray:
    """The angle of the rotation from ``q_ref`` to ``q`` ((..., 4) wxyz), deg in [0, 180]."""
    return np.degrees(np.linalg.norm(rotation.log(rotation.mul(q, rotation.conj(q_ref))), axis=-1))


def rates_function(chain: SpatialChain, held: bool, mode: str, avoid_limits: bool):
    """rates(theta, quat, v, omega) -> (theta_dot, base angular velocity, sigma_min): the compiled
    kernel (rsplan.spatial.kernel) where numba is available, :func:`joint_rates` otherwise."""
    if mode not in MODES:
        raise ValueError(f"unknown redundancy resolution {mode!r}; expected one of {', '.join(MODES)}")
    if not kernel.available():
        return lambda theta, q, v, w: joint_rates(chain, theta, q, v, w, held=held, mode=mode, avoid_limits=avoid_limits)
    c = kernel.constants(chain)
    code = kernel.MODE_CODES[mode]

    def rates(theta, q, v, w):
        return kernel.rates(np.ascontiguousarray(theta, dtype=float), np.ascontiguousarray(q, dtype=float),
                            np.ascontiguousarray(v, dtype=float), np.ascontiguousarray(w, dtype=float), bool(held),
                            code, bool(avoid_limits), *c[:10], c[10], c[11], c[12], NULL_DAMPING)

    return rates


def integrate(chain: SpatialChain, segments, theta0, quat0, interval_s: float, *, mode: str = "pinv",
              avoid_limits: bool = False, rtol: float = RTOL, atol: float = ATOL) -> SpatialTrajectory:
    """Integrate (theta, base attitude) along ``segments`` from (``theta0``, ``quat0``), joint
    rates by :func:`joint_rates` with ``mode`` and ``avoid_limits``."""
    held = segments[0].q_a is not None
    n = chain.n
    y = np.concatenate([np.asarray(theta0, dtype=float), np.asarray(quat0, dtype=float)])
    rates = rates_function(chain, held, mode, avoid_limits)
    ts, ys, sols = [], [], []
    for idx, seg in enumerate(segments):
        te = seg.profile.duration_s

        def rhs(t, yy, seg=seg):
            q = yy[n:] / np.linalg.norm(yy[n:])
            v, w = seg.rates(t)
            td, w0, sigma = rates(yy[:n], q, v, w)
            if not sigma > SINGULAR_SIGMA:
                raise SingularityError(float(t), sigma)
            return np.concatenate([td, 0.5 * rotation.mul(np.concatenate([[0.0], w0]), q)])

        sol = solve_ivp(rhs, (seg.t0, seg.t0 + te), y, method="DOP853", rtol=rtol, atol=atol, dense_output=True)
        if not sol.success:
            raise PlanningError(f"integration of segment {idx + 1} failed: {sol.message}")
        tt = sample_times(seg.t0, te, interval_s, first=idx == 0)
        ts.append(tt)
        ys.append(sol.sol(tt).T)
        sols.append(sol.sol)
        y = sol.y[:, -1].copy()
        y[n:] /= np.linalg.norm(y[n:])
    t = np.concatenate(ts)
    Y = np.concatenate(ys)
    theta, quat = Y[:, :n], Y[:, n:] / np.linalg.norm(Y[:, n:], axis=1)[:, None]
    v, w = rates_at(segments, t)
    td = joint_rates_batch(chain, theta, quat, v, w, held=held, mode=mode, avoid_limits=avoid_limits)
    ee = frames(chain, theta, quat).ee_pos
    return SpatialTrajectory(chain=chain, segments=tuple(segments), held=held, mode=mode, avoid_limits=avoid_limits,
                             t=t, theta=theta,
                             theta_dot=td, quat=quat, ee_pos=ee, solutions=tuple(sols))
