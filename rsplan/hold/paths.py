"""Holding the base: joint-space paths whose base attitude stays inside a band, and ends where asked.

The paper's planners move the end-effector on straight segments and accept the base attitude
that follows (Eq. 53). Under a tight limit no such path may exist although joint motions that
hold the base do: the base-preserving distribution ker J_bm is bracket-generating
(rsplan.hold.brackets), so loops in joint space reach configurations with the base held (the
cyclic-motion effect). This module finds such paths by optimal control with the constraint,
in direct form:

- the joint path is theta(sigma) = theta_s + (theta_g - theta_s) sigma + sum_k b_k sin(k pi sigma),
  sigma in [0, 1], k = 1..:data:`HARMONICS`, ending exactly at theta_g, an inverse-kinematics
  solution of the goal pose at the final base attitude (either elbow branch, rsplan.planar.ik);
- the base attitude along it is Psi0(sigma) = Psi0_s + int_0^sigma J_bm(theta) . theta' d sigma
  (Eq. 53 in the path parameter: the system is driftless at zero momentum, so it does not depend
  on the timing), by Gauss-Legendre quadrature on :data:`PANELS` panels;
- minimise the path energy int |theta'|^2 d sigma = |theta_g - theta_s|^2 + sum_k (k pi)^2 |b_k|^2 / 2
  subject to Psi0(1) = the final attitude (the start's when the base is held, the goal's
  ``base_attitude_deg`` for a reorientation) and Psi0 inside the band at every panel end (with
  :data:`BAND_SHARE` of the half-width, the rest left for what happens between panel ends), and
  every joint inside its range (linear in b), and with the task's geom pairs the collision margin
  (rsplan.hold.clearance: each pair's clearance in the base's frame, a function of theta alone,
  at the ends of 256 segments with the motion bound between them): SciPy's SLSQP with exact
  gradients (the derivative of J_bm is rsplan.hold.brackets.jbm_derivative; the clearance's by
  forward differences in theta).

The path found is then checked on its own: Psi0 integrated again on a finer rule
(:func:`psi0_along`), the band, the joint ranges and the singular-value
margin of J_g at :data:`CHECK_SAMPLES` points. The end-effector is free to leave straight lines.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.core.splines import Hermite
from rsplan.hold.brackets import jbm_derivative
from rsplan.planar.ik import ik_with_prefix
from rsplan.planar.kinematics import Kinematics, forward, generalized_jacobian, smallest_singular_value

HARMONICS = 6  # sine terms per joint
PANELS = 100  # quadrature panels of Psi0(sigma); the band is imposed at their ends
GAUSS = 4  # Gauss-Legendre points per panel
RANGE_POINTS = 32  # path positions where the joint ranges are imposed
BAND_SHARE = 0.9  # of the band's half-width the optimiser may use
SEEDS = 3  # starts per goal configuration: the straight joint path, then fixed-seed perturbations
SEED_SCALE = 0.3  # rad
MAX_ITER = 300
ITERATION_BUDGET = 1500  # SLSQP iterations of one hold search, all its attempts together (the planner's time
# budget: a 0.01 deg band on the 5-joint servicer ran its 12 attempts for more than 150 s)
FEASIBLE_TURN = 1e-10  # rad: the final base attitude of a solution, against the one asked for
FEASIBLE_SHARE = 1e-3  # of the band's half-width: how far a solution may pass the band at a panel end
LIMIT_MARGIN = np.radians(0.5)  # kept inside a joint range
FEASIBLE_CLEARANCE_M = 1e-6  # how far a solution's segment bound may fall below the collision margin
CHECK_SAMPLES = 2001  # the final checks along the path


@dataclass(frozen=True)
class Quadrature:
    """Gauss-Legendre nodes ``sigma`` (P * GAUSS,) and weights ``w`` on the panels of [0, 1];
    S[i, k] = sin(k pi sigma_i), C[i, k] its derivative in sigma."""

    sigma: np.ndarray
    w: np.ndarray
    S: np.ndarray
    C: np.ndarray


def quadrature(harmonics: int = HARMONICS, panels: int | None = None) -> Quadrature:
    panels = PANELS if panels is None else panels
    x, wg = np.polynomial.legendre.leggauss(GAUSS)
    h = 1.0 / panels
    sigma = (np.arange(panels)[:, None] * h + h * (x[None] + 1) / 2).reshape(-1)
    k = np.arange(1, harmonics + 1) * np.pi
    return Quadrature(sigma=sigma, w=np.tile(wg * h / 2, panels), S=np.sin(np.outer(sigma, k)),
                      C=k * np.cos(np.outer(sigma, k)))


def joint_path(theta_s, theta_g, b, sigma) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """theta, theta', theta'' at ``sigma`` (k,) for sine coefficients b (K, n): (k, n) each."""
    sigma = np.asarray(sigma, float)
    K = b.shape[0]
    kp = np.arange(1, K + 1) * np.pi
    S, C = np.sin(np.outer(sigma, kp)), np.cos(np.outer(sigma, kp))
    d = np.asarray(theta_g, float) - np.asarray(theta_s, float)
    theta = theta_s + np.outer(sigma, d) + S @ b
    return theta, d + (C * kp) @ b, -(S * kp ** 2) @ b


def base_turn(kin: Kinematics, theta_s, theta_g, b, q: Quadrature) -> tuple[np.ndarray, np.ndarray]:
    """(Psi0 - Psi0_s at each panel end (P,), its gradient in b (P, K * n))."""
    n = kin.n
    d = np.asarray(theta_g) - np.asarray(theta_s)
    theta = theta_s + np.outer(q.sigma, d) + q.S @ b
    td = d + q.C @ b
    a, Ja = jbm_derivative(kin, theta)
    f = (a * td).sum(-1) * q.w
    # d f / d b[k, j] = (sum_i td_i Ja[i, j]) S[:, k] + a_j C[:, k]
    g = np.einsum("si,sij->sj", td, Ja)
    df = (q.S[:, :, None] * g[:, None, :] + q.C[:, :, None] * a[:, None, :]) * q.w[:, None, None]
    panels = len(q.sigma) // GAUSS
    F = np.cumsum(f.reshape(panels, GAUSS).sum(1))
    dF = np.cumsum(df.reshape(panels, GAUSS, -1).sum(1), axis=0)
    return F, dF.reshape(panels, -1 if n else 0)


PREFIX_STEP = np.radians(30.0)  # grid of the first n - 3 joints of a longer chain's goal configurations
PREFIX_RANDOM = 256  # or this many random prefixes (fixed seed) when that grid would be larger
GOALS_PER_BRANCH = 2  # goal configurations kept per elbow branch, nearest the start first


def _prefixes(theta_s: np.ndarray, m: int) -> np.ndarray:
    """The first m joints of candidate goal configurations: the start's, then offsets from it."""
    if m == 0:
        return np.zeros((1, 0))
    steps = np.arange(-np.pi + PREFIX_STEP, np.pi + 1e-9, PREFIX_STEP)
    if len(steps) ** m <= PREFIX_RANDOM:
        off = np.stack(np.meshgrid(*[steps] * m, indexing="ij"), axis=-1).reshape(-1, m)
    else:
        off = np.random.default_rng(0).uniform(-np.pi, np.pi, (PREFIX_RANDOM, m))
    return np.concatenate([theta_s[None, :m], theta_s[:m] + off])


def goal_joints(kin: Kinematics, goal_pose, psi0_goal: float, theta_s, ranges=None) -> list[tuple[float, np.ndarray]]:
    """The goal's configurations at the final base attitude, (elbow, theta), each joint the
    representative nearest the start's and inside ``ranges`` (n, 2) when given: for 3 joints the
    two elbow branches (complete); for a longer chain, with the first n - 3 joints on a grid
    around the start's, the :data:`GOALS_PER_BRANCH` nearest the start on each branch."""
    theta_s = np.asarray(theta_s, float)
    pre = _prefixes(theta_s, kin.n - 3)
    out = []
    for elbow in (1.0, -1.0):
        th, ok = ik_with_prefix(kin, goal_pose, np.full(len(pre), psi0_goal), pre, elbow)
        th = theta_s + (th - theta_s + np.pi) % (2 * np.pi) - np.pi
        if ranges is not None:
            r = np.asarray(ranges, float)
            ok &= ((th >= r[:, 0]) & (th <= r[:, 1])).all(axis=-1)
        th = th[ok]
        order = np.argsort(np.linalg.norm(th - theta_s, axis=-1))[:GOALS_PER_BRANCH]
        out += [(elbow, th[i]) for i in order]
    return out


@dataclass(frozen=True)
class Attempt:
    """One optimisation: the goal's branch, the start, and how it ended (in words); ``blocked``:
    (the pair whose collision margin it ended below, or None; whether that alone stopped it),
    rsplan.hold.clearance.blocked_by."""

    elbow: float
    seed: int
    converged: bool
    energy: float
    message: str
    blocked: tuple = (None, False)


def _constraints(kin, theta_s, theta_g, q, turn, band, ranges, rows=None):
    """SLSQP's constraints: the final turn (equality), the band at the panel ends, the joint ranges,
    and with ``rows`` (rsplan.hold.clearance.Rows) the collision margin, last."""
    mid, half = 0.5 * (band[0] + band[1]), 0.5 * (band[1] - band[0]) * BAND_SHARE
    cache: dict = {}

    def turn_of(b):
        key = b.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = base_turn(kin, theta_s, theta_g, b.reshape(-1, kin.n), q)
        return cache[key]

    cons = [{"type": "eq", "fun": lambda b: turn_of(b)[0][-1:] - turn, "jac": lambda b: turn_of(b)[1][-1:]},
            {"type": "ineq", "fun": lambda b: np.concatenate([half - (turn_of(b)[0][:-1] - mid),
                                                              half + (turn_of(b)[0][:-1] - mid)]),
             "jac": lambda b: np.concatenate([-turn_of(b)[1][:-1], turn_of(b)[1][:-1]])}]
    if ranges is not None:
        lin = range_rows(theta_s, theta_g, q, ranges)
        if lin is not None:
            A, c0 = lin
            cons.append({"type": "ineq", "fun": lambda b: c0 + A @ b, "jac": lambda b: A})
    if rows is not None:
        cons.append(rows.constraint())
    return cons


def range_rows(theta_s, theta_g, q, ranges, points: int = RANGE_POINTS):
    """theta(sigma) inside [lo + margin, hi - margin] at ``points`` positions: rows A b + c0 >= 0."""
    sig = np.arange(1, points) / points
    K = q.S.shape[1]
    S = np.sin(np.outer(sig, np.arange(1, K + 1) * np.pi))
    base = theta_s + np.outer(sig, np.asarray(theta_g) - theta_s)
    rows, offs = [], []
    n = len(theta_s)
    for j in range(n):
        lo, hi = ranges[j]
        E = np.zeros((len(sig), K, n))
        E[:, :, j] = S
        if np.isfinite(lo):
            rows.append(E.reshape(len(sig), -1))
            offs.append(base[:, j] - (lo + LIMIT_MARGIN))
        if np.isfinite(hi):
            rows.append(-E.reshape(len(sig), -1))
            offs.append((hi - LIMIT_MARGIN) - base[:, j])
    return (np.concatenate(rows), np.concatenate(offs)) if rows else None


def optimise(kin: Kinematics, theta_s, theta_g, turn: float, band, ranges, seed: int,
             harmonics: int = HARMONICS, max_iter: int = MAX_ITER, clearance=None) -> tuple[np.ndarray, object, bool]:
    """One SLSQP run from the straight joint path (seed 0) or a fixed-seed perturbation of it:
    (b (K, n), scipy's result, whether b meets every constraint). ``band``: (lo, hi) of
    Psi0 - Psi0_s, rad. ``clearance`` (rsplan.hold.clearance.HoldClearance): the collision
    margin kept as a constraint too; the result then carries ``clearance`` = (the least segment
    bound less the margin, m, its pair, whether every other constraint is met) at b, which says
    whether the margin is what a failed run broke (:func:`rsplan.hold.clearance.Rows.binding`)."""
    from rsplan.core.interrupts import heavy_import
    from rsplan.hold.clearance import Rows

    minimize = heavy_import("scipy.optimize").minimize  # here: the import is 0.3 s, and most plans never hold

    n = kin.n
    q = quadrature(harmonics)
    weights = np.repeat((np.arange(1, harmonics + 1) * np.pi) ** 2, n)
    b0 = np.zeros(harmonics * n) if seed == 0 else SEED_SCALE * np.random.default_rng(seed).standard_normal(harmonics * n)
    rows = None if clearance is None else Rows(clearance, np.asarray(theta_s, float), theta_g, harmonics)
    cons = _constraints(kin, np.asarray(theta_s, float), theta_g, q, turn, band, ranges, rows)
    res = minimize(lambda b: 0.5 * float(weights @ (b * b)), b0, jac=lambda b: weights * b, method="SLSQP",
                   constraints=cons, options={"maxiter": int(max_iter), "ftol": 1e-12})
    # SLSQP can stop at a feasible optimum with "positive directional derivative" (its line
    # search at a tolerance it cannot meet): such a point counts when it meets every constraint.
    eq = float(np.abs(cons[0]["fun"](res.x)).max())
    ineq = max(float(max(0.0, -np.min(c["fun"](res.x)))) for c in cons[1:len(cons) - (rows is not None)])
    others = eq <= FEASIBLE_TURN and ineq <= FEASIBLE_SHARE * 0.5 * (band[1] - band[0])
    if rows is None:
        return res.x.reshape(harmonics, n), res, others
    low, pair = rows.binding(res.x)
    res["clearance"] = (low, pair, others)
    return res.x.reshape(harmonics, n), res, others and low >= -FEASIBLE_CLEARANCE_M


CHECK_PANELS = 1000  # panels of the independent integration of Psi0 (5-point Gauss-Legendre each)


def psi0_along(kin: Kinematics, theta_s, theta_g, b, psi0_s: float):
    """Psi0(sigma) integrated anew, on a finer rule than the optimiser's (:data:`CHECK_PANELS`
    panels of 5-point Gauss-Legendre, exact to rounding for this smooth integrand), and
    interpolated between panel ends by the cubic Hermite spline with the exact rate Psi0' =
    J_bm(theta) . theta': a callable on sigma returning (1, k)."""
    x, wg = np.polynomial.legendre.leggauss(5)
    h = 1.0 / CHECK_PANELS
    ends = np.linspace(0.0, 1.0, CHECK_PANELS + 1)
    nodes = (ends[:-1, None] + h * (x[None] + 1) / 2).reshape(-1)

    def rate(sig):
        th, td, _ = joint_path(theta_s, theta_g, b, sig)
        return (generalized_jacobian(kin, th, np.zeros(len(sig)))[1] * td).sum(-1)

    inc = (rate(nodes).reshape(CHECK_PANELS, 5) * wg).sum(1) * h / 2
    psi = psi0_s + np.concatenate([[0.0], np.cumsum(inc)])
    spline = Hermite(ends, psi, rate(ends))
    return lambda sig: spline(np.asarray(sig, float))[None]


@dataclass(frozen=True)
class HoldPath:
    """A joint path from the start to a goal configuration with the base inside its band.

    Attributes:
      theta_s, theta_g: (n,) the ends, rad; b: (K, n) the sine coefficients; elbow: the goal's branch.
      psi0: the dense solution of Psi0(sigma) (callable, (1, k)); psi0_s, psi0_f: start and final, rad.
      energy: int |theta'|^2 d sigma, rad^2; joint_length: int |theta'| d sigma, rad.
      peak: largest |Psi0 - Psi0_s| on the check grid, rad; sigma_min: smallest singular value of
        J_g there; ee_length_m: the end-effector's path length, m.
      psi0_range: (min, max) of Psi0 on the check grid, rad; theta_range: ((n,), (n,)) of theta.
    """

    theta_s: np.ndarray
    theta_g: np.ndarray
    b: np.ndarray
    elbow: float
    psi0: object
    psi0_s: float
    psi0_f: float
    energy: float
    joint_length: float
    peak: float
    sigma_min: float
    ee_length_m: float
    psi0_range: tuple[float, float] = (0.0, 0.0)
    theta_range: tuple = ()

    def at(self, sigma):
        """(theta, theta', theta'', Psi0) at path positions ``sigma`` (k,)."""
        sigma = np.clip(np.atleast_1d(np.asarray(sigma, float)), 0.0, 1.0)
        th, td, tdd = joint_path(self.theta_s, self.theta_g, self.b, sigma)
        return th, td, tdd, self.psi0(sigma)[0]


def check_path(kin: Kinematics, theta_s, theta_g, b, elbow: float, psi0_s: float) -> HoldPath:
    """The path's figures on a dense grid (:data:`CHECK_SAMPLES`), Psi0 integrated anew."""
    sol = psi0_along(kin, theta_s, theta_g, b, psi0_s)
    sigma = np.linspace(0.0, 1.0, CHECK_SAMPLES)
    th, td, _ = joint_path(theta_s, theta_g, b, sigma)
    psi = sol(sigma)[0]
    Jg, _ = generalized_jacobian(kin, th, psi)
    ee = forward(kin, th, psi, wrap=False)
    speed = np.linalg.norm(td, axis=-1)
    return HoldPath(theta_s=np.asarray(theta_s, float), theta_g=np.asarray(theta_g, float), b=b, elbow=elbow,
                    psi0=sol, psi0_s=psi0_s, psi0_f=float(psi[-1]),
                    energy=float(np.trapezoid(speed ** 2, sigma)), joint_length=float(np.trapezoid(speed, sigma)),
                    peak=float(np.abs(psi - psi0_s).max()),
                    sigma_min=float(smallest_singular_value(Jg).min()),
                    ee_length_m=float(np.hypot(*np.diff(ee[:, :2], axis=0).T).sum()),
                    psi0_range=(float(psi.min()), float(psi.max())), theta_range=(th.min(axis=0), th.max(axis=0)))
