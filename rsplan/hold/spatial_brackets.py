"""The spatial reorientation distribution: joint loops that turn the base, and their brackets.

The spatial counterpart of rsplan.hold.brackets. At zero momentum the base of a spatial chain
turns as omega_0 = J_b(theta, R) theta_dot (the rotational rows of Eq. 53, J_b = -H_w^-1 H_theta
with Eq. 51-52; rsplan.spatial.chain.spatial_jacobians), omega_0 in the inertial frame. The
locked system's inertia and the joint momenta turn with the base, so J_b(theta, R) = R A(theta)
with the *connection* A(theta) = J_b(theta, identity) (3 x n): in the base's own frame the base
turns at omega_body = A(theta) theta_dot, and the attitude follows dR/dt = R [A theta_dot]x.

On the configurations (theta, R) the joint motions at zero momentum span the horizontal
distribution D of the fields X_j = d/dtheta_j + L(A_j), L(v) the left-invariant field
R -> R [v]x of v in so(3) = R^3 and A_j the j-th column of A. Their brackets are vertical (they
turn the base and leave the joints where they were); with [X, Y] = (DY) X - (DX) Y and
[L(u), L(v)] = L(u x v):

- depth 2: [X_i, X_j] = L(F_ij), F_ij = d_i A_j - d_j A_i + A_i x A_j, the curvature of the
  connection (:func:`curvature`). A small loop of the joints i and j, out along i, along j,
  back along i, back along j, each by eps, ends with the base turned by exp(eps^2 F_ij) in its
  own frame, R_end = R_0 exp(eps^2 [F_ij]x) + O(eps^3) (tests/unit/hold/test_spatial_brackets.py
  integrates the loop and settles the sign of A_i x A_j);
- depth 3: [X_k, L(F_ij)] = L(d_k F_ij + A_k x F_ij) (:func:`depth3_brackets`).

The *vertical rank* (:func:`vertical_rank`) is the rank in R^3 of the brackets up to a depth.
Where it is 3 the brackets with the fields span all n + 3 directions: D is bracket-generating
and, by Chow-Rashevskii, every base attitude near R is reachable with the joints returning to
theta (the reorientation problem has a solution). Where the connection is flat (every
F_ij = 0, e.g. a single joint, which has no pair at all) the base attitude is a function of the
joint angles, R = R_0 g(theta) g(theta_0)^-1, and no joint path chooses where the base ends: the
proof a planner cites to refuse a reorientation.

The computation is exact up to rounding where it can be, from J_b alone:

- dA by the complex step, dA_{ai}/dtheta_j = Im A_{ai}(theta + i h e_j) / h, h = 1e-20
  (rsplan.spatial.chain accepts complex joint angles; the base attitude stays real)
  (:func:`connection`);
- d_k F (depth 3) by central differences of the complex-step curvature with the step
  ``FD_STEP`` = 1e-5 rad: truncation (step^2 / 6) |d^3 F| and rounding 1e-16 |F| / step, both
  about 1e-10 relative (a complex step of a complex step is not a second derivative; the mixed
  scheme costs 2 n^2 evaluations of J_b per configuration, so the map computes depth 3 only
  where depth 2 falls short of 3 — the depth-3 set contains the depth-2 one);
- a scale: kappa = sigma_3(F) / sigma_1(A) (1/rad), sigma_3(F) the smallest singular value of
  the 3 x P curvature (rad of base turn per rad^2 of joint-loop area, in the least-reachable
  base direction, loops in any joint 2-plane) and sigma_1(A) the largest base turn per rad of
  joint stroke. A loop of side eps turns the base by about kappa eps times the swing the base
  makes along it: the share of the motion that is net reorientation.

tests/unit/hold/test_spatial_brackets.py checks dA and the depth-3 brackets against central
finite differences, the curvature against integrated loops, the frame invariance of J_b, and a
flat (one-joint) and a planar (rank 1) chain.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.spatial.chain import SpatialChain, spatial_jacobians

VERTICAL = 3  # dimension of so(3): the base turns about three axes
COMPLEX_STEP = 1e-20  # the complex step of dA
FD_STEP = 1e-5  # rad, the central-difference step of d_k F (depth 3)
RANK_RTOL = 1e-9  # depth 2: singular values below this share of the scale count as zero
RANK_RTOL3 = 1e-7  # depth 3: looser, above the ~1e-10 error of the central differences
SAMPLES = 512  # quasi-random samples of the map
_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def pairs_of(n: int) -> list[tuple[int, int]]:
    """The joint pairs (i, j), i < j, in the order of :func:`curvature`'s F."""
    return [(i, j) for i in range(n) for j in range(i + 1, n)]


def base_rate_map(chain: SpatialChain, theta) -> np.ndarray:
    """(..., 3, n) the connection A(theta) = J_b(theta, identity) (Eq. 51-53): the base's
    angular velocity in its own frame per joint rate; J_b(theta, R) = R A(theta). ``theta`` may
    be complex (the complex step)."""
    return spatial_jacobians(chain, theta, _IDENTITY).Jb


def connection(chain: SpatialChain, theta) -> tuple[np.ndarray, np.ndarray]:
    """(A, dA) at ``theta`` (..., n): A = J_b(theta, identity) (..., 3, n) (Eq. 51-53) and its
    derivative dA[..., a, i, j] = d A_{ai} / d theta_j (..., 3, n, n), by the complex step
    (exact to rounding; A is the real part of the same evaluations)."""
    theta = np.asarray(theta, dtype=float)
    Jc = base_rate_map(chain, theta[..., None, :] + 1j * COMPLEX_STEP * np.eye(chain.n))  # (..., j, 3, n)
    return Jc.real[..., 0, :, :], np.moveaxis(Jc.imag / COMPLEX_STEP, -3, -1)


def _curvature(A: np.ndarray, dA: np.ndarray) -> np.ndarray:
    """(..., P, 3) F_ij = d_i A_j - d_j A_i + A_i x A_j over :func:`pairs_of`."""
    pairs = pairs_of(A.shape[-1])
    if not pairs:
        return np.zeros(A.shape[:-2] + (0, 3))
    i, j = (np.array(x) for x in zip(*pairs))
    F = dA[..., :, j, i] - dA[..., :, i, j] + np.cross(A[..., :, i], A[..., :, j], axis=-2)  # (..., 3, P)
    return np.swapaxes(F, -1, -2)


def curvature(chain: SpatialChain, theta) -> tuple[list[tuple[int, int]], np.ndarray]:
    """(pairs, F): the curvature F_ij = d_i A_j - d_j A_i + A_i x A_j (..., P, 3), rad per
    rad^2 of joint-loop area, for the pairs i < j; [X_i, X_j] = L(F_ij). The loop of joints i
    and j (i up, j up, i down, j down, each by eps) turns the base by exp(eps^2 F_ij) in its own
    frame, to second order."""
    A, dA = connection(chain, theta)
    return pairs_of(chain.n), _curvature(A, dA)


def depth3_brackets(chain: SpatialChain, theta, step: float = FD_STEP) \
        -> tuple[list[tuple[int, int, int]], np.ndarray]:
    """(triples, G): the depth-3 brackets [X_k, [X_i, X_j]] = L(G_kij),
    G_kij = d_k F_ij + A_k x F_ij (..., n P, 3) for k over the joints and (i, j) over
    :func:`pairs_of`, k major; d_k F by central differences of the complex-step curvature with
    ``step`` rad (error about 1e-10 relative at the default)."""
    theta = np.asarray(theta, dtype=float)
    n = chain.n
    A, dA = connection(chain, theta)
    F = _curvature(A, dA)  # (..., P, 3)
    E = step * np.eye(n)
    At, dAt = connection(chain, np.stack([theta[..., None, :] + E, theta[..., None, :] - E]))
    Fs = _curvature(At, dAt)  # (2, ..., k, P, 3)
    G = (Fs[0] - Fs[1]) / (2 * step) + np.cross(np.swapaxes(A, -1, -2)[..., :, None, :], F[..., None, :, :])
    triples = [(k, i, j) for k in range(n) for i, j in pairs_of(n)]
    return triples, G.reshape(G.shape[:-3] + (len(triples), 3))


def _rank(M: np.ndarray, scale: np.ndarray, rtol: float) -> np.ndarray:
    """Rank of the rows of M (..., m, 3): singular values above rtol times the larger of the
    largest one and ``scale`` (so that rounding noise of a flat connection counts as zero)."""
    if M.shape[-2] == 0:
        return np.zeros(M.shape[:-2], dtype=int)
    sv = np.linalg.svd(M, compute_uv=False)
    return (sv > rtol * np.maximum(sv[..., :1], scale[..., None])).sum(axis=-1)


def _scale(A: np.ndarray, dA: np.ndarray) -> np.ndarray:
    """(...,) the size of the connection and its derivative, the yardstick of a zero bracket."""
    return np.maximum(np.linalg.norm(A, axis=(-2, -1)), np.linalg.norm(dA.reshape(dA.shape[:-3] + (-1,)), axis=-1))


def _ranks(chain: SpatialChain, theta: np.ndarray, A, dA, F, depth: int, full: bool = False) -> np.ndarray:
    scale = _scale(A, dA)
    r2 = _rank(F, scale, RANK_RTOL)
    if depth == 2:
        return r2
    # the depth-3 set contains the depth-2 one: only where depth 2 falls short can they differ
    short = np.ones_like(r2, dtype=bool) if full else r2 < VERTICAL
    r3 = r2.copy()
    if short.any():
        _, G = depth3_brackets(chain, theta[short])
        r3[short] = np.maximum(r2[short], _rank(np.concatenate([F[short], G], axis=-2), scale[short], RANK_RTOL3))
    return r3


def vertical_rank(chain: SpatialChain, theta, depth: int = 2, full: bool = False) -> np.ndarray:
    """(...,) the rank in R^3 of the brackets of D up to ``depth`` (2: the curvature F_ij;
    3: with [X_k, L(F_ij)]) at ``theta`` (..., n); 3 where D is bracket-generating there (every
    nearby base attitude reachable with the joints returning), 0 where the connection is flat.
    Depth 3 is computed (:func:`depth3_brackets`, 2 n^2 evaluations of J_b per configuration)
    only where depth 2 falls short of 3, unless ``full``."""
    if depth not in (2, 3):
        raise ValueError(f"depth must be 2 or 3, not {depth}")
    theta = np.asarray(theta, dtype=float)
    flat = theta.reshape(-1, chain.n)
    A, dA = connection(chain, flat)
    return _ranks(chain, flat, A, dA, _curvature(A, dA), depth, full).reshape(theta.shape[:-1])


def kappa(A: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sigma, kappa): sigma = sigma_3(F) (...,), the base turn per unit joint-loop area in the
    least-reachable direction (rad / rad^2; 0 with fewer than 3 pairs), and
    kappa = sigma / sigma_1(A) (1/rad), sigma_1(A) the largest base turn per rad of joint stroke
    (0 where A = 0)."""
    if F.shape[-2] < VERTICAL:
        sigma = np.zeros(F.shape[:-2])
    else:
        sigma = np.linalg.svd(F, compute_uv=False)[..., VERTICAL - 1]
    a1 = np.linalg.svd(A, compute_uv=False)[..., 0] if A.shape[-1] else np.zeros(A.shape[:-2])
    return sigma, np.where(a1 > 0, sigma / np.where(a1 > 0, a1, 1.0), 0.0)


def _halton(count: int, dims: int, seed: int) -> np.ndarray:
    """(count, dims) points of the Halton sequence in [0, 1)^dims (radical inverses in the
    first ``dims`` primes, from index 1), shifted modulo 1 by a uniform vector drawn from
    ``seed`` (a Cranley-Patterson rotation: still low-discrepancy, and no point on the
    boundary)."""
    primes: list[int] = []
    c = 2
    while len(primes) < dims:
        primes += [c] if all(c % p for p in primes) else []
        c += 1
    out = np.zeros((count, dims))
    for d, b in enumerate(primes):
        i, f = np.arange(1, count + 1), 1.0
        while i.any():
            f /= b
            out[:, d] += f * (i % b)
            i //= b
    return (out + np.random.default_rng(seed).random(dims)) % 1.0


def joint_samples(chain: SpatialChain, samples: int = SAMPLES, ranges=None, seed: int = 0) -> np.ndarray:
    """(samples, n) quasi-random joint configurations (a shifted Halton set, fixed by ``seed``)
    inside ``ranges`` (n, 2) rad, by default the chain's joint ranges. An unlimited side is one
    full turn from the other (both unlimited: [-pi, pi]), and a range wider than a turn is cut
    to the turn about its middle: the kinematics are 2 pi periodic in every joint."""
    n = chain.n
    r = np.array(chain.joint_ranges if ranges is None else ranges, dtype=float).reshape(n, 2)
    lo, hi = r[:, 0], r[:, 1]
    both = ~np.isfinite(lo) & ~np.isfinite(hi)
    lo, hi = np.where(np.isfinite(lo), lo, hi - 2 * np.pi), np.where(np.isfinite(hi), hi, lo + 2 * np.pi)
    lo, hi = np.where(both, -np.pi, lo), np.where(both, np.pi, hi)
    mid, half = 0.5 * (lo + hi), np.minimum(0.5 * (hi - lo), np.pi)
    return mid - half + _halton(samples, n, seed) * (2 * half)


@dataclass(frozen=True)
class SpatialBracketMap:
    """Where the spatial chain can reorient its base with the joints returning, over sampled
    joint space.

    Attributes:
      theta: (k, n) the sampled configurations, rad.
      rank2, rank3: (k,) the vertical rank at depth 2 and 3 (:func:`vertical_rank`).
      sigma: (k,) sigma_3(F), rad / rad^2; kappa: (k,) sigma_3(F) / sigma_1(A), 1/rad (:func:`kappa`).
      n: joints; flat: every curvature F_ij is below the tolerance on every sample (with one
        joint there is no pair: flat everywhere, not only on the samples).
    """

    theta: np.ndarray
    rank2: np.ndarray
    rank3: np.ndarray
    sigma: np.ndarray
    kappa: np.ndarray
    n: int
    flat: bool

    @property
    def samples(self) -> int:
        return len(self.rank2)

    @property
    def reorientable(self) -> bool:
        """Some bracket leaves the base: the attitude is not a function of the joint angles."""
        return not self.flat

    @property
    def deficient_share(self) -> float:
        """The share of samples where the depth-2 rank is below 3."""
        return float((self.rank2 < VERTICAL).mean())

    @property
    def generating(self) -> bool:
        """Vertical rank 3 by depth 3 on every sample."""
        return bool((self.rank3 == VERTICAL).all())

    def report(self) -> dict:
        """A JSON block: ranks, shares, kappa in 1/rad, sigma in rad / rad^2."""
        stats = lambda x: {"min": float(x.min()), "median": float(np.median(x)), "max": float(x.max())}
        low = np.argsort(self.kappa)[:3]
        return {
            "fields": "joint motions at zero momentum on (theta, base attitude) and their Lie brackets",
            "joints": self.n, "pairs": len(pairs_of(self.n)), "samples": self.samples,
            "rank2_min": int(self.rank2.min()), "rank2_max": int(self.rank2.max()),
            "rank3_min": int(self.rank3.min()), "rank3_max": int(self.rank3.max()),
            "rank2_deficient_share": self.deficient_share,
            "flat": self.flat, "flat_everywhere": self.flat and not pairs_of(self.n),
            "reorientable": self.reorientable, "bracket_generating": self.generating,
            "kappa_per_rad": stats(self.kappa), "sigma_rad_per_rad2": stats(self.sigma),
            "weakest_joints_deg": [[round(float(np.degrees(x)), 4) for x in self.theta[i]] for i in low],
        }

    def summary(self) -> str:
        """One line of words."""
        head = f"{self.n}-joint chain, {self.samples} samples"
        if self.flat:
            where = "everywhere (no joint pair)" if not pairs_of(self.n) else "on every sample"
            return (f"{head}: flat connection {where}: the base attitude is a function of the joint angles, "
                    "no joint path chooses where it ends")
        full2 = 1.0 - self.deficient_share
        tail = ("vertical rank 3 by depth 3 on every sample: the base reorients with the joints returning "
                "(Chow-Rashevskii)" if self.generating else
                f"vertical rank by depth 3 down to {int(self.rank3.min())} on "
                f"{100 * float((self.rank3 < VERTICAL).mean()):.1f} % of samples")
        return (f"{head}: vertical rank 3 from the curvature alone on {100 * full2:.1f} % of samples "
                f"(min {int(self.rank2.min())}); {tail}; kappa median {float(np.median(self.kappa)):.3g}, "
                f"min {float(self.kappa.min()):.3g} per rad")


def spatial_bracket_map(chain: SpatialChain, samples: int = SAMPLES, ranges=None, seed: int = 0) -> SpatialBracketMap:
    """The vertical ranks, kappa and flatness over :func:`joint_samples` (``samples``,
    ``ranges``, ``seed``)."""
    theta = joint_samples(chain, samples, ranges, seed)
    A, dA = connection(chain, theta)
    F = _curvature(A, dA)
    rank3 = _ranks(chain, theta, A, dA, F, 3)
    rank2 = _rank(F, _scale(A, dA), RANK_RTOL)
    sigma, k = kappa(A, F)
    return SpatialBracketMap(theta=theta, rank2=rank2, rank3=rank3, sigma=sigma, kappa=k, n=chain.n,
                             flat=bool((rank2 == 0).all() and (rank3 == 0).all()))
