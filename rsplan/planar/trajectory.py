"""The joint trajectory theta(t) and predicted base attitude Psi0(t) of a segmented path.

theta_dot = J_g^-1 xi_dot (Eq. 55) and Psi0_dot = J_bm theta_dot (Eq. 53), integrated from the
start state with DOP853 (rsplan.core.ode, SciPy's solve_ivp transcribed) at ``RTOL`` / ``ATOL`` (stated here, tested by convergence in
tests/unit/planar/test_trajectory.py). For n > 3 joints the kinematics' ``redundancy`` says how the joint
rates are resolved (rsplan.planar.redundancy): the Moore-Penrose pseudo-inverse (default), or with a
null-space term that cancels the base rotation ("min_base_rotation").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from rsplan.core.ode import solve_ivp

from rsplan.core.errors import JointLimitError, PlanningError, SingularityError
from rsplan.planar.kinematics import Kinematics, forward, wrap_angle
from rsplan.planar.edge_kernel import SQUARE
from rsplan.planar.redundancy import joint_rates, square_rates_one
from rsplan.timing.quintic import Profile, quintic, sample_times

RTOL = 1e-10
ATOL = 1e-12
SINGULAR_SIGMA = 1e-6  # smallest singular value of J_g below which integration stops


@dataclass(frozen=True)
class Segment:
    """A straight segment of the path with its timing (Eq. 35-38)."""

    start: np.ndarray  # (3,) pose
    end: np.ndarray  # (3,) pose
    profile: Profile
    t0: float  # absolute start time, s

    @property
    def d_linear(self) -> float:
        return float(np.hypot(*(self.end[:2] - self.start[:2])))

    @property
    def d_angular(self) -> float:
        return float(abs(self.end[2] - self.start[2]))

    def pose(self, t) -> np.ndarray:
        s = self.profile.progress(np.asarray(t) - self.t0)
        return self.start + s[..., None] * (self.end - self.start)

    def pose_rate(self, t) -> np.ndarray:
        sd = self.profile.progress_rate(np.asarray(t) - self.t0)
        return sd[..., None] * (self.end - self.start)

    def pose_rate_one(self, t: float) -> list[float]:
        """:meth:`pose_rate` at one time, in Python floats (the same operations)."""
        sd = self.profile.progress_rate_one(float(t) - float(self.t0))
        return [sd * (float(e) - float(s)) for e, s in zip(self.end, self.start)]


def segment_distance(a, b) -> float:
    """What a segment's profile covers: d_linear, or d_angular for a pure turn (Eq. 38)."""
    d_lin = float(np.hypot(*(np.asarray(b)[:2] - np.asarray(a)[:2])))
    return d_lin if d_lin > 0 else float(abs(b[2] - a[2]))


def timed_segments(waypoints, duration_s: float, interval_s: float, a5=0.0) -> list[Segment]:
    """The straight segments between consecutive ``waypoints`` (k, 3), back to back, each timed
    by the quintic of Eq. 37-40 over ``duration_s``; ``a5`` is one value or one per segment."""
    waypoints = np.asarray(waypoints, dtype=float)
    a5s = np.broadcast_to(np.asarray(a5, dtype=float), (len(waypoints) - 1,))
    segs, t0 = [], 0.0
    for a, b, a5_ in zip(waypoints[:-1], waypoints[1:], a5s):
        prof = quintic(segment_distance(a, b), duration_s, interval_s, float(a5_))
        segs.append(Segment(start=a, end=b, profile=prof, t0=t0))
        t0 += duration_s
    return segs


def _rates(kin: Kinematics, theta, psi0, xi_dot, *, with_sigma: bool = True):
    """Joint rates for xi_dot at (theta, psi0), batched, resolved as the kinematics says
    (rsplan.planar.redundancy.joint_rates); also Psi0_dot and sigma_min of J_g (None without it)."""
    return joint_rates(kin, theta, psi0, xi_dot, with_sigma=with_sigma)


@dataclass(frozen=True)
class Trajectory:
    """Integrated joint trajectory over all segments.

    Attributes:
      segments: the timed segments, back to back.
      t: (k,) sample times, s (interval_s apart within each segment).
      theta: (k, n) joint angles, rad; theta_dot: (k, n) rad/s.
      psi0: (k,) predicted base attitude, rad.
      sigma_min: (k,) smallest singular value of J_g at each sample.
      solutions: one dense-output solution per segment (callable on time).
    """

    segments: tuple[Segment, ...]
    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    psi0: np.ndarray
    sigma_min: np.ndarray
    solutions: tuple
    kin: Kinematics

    @property
    def duration_s(self) -> float:
        last = self.segments[-1]
        return last.t0 + last.profile.duration_s

    def inside(self, bounds) -> bool:
        """The predicted base attitude stays inside ``bounds`` (lo, hi) rad at every sample."""
        return bool(self.psi0.min() >= bounds[0] - 1e-12 and self.psi0.max() <= bounds[1] + 1e-12)

    def keeps_margin(self, sigma_min: float) -> bool:
        """sigma_min(J_g) >= ``sigma_min`` at every sample (always, when it is 0: off)."""
        return sigma_min <= 0 or bool(self.sigma_min.min() >= sigma_min)

    def desired_pose(self, t) -> np.ndarray:
        """Planned end-effector pose at times t (..., 3)."""
        t = np.asarray(t, dtype=float)
        out = np.empty(t.shape + (3,))
        for i, seg in enumerate(self.segments):
            lo = seg.t0
            hi = seg.t0 + seg.profile.duration_s
            sel = (t >= lo) & ((t < hi) | (i == len(self.segments) - 1))
            out[sel] = seg.pose(t[sel])
        return out

    def evaluate(self, t):
        """(theta, theta_dot, psi0) at arbitrary times t (k,), from the dense solutions."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        theta = np.empty((len(t), self.kin.n))
        psi0 = np.empty(len(t))
        seg_of = np.clip(np.searchsorted([s.t0 for s in self.segments], t, side="right") - 1,
                         0, len(self.segments) - 1)
        xi_dot = np.empty((len(t), 3))
        for i, (seg, sol) in enumerate(zip(self.segments, self.solutions)):
            sel = seg_of == i
            if not np.any(sel):
                continue
            tt = np.clip(t[sel], seg.t0, seg.t0 + seg.profile.duration_s)
            y = sol(tt).T
            theta[sel] = y[:, :-1]
            psi0[sel] = y[:, -1]
            xi_dot[sel] = seg.pose_rate(tt)
        theta_dot, _, _ = _rates(self.kin, theta, psi0, xi_dot, with_sigma=False)
        return theta, theta_dot, psi0


def integrate(kin: Kinematics, segments, theta0, psi0_start: float, interval_s: float,
              *, rtol: float = RTOL, atol: float = ATOL) -> Trajectory:
    """Integrate theta and Psi0 along ``segments`` from (theta0, psi0_start).

    With joint limits (``kin.chain.joint_ranges``) an event stops the integration where a joint
    reaches the end of its range, and :class:`JointLimitError` says which joint, which end and
    when; the joint angles are the continuous ones from theta0 (no 2 pi shift).
    """
    y = np.concatenate([np.asarray(theta0, dtype=float), [float(psi0_start)]])
    ts, ths, psis, sols = [], [], [], []
    n = kin.n
    events = limit_events(kin)
    square = kin.kind.edge_kernel == SQUARE
    for idx, seg in enumerate(segments):
        te = seg.profile.duration_s

        def rhs(t, yy, seg=seg):
            if square:  # Eq. 55 in Python floats; sigma_min exactly only where its bound falls low
                td, pd, low = square_rates_one(kin, yy[:n], float(yy[n]), seg.pose_rate_one(t))
                if low >= SINGULAR_SIGMA:
                    return np.array(td + [pd])
            xi_dot = seg.pose_rate(t)
            td, pd, sigma = _rates(kin, yy[:n], yy[n], xi_dot)
            if sigma < SINGULAR_SIGMA:
                raise SingularityError(float(t), float(sigma))
            return np.concatenate([td, [pd]])

        sol = solve_ivp(rhs, (seg.t0, seg.t0 + te), y, method="DOP853", rtol=rtol, atol=atol,
                        dense_output=True, events=[e for e, _ in events] or None)
        if sol.status == 1:  # a joint reached the end of its range
            k = next(i for i, te_ in enumerate(sol.t_events) if len(te_))
            j, side, bound = events[k][1]
            raise JointLimitError(float(sol.t_events[k][0]), j, kin.chain.joint_names[j], bound, side)
        if not sol.success:
            raise PlanningError(f"integration of segment {idx + 1} failed: {sol.message}")
        tt = sample_times(seg.t0, te, interval_s, first=idx == 0)
        yy = sol.sol(tt).T
        ts.append(tt)
        ths.append(yy[:, :n])
        psis.append(yy[:, n])
        sols.append(sol.sol)
        y = sol.y[:, -1]
    t = np.concatenate(ts)
    theta = np.concatenate(ths)
    psi0 = np.concatenate(psis)
    xi_dot = np.empty((len(t), 3))
    for i, seg in enumerate(segments):
        sel = (t >= seg.t0 - 1e-12) & (t <= seg.t0 + seg.profile.duration_s + 1e-12)
        xi_dot[sel] = seg.pose_rate(t[sel])
    theta_dot, _, sigma = _rates(kin, theta, psi0, xi_dot)
    return Trajectory(segments=tuple(segments), t=t, theta=theta, theta_dot=theta_dot, psi0=psi0,
                      sigma_min=sigma, solutions=tuple(sols), kin=kin)


def limit_events(kin: Kinematics):
    """solve_ivp events, one per finite end of a joint range: (event, (joint, side, bound))."""
    ranges = kin.chain.joint_ranges
    out = []
    if ranges is None:
        return out
    for j, (lo, hi) in enumerate(np.asarray(ranges, dtype=float)):
        for side, bound, sign in (("lower", lo, 1.0), ("upper", hi, -1.0)):
            if not np.isfinite(bound):
                continue

            def ev(t, y, j=j, bound=bound, sign=sign):
                return sign * (y[j] - bound)

            ev.terminal = True
            ev.direction = -1.0
            out.append((ev, (j, side, float(bound))))
    return out


def path_parameter(traj, t) -> np.ndarray:
    """(k,) s = segment index + the fraction of that segment covered, at times ``t`` (k,), by the
    trajectory's own profiles: where along the path a sample is, whatever the timing law."""
    t = np.asarray(t, dtype=float)
    s = np.empty_like(t)
    segs = traj.segments
    for i, sg in enumerate(segs):
        end = sg.t0 + sg.profile.duration_s
        sel = (t >= sg.t0) & ((t < end) | (i == len(segs) - 1))
        s[sel] = i + sg.profile.progress(t[sel] - sg.t0)
    return s


def final_pose_error(traj: Trajectory) -> tuple[float, float]:
    """(position error m, attitude error rad) of the integrated end pose against the path end."""
    end = traj.segments[-1].end
    pose = forward(traj.kin, traj.theta[-1], traj.psi0[-1], wrap=False)
    dpsi = wrap_angle(pose[2] - end[2])
    return float(np.hypot(*(pose[:2] - end[:2]))), float(abs(dpsi))


def timed_trajectory(kin: Kinematics, waypoints, timing, theta0, psi0_start: float) -> Trajectory:
    """The path through ``waypoints`` timed by the quintic of Eq. 37-40 per segment (a task's
    [timing]) and integrated from (theta0, psi0_start) (Eq. 53-55). rsplan.planar.timing_law chooses
    between this and the ``limits`` law."""
    segs = timed_segments(waypoints, timing.segment_duration_s, timing.interval_s, timing.a5)
    return integrate(kin, segs, theta0, psi0_start, timing.interval_s)
