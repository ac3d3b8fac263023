"""The base-preserving distribution: joint motions that do not turn the base, and their brackets.

At zero momentum the base turns as Psi0_dot = a(theta) . theta_dot with a = J_bm (Eq. 53). The
joint motions that hold the base form the distribution D(theta) = ker a, of dimension n - 1
wherever a != 0. Moving inside D keeps Psi0 exactly; a small loop inside D (out along X, along
Y, back along X, back along Y, each by eps) ends displaced by eps^2 [X, Y], and when that bracket
has a component along a, loops reach joint configurations no path inside D reaches directly:
the cyclic-motion effect by which a free-floating arm, or a falling cat, reorients. D is
*bracket-generating* at theta when the fields of D and their first brackets span the joint
space (rank n); by Chow-Rashevskii every configuration is then reachable with the base held.

The computation is exact, from the generalized Jacobian's base row and its derivative:

- a = J_bm = -H_theta / H_psi with the angular-momentum weights
  h_l = I_l + sum_k (hA[k,l] cos(phi_l - phi_k) + hB[k,l] sin(phi_l - phi_k)) of
  rsplan.planar.kinematics, so d h_l / d phi_m = delta_lm sum_k f'_kl - f'_ml with
  f'_kl = -hA[k,l] sin(phi_l - phi_k) + hB[k,l] cos(phi_l - phi_k) (:func:`jbm_derivative`);
- the fields X_p = a_q e_p - a_p e_q (p != q, q the joint where |a_q| is largest) span D
  wherever a != 0; their brackets are [X, Y] = (DY) X - (DX) Y (:func:`fields_and_brackets`);
- the rank of the fields and brackets (:func:`bracket_rank`), and a scale of how strongly the
  brackets leave D: kappa = sigma_max(Q^T C Q) / |a|, C_ij = d_i a_j - d_j a_i the exterior
  derivative of the 1-form a . d theta and Q an orthonormal basis of D (:func:`kappa`). Since
  a . [X, Y] = -C(X, Y) for X, Y in D, the first brackets span iff kappa > 0; kappa is the
  joint displacement across D per unit loop area (1/rad).

tests/unit/hold/test_brackets.py checks the derivative and the brackets against central finite
differences, and the loop displacement against an integrated loop.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.planar.kinematics import Kinematics, generalized_jacobian, link_angles

RANK_RTOL = 1e-9  # singular values below this share of the largest count as zero
WEAK_SHARE = 0.01  # kappa below this share of its median: the brackets barely leave D
GRID_PER_JOINT = 16  # samples per joint of the rank map of a 3-joint chain
SAMPLES = 2048  # quasi-random samples of the rank map of a longer chain


def jbm_derivative(kin: Kinematics, theta) -> tuple[np.ndarray, np.ndarray]:
    """(a, Ja): a = J_bm (..., n) and its derivative Ja[..., i, j] = d a_i / d theta_j, exact."""
    chain = kin.chain
    phi = link_angles(kin, theta, np.zeros(np.shape(theta)[:-1]))
    d = phi[..., None, :] - phi[..., :, None]  # d[k, l] = phi_l - phi_k
    c, s = np.cos(d), np.sin(d)
    h = chain.inertias + (kin.hA * c + kin.hB * s).sum(axis=-2)  # (..., n+1)
    F = -kin.hA * s + kin.hB * c  # F[k, l] = f'_kl
    G = -np.swapaxes(F, -1, -2)  # G[l, m] = -F[m, l] ...
    idx = np.arange(chain.n + 1)
    G[..., idx, idx] += F.sum(axis=-2)  # ... + delta_lm sum_k F[k, l]
    D = G @ kin.T  # (..., n+1, n): d h / d theta
    H_psi = h.sum(axis=-1)
    H_theta = h @ kin.T
    a = -H_theta / H_psi[..., None]
    dH_theta = kin.T.T @ D  # (..., n, n): d H_theta_i / d theta_j
    dH_psi = D.sum(axis=-2)  # (..., n)
    Ja = -dH_theta / H_psi[..., None, None] + H_theta[..., :, None] * dH_psi[..., None, :] / (H_psi ** 2)[..., None, None]
    return a, Ja


def _pairs(n: int) -> list[tuple[int, int]]:
    return [(p, q) for p in range(n) for q in range(p + 1, n)]


def fields_and_brackets(a: np.ndarray, Ja: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fields spanning D and their first brackets at one or more configurations: the n - 1
    fields X_p = a_q e_p - a_p e_q (p != q, q the joint of largest |a_q| at each configuration),
    (..., n-1, n), which span D wherever a != 0, and their brackets [X_i, X_j] (i < j),
    (..., (n-1)(n-2)/2, n), with [X, Y] = (DY) X - (DX) Y."""
    n = a.shape[-1]
    q = np.argmax(np.abs(a), axis=-1)
    aq = np.take_along_axis(a, q[..., None], axis=-1)[..., 0]
    Jq = np.take_along_axis(Ja, q[..., None, None], axis=-2)[..., 0, :]  # d a_q / d theta
    eye = np.eye(n)
    X, DX = [], []  # DX[r, j] = d X_r / d theta_j
    for p in range(n - 1):
        pp = np.where(p < q, p, p + 1)  # the joints other than q, in order
        ep, eq = eye[pp], eye[q]
        ap = np.take_along_axis(a, pp[..., None], axis=-1)[..., 0]
        Jp = np.take_along_axis(Ja, pp[..., None, None], axis=-2)[..., 0, :]
        X.append(aq[..., None] * ep - ap[..., None] * eq)
        DX.append(ep[..., :, None] * Jq[..., None, :] - eq[..., :, None] * Jp[..., None, :])
    X, DX = np.stack(X, axis=-2), np.stack(DX, axis=-3)
    br = [np.einsum("...rj,...j->...r", DX[..., j, :, :], X[..., i, :])
          - np.einsum("...rj,...j->...r", DX[..., i, :, :], X[..., j, :]) for i, j in _pairs(n - 1)]
    B = np.stack(br, axis=-2) if br else np.zeros(a.shape[:-1] + (0, n))
    return X, B


def bracket_rank(a: np.ndarray, Ja: np.ndarray) -> np.ndarray:
    """Rank of the fields of D and their first brackets (n where D is bracket-generating);
    n where a = 0 (every joint motion holds the base: D is the whole joint space)."""
    X, B = fields_and_brackets(a, Ja)
    M = np.concatenate([X, B], axis=-2)
    sv = np.linalg.svd(M, compute_uv=False)
    rank = (sv > RANK_RTOL * np.maximum(sv[..., :1], 1e-300)).sum(axis=-1)
    n = a.shape[-1]
    return np.where(np.linalg.norm(a, axis=-1) < 1e-12, n, rank)


def kernel_basis(a: np.ndarray) -> np.ndarray:
    """(..., n, n-1) an orthonormal basis of ker a (the last n - 1 right singular vectors)."""
    _, _, vt = np.linalg.svd(a[..., None, :])
    return np.swapaxes(vt[..., 1:, :], -1, -2)


def kappa(a: np.ndarray, Ja: np.ndarray) -> np.ndarray:
    """sigma_max(Q^T C Q) / |a|, 1/rad: how far a unit-area loop inside D moves the joints across
    D (0 where the first brackets stay in D). C = Ja^T - Ja, C_ij = d_i a_j - d_j a_i."""
    C = np.swapaxes(Ja, -1, -2) - Ja
    Q = kernel_basis(a)
    W = np.swapaxes(Q, -1, -2) @ C @ Q
    if W.shape[-1] == 0:
        return np.zeros(a.shape[:-1])
    return np.linalg.svd(W, compute_uv=False)[..., 0] / np.maximum(np.linalg.norm(a, axis=-1), 1e-300)


def contact_scalar(a: np.ndarray, Ja: np.ndarray) -> np.ndarray:
    """For 3 joints, the coefficient of the 3-form (a . dtheta) ^ d(a . dtheta): a . curl a,
    signed; D is bracket-generating at theta iff it is not 0 (there kappa = |a . curl a| / |a|^2)."""
    C = np.swapaxes(Ja, -1, -2) - Ja
    return a[..., 0] * C[..., 1, 2] + a[..., 1] * C[..., 2, 0] + a[..., 2] * C[..., 0, 1]


def zero_surface(kin: Kinematics, theta_grid: np.ndarray, iters: int = 30) -> np.ndarray:
    """For 3 joints on a grid (g, g, g, 3): configurations where a . curl a = 0 (D is not
    bracket-generating there), one per grid edge across which it changes sign, by bisection."""
    a, Ja = jbm_derivative(kin, theta_grid)
    sc = contact_scalar(a, Ja)
    pts = []
    for axis in range(3):
        s0 = np.take(sc, range(sc.shape[axis] - 1), axis=axis)
        s1 = np.take(sc, range(1, sc.shape[axis]), axis=axis)
        lo = np.take(theta_grid, range(sc.shape[axis] - 1), axis=axis)[np.sign(s0) * np.sign(s1) < 0]
        hi = np.take(theta_grid, range(1, sc.shape[axis]), axis=axis)[np.sign(s0) * np.sign(s1) < 0]
        f_lo = contact_scalar(*jbm_derivative(kin, lo))
        for _ in range(iters):
            mid = 0.5 * (lo + hi)
            f_mid = contact_scalar(*jbm_derivative(kin, mid))
            left = np.sign(f_mid) == np.sign(f_lo)
            lo = np.where(left[:, None], mid, lo)
            f_lo = np.where(left, f_mid, f_lo)
            hi = np.where(left[:, None], hi, mid)
        pts.append(0.5 * (lo + hi))
    return np.concatenate(pts) if pts else np.zeros((0, 3))


def _samples(kin: Kinematics) -> np.ndarray:
    """Joint configurations of the rank map: a grid over the joint ranges (or full turns) while
    it has at most 2 SAMPLES points, else SAMPLES uniform random ones (fixed seed)."""
    n = kin.n
    lo, hi = np.full(n, -np.pi), np.full(n, np.pi)
    if kin.chain.joint_ranges is not None:
        r = np.asarray(kin.chain.joint_ranges, float)
        lo, hi = np.where(np.isfinite(r[:, 0]), np.maximum(r[:, 0], -np.pi), lo), \
            np.where(np.isfinite(r[:, 1]), np.minimum(r[:, 1], np.pi), hi)
    if GRID_PER_JOINT ** n <= SAMPLES * 2:  # a grid while it is small (3 joints: 4096 points)
        axes = [lo[k] + (np.arange(GRID_PER_JOINT) + 0.5) * (hi[k] - lo[k]) / GRID_PER_JOINT for k in range(n)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
    return lo + np.random.default_rng(0).random((SAMPLES, n)) * (hi - lo)


def curl_norm(Ja: np.ndarray) -> np.ndarray:
    """|C|_F, C = Ja^T - Ja: the brackets of the full system theta' = u, Psi0' = a . u in
    (theta, Psi0) are (0, C_ij), so it reaches other base attitudes with the joints back where
    they were (the reorientation problem) exactly where C != 0."""
    return np.linalg.norm(np.swapaxes(Ja, -1, -2) - Ja, axis=(-2, -1))


@dataclass(frozen=True)
class BracketMap:
    """Where the base-preserving distribution is bracket-generating, over sampled joint space.

    Attributes:
      theta: (k, n) the sampled configurations, rad; rank: (k,) rank of fields and first
        brackets; kappa: (k,) 1/rad (:func:`kappa`); curl: (k,) |C| (:func:`curl_norm`), 1/rad.
      n: joints; surface: for a contact distribution (3 joints) on a grid, configurations on the
        surface a . curl a = 0 where it is not bracket-generating (:func:`zero_surface`), else None.
    """

    theta: np.ndarray
    rank: np.ndarray
    kappa: np.ndarray
    curl: np.ndarray
    n: int
    surface: np.ndarray | None = None

    @property
    def generating(self) -> bool:
        return bool((self.rank == self.n).all())

    @property
    def reorientable(self) -> bool:
        return bool((self.curl > RANK_RTOL * max(1.0, float(self.curl.max()))).any())

    def report(self) -> dict:
        """The plan report's ``distribution`` block: degrees, 1/rad."""
        med = float(np.median(self.kappa))
        low = np.argsort(self.kappa)[:3]
        deg = lambda th: [round(float(np.degrees(x)), 4) for x in th]  # noqa: E731
        where = None
        if self.surface is not None:
            where = {"set": "the surface a . curl a = 0 (rank n - 1 there)", "points_found": int(len(self.surface)),
                     "examples_joints_deg": [deg(t) for t in self.surface[:: max(1, len(self.surface) // 4)][:4]]}
        return {
            "fields": "kernel of J_bm (joint motions that hold the base) and their first Lie brackets",
            "bracket_generating": self.generating,
            "samples": int(len(self.rank)),
            "rank_min": int(self.rank.min()), "rank_full": int(self.n),
            "rank_deficient_share": float((self.rank < self.n).mean()),
            "kappa_per_rad": {"min": float(self.kappa.min()), "median": med, "max": float(self.kappa.max())},
            "weak_share": float((self.kappa < WEAK_SHARE * med).mean()),
            "weakest_joints_deg": [deg(self.theta[i]) for i in low],
            "not_generating_on": where,
            "reorientable": self.reorientable,
            "curl_per_rad": {"min": float(self.curl.min()), "max": float(self.curl.max())},
        }


def bracket_map(kin: Kinematics, theta=None) -> BracketMap:
    """The rank map over ``theta`` (k, n), by default the samples of :func:`_samples` (and, for
    a contact distribution on that grid, its surface of non-generation)."""
    grid = theta is None
    theta = _samples(kin) if grid else np.atleast_2d(np.asarray(theta, float))
    a, Ja = jbm_derivative(kin, theta)
    surface = None
    if grid and kin.kind.contact and len(theta) == GRID_PER_JOINT ** kin.n:
        surface = zero_surface(kin, theta.reshape((GRID_PER_JOINT,) * kin.n + (kin.n,)))
    return BracketMap(theta=theta, rank=bracket_rank(a, Ja), kappa=kappa(a, Ja), curl=curl_norm(Ja), n=kin.n,
                      surface=surface)


def jbm(kin: Kinematics, theta) -> np.ndarray:
    """J_bm at ``theta`` (..., n) from rsplan.planar.kinematics (independent of Psi0 in the plane)."""
    theta = np.asarray(theta, float)
    return generalized_jacobian(kin, theta, np.zeros(theta.shape[:-1]))[1]
