"""Holding the base of a spatial chain: joint paths whose base rotation stays inside its ball
(and the roll, pitch, yaw bounds) at every instant, ending at the goal pose.

The spatial counterpart of rsplan.hold.paths, by optimal control in direct form:

- the joint path is theta(sigma) = theta_s + (theta_g - theta_s) sigma + sum_k b_k sin(k pi sigma)
  (rsplan.hold.paths.joint_path), sigma in [0, 1], ending exactly at theta_g, an inverse-kinematics
  solution of the goal pose at the final base attitude R_f (rsplan.spatial.ik);
- the base attitude along it follows dR/dsigma = R [A(theta) theta']x with the body-frame
  connection A(theta) = J_b(theta, I) (the rotational rows of Eq. 53 at zero momentum,
  rsplan.spatial.chain.spatial_jacobians; J_b(theta, R) = R A(theta)). Time does not enter: the
  system is driftless, so the attitude reached is the same for any timing of the same path. It is
  propagated on :data:`PANELS` panels by the fourth-order Magnus step with two Gauss points,
  R_{i+1} = R_i exp(h/2 (w_1 + w_2) + sqrt(3)/12 h^2 w_1 x w_2), w_g = A(theta_g) theta'_g;
- minimise the path energy int |theta'|^2 d sigma (= |theta_g - theta_s|^2 + sum_k (k pi)^2 |b_k|^2 / 2)
  subject to the final attitude log(R_N R_f^T) = 0, the rotation from the start
  |log(R_m R_0^T)| <= BAND_SHARE x the limit at every panel end (and the roll, pitch, yaw bounds
  there, BAND_SHARE of each half-width about its middle), and the joint ranges (linear in b,
  a soft minimum over :data:`RANGE_POINTS` positions, two rows a limited joint, see :class:`_Ranges`):
  and, when the task's geom pairs are given, the collision margin (rsplan.hold.clearance: the
  clearance in the base's frame, a function of theta alone, at the ends of 64 segments with the
  motion bound between them): SciPy's SLSQP with exact gradients (forward differences for the
  clearance). dA/dtheta is the complex-step
  derivative, exact to rounding (rsplan.hold.spatial_brackets.connection); the variation of the product
  of exponentials is delta phi_m = sum_{i <= m} R_i J_r(Omega_i) delta Omega_i (inertial frame, J_r
  the right Jacobian of SO(3)); d |rho|^2 = 2 rho . delta phi for rho = log(R R_0^T).

The path found is then checked on its own (:func:`check_path`): the attitude integrated anew by
DOP853 (rtol 1e-12) along the exact theta(sigma), its dense solution sampled at
:data:`CHECK_SAMPLES` points for the ball, the bounds, the joint ranges and the singular-value
margin of the Jacobian the task uses. The end-effector is free to leave straight lines.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from rsplan.core.interrupts import heavy_import
from rsplan.core.ode import solve_ivp

from rsplan.core import rotation
from rsplan.hold.clearance import Rows
from rsplan.hold.paths import LIMIT_MARGIN, joint_path
from rsplan.hold.spatial_brackets import connection
from rsplan.spatial.chain import SpatialChain, frames, quat_to_mat, skew, spatial_jacobians

HARMONICS = 6  # sine terms per joint
PANELS = 64  # Magnus steps of the attitude; the ball is imposed at their ends
BAND_SHARE = 0.9  # of the limit the optimiser may use (the rest for what happens between panel ends)
SEEDS = 2  # starts per goal configuration: the straight joint path, then a fixed-seed perturbation
SEED_SCALE = 0.2  # rad
MAX_ITER = 250  # SLSQP iterations of one attempt
ITERATION_BUDGET = 600  # of one hold search, its attempts together: the planning time's budget (about 50 s
# for a 7-joint arm here)
RANGE_POINTS = 256  # path positions of the joint ranges' soft minimum (at 32 linear rows, the sine terms of an
# iiwa's path took joint 4 past its range between two of them; 128 linear rows a joint made SLSQP's
# subproblem 4x slower than everything else)
RANGE_SHARPNESS = 400.0  # 1/rad: the soft minimum is below the true one by at most log(RANGE_POINTS) / this (0.8 deg)
FEASIBLE_TURN = 1e-9  # rad: the optimiser's final attitude against the one asked for
FEASIBLE_SHARE = 1e-3  # of the limit: how far a solution may pass the ball at a panel end
FEASIBLE_CLEARANCE_M = 1e-6  # how far a solution's segment bound may fall below the collision margin
CHECK_SAMPLES = 2001  # the final checks along the path
CHECK_RTOL, CHECK_ATOL = 1e-12, 1e-14
RPY_STEP = 1e-6  # rad: central differences of roll, pitch, yaw under a small inertial rotation
AXES = ("roll", "pitch", "yaw")


# --- rotations (matrices; the quaternion algebra is rsplan.core.rotation's) -------------------------

def _so3(v, a_of, b_of, small_at: float, sign: float = 1.0) -> np.ndarray:
    """(..., 3, 3) I + sign a(t) [v]x + b(t) [v]x^2, t = |v|, the coefficient functions ``a_of`` and
    ``b_of`` of (t, exact), each given its series where t < ``small_at`` (exact = False there)."""
    v = np.asarray(v, float)
    t = np.linalg.norm(v, axis=-1)[..., None, None]
    K = skew(v)
    small = t < small_at
    ts = np.where(small, 1.0, t)  # any value where the series is taken
    a = np.where(small, a_of(t, False), a_of(ts, True))
    b = np.where(small, b_of(t, False), b_of(ts, True))
    return np.eye(3) + sign * a * K + b * (K @ K)


def _exp(v) -> np.ndarray:
    """(..., 3, 3) exp([v]x) by Rodrigues, exact near zero."""
    return _so3(v, lambda t, x: np.sin(t) / t if x else 1.0 - t ** 2 / 6,
                lambda t, x: (1 - np.cos(t)) / t ** 2 if x else 0.5 - t ** 2 / 24, 1e-8)


def right_jacobian(v) -> np.ndarray:
    """(..., 3, 3) J_r(v): exp(v + dv) = exp(v) exp(J_r(v) dv) to first order."""
    return _so3(v, lambda t, x: (1 - np.cos(t)) / t ** 2 if x else 0.5 - t ** 2 / 24,
                lambda t, x: (t - np.sin(t)) / t ** 3 if x else 1.0 / 6 - t ** 2 / 120, 1e-6, sign=-1.0)


def left_jacobian_inv(v) -> np.ndarray:
    """(..., 3, 3) J_l(v)^-1: log(exp(dphi) exp(v)) = v + J_l^-1 dphi to first order."""
    return _so3(v, lambda t, x: 0.5, lambda t, x: 1 / t ** 2 - (1 + np.cos(t)) / (2 * t * np.sin(t)) if x
                else 1.0 / 12 + t ** 2 / 720, 1e-6, sign=-1.0)


def _log(R) -> np.ndarray:
    """(..., 3) the rotation vectors of rotation matrices (..., 3, 3)."""
    return rotation.log(_quat(R))


def _quat(R) -> np.ndarray:
    Rotation = heavy_import("scipy.spatial.transform").Rotation

    R = np.asarray(R, float)
    return rotation.from_xyzw(Rotation.from_matrix(R.reshape(-1, 3, 3)).as_quat()).reshape(R.shape[:-2] + (4,))


# --- the connection and the attitude along a path ---------------------------------------------------

@dataclass(frozen=True)
class Rule:
    """Two Gauss points per panel: ``sigma`` (P, 2), the panel width ``h``, and the sine tables
    S, C (P, 2, K): sin(k pi sigma) and its derivative in sigma."""

    sigma: np.ndarray
    h: float
    S: np.ndarray
    C: np.ndarray

    @property
    def panels(self) -> int:
        return len(self.sigma)


def rule(harmonics: int = HARMONICS, panels: int = PANELS) -> Rule:
    h = 1.0 / panels
    c = (np.arange(panels) + 0.5) * h
    sig = np.stack([c - h * math.sqrt(3) / 6, c + h * math.sqrt(3) / 6], axis=1)
    k = np.arange(1, harmonics + 1) * np.pi
    return Rule(sigma=sig, h=h, S=np.sin(sig[..., None] * k), C=k * np.cos(sig[..., None] * k))


@dataclass(frozen=True)
class Attitudes:
    """The attitude at the panel ends of one path: R (P + 1, 3, 3) from R_0, and with gradients
    dphi (P + 1, 3, K n): the inertial rotation of each R per unit change of the coefficients b."""

    R: np.ndarray
    dphi: np.ndarray | None = None


def attitudes(chain: SpatialChain, theta_s, theta_g, b, R0, r: Rule, gradient: bool = True) -> Attitudes:
    """The attitude at the panel ends along theta(sigma) with coefficients b (K, n) from R0 (3, 3)
    (the module docstring's Magnus step) and, with ``gradient``, its exact derivative in b."""
    b = np.asarray(b, float)
    K, n = b.shape
    P = r.panels
    sig = r.sigma.reshape(-1)
    th, td, _ = joint_path(theta_s, theta_g, b, sig)
    if gradient:
        A, dA = connection(chain, th)
    else:
        A, dA = spatial_jacobians(chain, th, np.array([1.0, 0, 0, 0])).Jb, None
    w = np.einsum("kai,ki->ka", A, td).reshape(P, 2, 3)
    c = math.sqrt(3) / 12 * r.h ** 2
    Om = r.h / 2 * (w[:, 0] + w[:, 1]) + c * np.cross(w[:, 0], w[:, 1])
    E = _exp(Om)
    R = np.empty((P + 1, 3, 3))
    R[0] = R0
    for i in range(P):
        R[i + 1] = R[i] @ E[i]
    if not gradient:
        return Attitudes(R)
    # d w_g / d b[k, j] = A[:, j] C[g, k] + (dA[:, :, j] . theta'_g) S[g, k]
    G = np.einsum("kaij,ki->kaj", dA, td)  # (P*2, 3, n)
    S, C = r.S.reshape(P * 2, K), r.C.reshape(P * 2, K)
    dw = (A[:, :, None, :] * C[:, None, :, None] + G[:, :, None, :] * S[:, None, :, None]).reshape(P, 2, 3, K * n)
    dOm = r.h / 2 * (dw[:, 0] + dw[:, 1]) + c * (np.cross(dw[:, 0], w[:, 1][:, :, None], axis=1)
                                                 + np.cross(w[:, 0][:, :, None], dw[:, 1], axis=1))
    inc = np.einsum("pab,pbc,pcm->pam", R[1:], right_jacobian(Om), dOm)
    dphi = np.concatenate([np.zeros((1, 3, K * n)), np.cumsum(inc, axis=0)])
    return Attitudes(R, dphi)


# --- the optimisation ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Band:
    """What the base may do: rotate at most ``limit`` (rad) from R0, its roll, pitch and yaw inside
    ``axes`` {name: (lo, hi) rad} (absolute), and end at R_f."""

    R0: np.ndarray
    Rf: np.ndarray
    limit: float
    axes: dict


def _rpy(R) -> np.ndarray:
    return np.radians(rotation.rpy_deg(_quat(R)))


def _rpy_gradient(R) -> np.ndarray:
    """(m, 3, 3) d (roll, pitch, yaw) / d phi for an inertial rotation phi of each R (m, 3, 3),
    central differences of RPY_STEP (the angles are smooth away from pitch +-90 deg)."""
    out = np.empty(R.shape[:-2] + (3, 3))
    for a in range(3):
        e = np.zeros(3)
        e[a] = RPY_STEP
        d = _rpy(_exp(e) @ R) - _rpy(_exp(-e) @ R)
        out[..., :, a] = (d + np.pi) % (2 * np.pi) - np.pi
    return out / (2 * RPY_STEP)


class _Problem:
    """SLSQP's functions for one (start, goal configuration, band), evaluated once per b."""

    def __init__(self, chain, theta_s, theta_g, band: Band, ranges, harmonics: int, clearance=None):
        self.chain, self.theta_s, self.theta_g, self.band = chain, np.asarray(theta_s, float), np.asarray(theta_g, float), band
        self.K, self.n = harmonics, chain.n
        self.r = rule(harmonics)
        self.key, self.val = None, None
        self.ranges = None if ranges is None else _Ranges(self.theta_s, self.theta_g, ranges, harmonics)
        self.clearance = None if clearance is None else Rows(clearance, self.theta_s, self.theta_g, harmonics)

    def at(self, b, grad: bool):
        """The attitudes at b; their gradient only when ``grad`` (SLSQP's line search asks for
        values alone, and the gradient costs the complex-step evaluations, n + 1 times more)."""
        key = b.tobytes()
        if key != self.key or (grad and self.val.dphi is None):
            self.key = key
            self.val = attitudes(self.chain, self.theta_s, self.theta_g, b.reshape(self.K, self.n), self.band.R0,
                                 self.r, gradient=grad)
        return self.val

    def final(self, b, grad: bool = True):
        """The final attitude's error, rad, and its gradient (None without ``grad``)."""
        att = self.at(b, grad)
        e = _log(att.R[-1] @ self.band.Rf.T)
        return e, (left_jacobian_inv(e) @ att.dphi[-1]) if grad else None

    def final_scaled(self, b, grad: bool = True):
        """:meth:`final` over the limit: the same order as the ball's rows (SLSQP weighs them alike)."""
        e, g = self.final(b, grad)
        return e / self.band.limit, None if g is None else g / self.band.limit

    def ball(self, b, grad: bool = True):
        att = self.at(b, grad)
        rho = _log(att.R[1:-1] @ self.band.R0.T)  # the final end is the equality's
        lim2 = (BAND_SHARE * self.band.limit) ** 2
        val = (lim2 - np.sum(rho * rho, axis=-1)) / lim2
        return val, (-2 * np.einsum("pa,pam->pm", rho, att.dphi[1:-1]) / lim2) if grad else None

    def axes(self, b, grad: bool = True):
        att = self.at(b, grad)
        R = att.R[1:]
        rpy = _rpy(R)
        D = _rpy_gradient(R) if grad else None
        vals, grads = [], []
        for i, name in enumerate(AXES):
            if name not in self.band.axes:
                continue
            lo, hi = self.band.axes[name]
            mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * BAND_SHARE
            x = (rpy[:, i] - mid + np.pi) % (2 * np.pi) - np.pi
            vals += [(half - x) / half, (half + x) / half]
            if grad:
                g = np.einsum("pa,pam->pm", D[:, i], att.dphi[1:])
                grads += [-g / half, g / half]
        return np.concatenate(vals), np.concatenate(grads) if grad else None

    def constraints(self) -> list:
        cons = [{"type": "eq", "fun": lambda b: self.final_scaled(b, False)[0], "jac": lambda b: self.final_scaled(b)[1]},
                {"type": "ineq", "fun": lambda b: self.ball(b, False)[0], "jac": lambda b: self.ball(b)[1]}]
        if self.band.axes:
            cons.append({"type": "ineq", "fun": lambda b: self.axes(b, False)[0], "jac": lambda b: self.axes(b)[1]})
        if self.ranges is not None and self.ranges.rows:
            cons.append({"type": "ineq", "fun": lambda b: self.ranges(b)[0], "jac": lambda b: self.ranges(b)[1]})
        if self.clearance is not None:  # last: rsplan.hold.clearance.Rows, m
            cons.append(self.clearance.constraint())
        return cons


class _Ranges:
    """The joint ranges as two rows a limited joint end: the soft minimum over RANGE_POINTS path
    positions of theta_j(sigma) - (lo_j + margin) (and of (hi_j - margin) - theta_j), which lies
    below the true minimum (so a row >= 0 keeps every position inside), with its exact gradient.
    theta is linear in b, so each row is smooth and convex in b."""

    def __init__(self, theta_s, theta_g, ranges, harmonics: int):
        sig = (np.arange(RANGE_POINTS) + 0.5) / RANGE_POINTS
        self.S = np.sin(np.outer(sig, np.arange(1, harmonics + 1) * np.pi))  # (m, K)
        self.base = theta_s + np.outer(sig, np.asarray(theta_g) - theta_s)  # (m, n)
        r = np.asarray(ranges, float)
        self.rows = [(j, side, (r[j, 0] + LIMIT_MARGIN) if side > 0 else (r[j, 1] - LIMIT_MARGIN))
                     for j in range(len(r)) for side, end in ((1.0, r[j, 0]), (-1.0, r[j, 1])) if np.isfinite(end)]
        self.K, self.n = harmonics, len(r)

    def __call__(self, b):
        B = b.reshape(self.K, self.n)
        theta = self.base + self.S @ B  # (m, n)
        vals, grads = [], []
        for j, side, bound in self.rows:
            d = side * (theta[:, j] - bound)  # >= 0 inside
            z = -RANGE_SHARPNESS * d
            top = z.max()
            w = np.exp(z - top)
            vals.append(-(top + np.log(w.sum())) / RANGE_SHARPNESS)
            g = np.zeros((self.K, self.n))
            g[:, j] = side * (w / w.sum()) @ self.S
            grads.append(g.reshape(-1))
        return np.array(vals), np.array(grads)


@dataclass(frozen=True)
class Attempt:
    """One optimisation: which goal configuration, which start, and how it ended (in words);
    ``blocked``: (the pair whose collision margin it ended below, or None; whether that alone
    stopped it), rsplan.hold.clearance.blocked_by."""

    goal: int
    seed: int
    converged: bool
    energy: float
    iterations: int
    message: str
    blocked: tuple = (None, False)


def optimise(chain: SpatialChain, theta_s, theta_g, band: Band, ranges, seed: int,
             harmonics: int = HARMONICS, max_iter: int = MAX_ITER, clearance=None) -> tuple[np.ndarray, object, bool]:
    """One SLSQP run from the straight joint path (seed 0) or a fixed-seed perturbation of it:
    (b (K, n), scipy's result, whether b meets every constraint). ``clearance``
    (rsplan.hold.clearance.HoldClearance): the collision margin as a constraint too; the result
    then carries ``clearance`` = (the least segment bound less the margin, m, its pair, whether
    every other constraint is met), as rsplan.hold.paths.optimise."""
    n = chain.n
    prob = _Problem(chain, theta_s, theta_g, band, ranges, harmonics, clearance)
    weights = np.repeat((np.arange(1, harmonics + 1) * np.pi) ** 2, n)
    b0 = np.zeros(harmonics * n) if seed == 0 else \
        SEED_SCALE * np.random.default_rng(seed).standard_normal(harmonics * n) / np.repeat(np.arange(1, harmonics + 1), n)
    cons = prob.constraints()
    minimize = heavy_import("scipy.optimize").minimize
    res = minimize(lambda b: 0.5 * float(weights @ (b * b)), b0, jac=lambda b: weights * b, method="SLSQP",
                   constraints=cons, options={"maxiter": int(max_iter), "ftol": 1e-12})
    eq = float(np.abs(prob.final(res.x, False)[0]).max())
    ineq = max(float(max(0.0, -np.min(c["fun"](res.x)))) for c in cons[1:len(cons) - (clearance is not None)])
    others = eq <= FEASIBLE_TURN and ineq <= FEASIBLE_SHARE
    if clearance is None:
        return res.x.reshape(harmonics, n), res, others
    low, pair = prob.clearance.binding(res.x)
    res["clearance"] = (low, pair, others)
    return res.x.reshape(harmonics, n), res, others and low >= -FEASIBLE_CLEARANCE_M


# --- the independent check --------------------------------------------------------------------------

def quat_along(chain: SpatialChain, theta_s, theta_g, b, q0):
    """The base attitude q(sigma) (wxyz) along the path integrated anew: DOP853 on
    dq/dsigma = 1/2 q [0, A(theta) theta'] with the exact theta(sigma), rtol CHECK_RTOL; a callable
    on sigma returning (k, 4), unit quaternions."""
    I = np.array([1.0, 0.0, 0.0, 0.0])

    def rhs(s, q):
        th, td, _ = joint_path(theta_s, theta_g, b, np.array([s]))
        w = spatial_jacobians(chain, th[0], I).Jb @ td[0]
        return 0.5 * rotation.mul(q, np.concatenate([[0.0], w]))

    sol = solve_ivp(rhs, (0.0, 1.0), np.asarray(q0, float), method="DOP853", rtol=CHECK_RTOL, atol=CHECK_ATOL,
                    dense_output=True)

    def at(sig):
        y = sol.sol(np.clip(np.atleast_1d(np.asarray(sig, float)), 0.0, 1.0)).T
        return y / np.linalg.norm(y, axis=1)[:, None]

    return at


@dataclass(frozen=True)
class SpatialHoldPath:
    """A joint path from the start to a goal configuration with the base inside its ball.

    Attributes:
      theta_s, theta_g: (n,) the ends, rad; b: (K, n) the sine coefficients; goal: which goal configuration.
      quat: the dense solution of q(sigma) (callable, (k, 4) wxyz); q0, q_end: the attitude at the ends.
      energy: int |theta'|^2 d sigma, rad^2; joint_length: int |theta'| d sigma, rad.
      peak: the largest rotation from q0 on the check grid, rad; final_turn: of q_end from the
        attitude asked for, rad; sigma_min: smallest singular value of the task's Jacobian there;
      ee_length_m: the end-effector's path length, m; ee_final_error_m: of its end from the goal, m.
      rpy_range: ((3,), (3,)) min and max roll, pitch, yaw on the check grid, rad; theta_range: ((n,), (n,)).
    """

    theta_s: np.ndarray
    theta_g: np.ndarray
    b: np.ndarray
    goal: int
    quat: object
    q0: np.ndarray
    q_end: np.ndarray
    energy: float
    joint_length: float
    peak: float
    final_turn: float
    sigma_min: float
    ee_length_m: float
    ee_final_error_m: float
    rpy_range: tuple
    theta_range: tuple

    def at(self, sigma):
        """(theta, theta', theta'', q) at path positions ``sigma`` (k,)."""
        sigma = np.clip(np.atleast_1d(np.asarray(sigma, float)), 0.0, 1.0)
        th, td, tdd = joint_path(self.theta_s, self.theta_g, self.b, sigma)
        return th, td, tdd, self.quat(sigma)


def check_path(chain: SpatialChain, theta_s, theta_g, b, goal: int, q0, q_final, held: bool,
               goal_position) -> SpatialHoldPath:
    """The path's figures on a dense grid (:data:`CHECK_SAMPLES`), the attitude integrated anew."""
    sol = quat_along(chain, theta_s, theta_g, b, q0)
    sigma = np.linspace(0.0, 1.0, CHECK_SAMPLES)
    th, td, _ = joint_path(theta_s, theta_g, b, sigma)
    q = sol(sigma)
    jac = spatial_jacobians(chain, th, q)
    J = jac.Jg if held else jac.Jg[:, :3]
    ee = frames(chain, th, q).ee_pos
    speed = np.linalg.norm(td, axis=-1)
    rot = np.linalg.norm(rotation.log(rotation.mul(q, rotation.conj(q0))), axis=-1)
    rpy = np.radians(rotation.rpy_deg(q))
    return SpatialHoldPath(theta_s=np.asarray(theta_s, float), theta_g=np.asarray(theta_g, float), b=b, goal=goal,
                           quat=sol, q0=np.asarray(q0, float), q_end=q[-1], energy=float(np.trapezoid(speed ** 2, sigma)),
                           joint_length=float(np.trapezoid(speed, sigma)), peak=float(rot.max()),
                           final_turn=float(np.linalg.norm(rotation.log(rotation.mul(q[-1], rotation.conj(q_final))))),
                           sigma_min=float(np.linalg.svd(J, compute_uv=False)[:, -1].min()),
                           ee_length_m=float(np.linalg.norm(np.diff(ee, axis=0), axis=1).sum()),
                           ee_final_error_m=float(np.linalg.norm(ee[-1] - np.asarray(goal_position, float))),
                           rpy_range=(rpy.min(axis=0), rpy.max(axis=0)), theta_range=(th.min(axis=0), th.max(axis=0)))


def band_of(q0, q_final, limit: float, axes: dict) -> Band:
    """The Band of a start attitude, a final one (wxyz), the rotation limit and the axis bounds (rad)."""
    return Band(R0=quat_to_mat(np.asarray(q0, float)), Rf=quat_to_mat(np.asarray(q_final, float)), limit=float(limit),
                axes=dict(axes))


__all__ = ["Attempt", "Band", "SpatialHoldPath", "attitudes", "band_of", "check_path", "optimise",
           "quat_along", "rule", "LIMIT_MARGIN"]
