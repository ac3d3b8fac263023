"""Zero-momentum kinematics of the planar chain in the centre-of-mass frame.

- :func:`forward` is the map xi(theta, Psi0) = (x_e, y_e, Psi_e) of Eq. 27-28 (Eq. 1 for n links).
- :func:`jacobians` gives the generalized Jacobian J_g (Eq. 54) and the base coupling J_bm
  (Eq. 53) for any number of links, from the zero linear and angular momentum conditions
  (Eq. 50-52) written in the plane.

All functions broadcast over leading batch dimensions: ``theta`` is (..., n), ``psi0`` is (...).

Derivation used here (planar, inertial frame at the system centre of mass C_G):
every centroid is r_i = sum_k R(phi_k) w_ik with constant vectors w_ik (Eq. 42 with Eq. 58), so
the angular momentum about C_G is L = sum_l h_l phi_dot_l with
h_l = I_l + sum_i m_i r_i . (R(phi_l) w_il). With phi_dot = 1 Psi0_dot + T theta_dot
(T lower-triangular with the axis signs), L = 0 gives Psi0_dot = J_bm theta_dot (Eq. 53), and
xi_dot = A phi_dot with A's columns the rotated VM vectors gives J_g (Eq. 54).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.core.kind import MODES, ChainKind
from rsplan.planar.chain import Chain, VirtualManipulator, virtual_manipulator


@dataclass(frozen=True)
class Kinematics:
    """Precomputed constants of a chain for fast batched kinematics.

    Attributes:
      chain: the chain read from MJCF.
      vm: its Virtual Manipulator (Eq. 1).
      w: (n+1, n+1, 2) centroid i = sum_k R(phi_k) w[i, k] in the centre-of-mass frame.
      T: (n+1, n) d phi / d theta.
      hA, hB: (n+1, n+1) constants of the angular-momentum weights (see generalized_jacobian).
      kind: what differs between chains of this kind (rsplan.planar.kinds.ChainKind): how J_g is
        inverted, which planning rules apply. Chosen once per model by rsplan.planar.kinds.
      redundancy: how joint rates are resolved when J_g has a null space, "pinv" or
        "min_base_rotation" (rsplan.planar.redundancy); every integration of this kinematics
        (rsplan.planar.trajectory, rsplan.planar.attitude_search) uses it.
      avoid_limits: the null space also pushes joints away from their range ends
        (rsplan.planar.redundancy.limit_push).
    """

    chain: Chain
    vm: VirtualManipulator
    w: np.ndarray
    T: np.ndarray
    hA: np.ndarray
    hB: np.ndarray
    kind: ChainKind
    redundancy: str = "pinv"
    avoid_limits: bool = False

    @property
    def n(self) -> int:
        return self.chain.n


def kinematics_of(chain: Chain, kind: ChainKind, redundancy: str = "pinv", avoid_limits: bool = False) -> Kinematics:
    """The constants of ``chain`` for batched kinematics. Use :func:`rsplan.planar.kinds.make_kinematics`,
    which chooses the kind; this is the part that does not depend on it."""
    if redundancy not in MODES:
        raise ValueError(f"unknown redundancy resolution {redundancy!r}; expected one of {', '.join(MODES)}")
    n = chain.n
    l = chain.link_vectors
    # u[i, k]: centroid i relative to the base centroid, as a sum of body-frame vectors.
    u = np.zeros((n + 1, n + 1, 2))
    for i in range(1, n + 1):
        u[i, 0] = chain.b[0]
        for k in range(1, i):
            u[i, k] = l[k]
        u[i, i] = chain.a[i]
    ratios = chain.masses / chain.total_mass
    # Eq. 58: the base centroid sits at -sum_q (m_q/M) d_q from C_G.
    w = u - np.einsum("q,qkd->kd", ratios, u)[None, :, :]
    T = np.zeros((n + 1, n))
    for l_ in range(1, n + 1):
        T[l_, :l_] = chain.signs[:l_]
    # h_l = I_l + sum_k (hA[k, l] cos(phi_l - phi_k) + hB[k, l] sin(phi_l - phi_k)), see
    # generalized_jacobian: hA[k, l] = sum_i m_i w_ik . w_il, hB[k, l] = -sum_i m_i w_ik x w_il.
    m = chain.masses
    hA = np.einsum("i,ikd,ild->kl", m, w, w)
    hB = -np.einsum("i,ik,il->kl", m, w[..., 0], w[..., 1]) + np.einsum("i,ik,il->kl", m, w[..., 1], w[..., 0])
    return Kinematics(chain=chain, vm=virtual_manipulator(chain), w=w, T=T, hA=hA, hB=hB, kind=kind,
                      redundancy=redundancy, avoid_limits=avoid_limits)


def link_angles(kin: Kinematics, theta, psi0) -> np.ndarray:
    """(..., n+1) absolute body angles phi_k = Psi0 + beta_k + sum_{j<=k} s_j theta_j."""
    theta = np.asarray(theta, dtype=float)
    psi0 = np.asarray(psi0, dtype=float)
    return psi0[..., None] + kin.chain.beta + theta @ kin.T.T


def _rotate(vectors: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotate (k, 2) body-frame vectors by (..., k) angles -> (..., k, 2)."""
    c, s = np.cos(angles), np.sin(angles)
    x, y = vectors[..., 0], vectors[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


def wrap_angle(a):
    """Wrap to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def forward(kin: Kinematics, theta, psi0, *, wrap: bool = True) -> np.ndarray:
    """End-effector pose (x_e, y_e, Psi_e) in the centre-of-mass frame (Eq. 27-28).

    Args:
      theta: (..., n) joint angles, rad.
      psi0: (...) base attitude, rad.
      wrap: wrap Psi_e to [-pi, pi) (the RS convention); otherwise return the raw sum.
    Returns:
      (..., 3) array.
    """
    phi = link_angles(kin, theta, psi0)
    # Sum_k R(phi_k) v_k, the links added one after another: numpy's sum over that axis adds
    # them in the same order, so this is its answer bit for bit, without the (..., k, 2) stack
    # (half the time on the cross-check's 64000 poses).
    c, s = np.cos(phi), np.sin(phi)
    v = kin.vm.vectors
    px = c[..., 0] * v[0, 0] - s[..., 0] * v[0, 1]
    py = s[..., 0] * v[0, 0] + c[..., 0] * v[0, 1]
    for k in range(1, len(v)):
        px = px + (c[..., k] * v[k, 0] - s[..., k] * v[k, 1])
        py = py + (s[..., k] * v[k, 0] + c[..., k] * v[k, 1])
    psi_e = phi[..., -1] + kin.chain.ee_offset
    if wrap:
        psi_e = wrap_angle(psi_e)
    return np.stack([px, py, psi_e], axis=-1)


def centroids(kin: Kinematics, theta, psi0) -> np.ndarray:
    """(..., n+1, 2) every body's centroid in the centre-of-mass frame (Eq. 42, 58)."""
    phi = link_angles(kin, theta, psi0)
    return _rotate(kin.w, phi[..., None, :]).sum(axis=-2)


@dataclass(frozen=True)
class Jacobians:
    """Batched Jacobians at (theta, Psi0).

    Attributes:
      Jg: (..., 3, n) generalized Jacobian: xi_dot = Jg theta_dot (Eq. 54), rows x, y, Psi_e.
      Jbm_psi: (..., n) base attitude coupling: Psi0_dot = Jbm_psi . theta_dot (Eq. 53).
      Jbm_v: (..., 2, n) base centroid velocity coupling: v0 = Jbm_v theta_dot (Eq. 53).
      J_psi: (..., 3) d xi / d Psi0 at fixed theta.
      J_theta: (..., 3, n) d xi / d theta at fixed Psi0.
    """

    Jg: np.ndarray
    Jbm_psi: np.ndarray
    Jbm_v: np.ndarray
    J_psi: np.ndarray
    J_theta: np.ndarray


def jacobians(kin: Kinematics, theta, psi0) -> Jacobians:
    """Generalized Jacobian and base coupling for zero momentum (Eq. 49-54), batched."""
    chain = kin.chain
    phi = link_angles(kin, theta, psi0)  # (..., n+1)
    V = _rotate(kin.w, phi[..., None, :])  # (..., i, k, 2)
    r = V.sum(axis=-2)  # (..., i, 2)
    # h_l = I_l + sum_i m_i r_i . V[i, l]
    h = chain.inertias + np.einsum("i,...id,...ild->...l", chain.masses, r, V)
    H_psi = h.sum(axis=-1)
    H_theta = h @ kin.T  # (..., n)
    Jbm_psi = -H_theta / H_psi[..., None]
    # xi_dot = A phi_dot; columns: S R(phi_k) vm_k for the position, and e_n for Psi_e.
    P = _rotate(kin.vm.vectors, phi)  # (..., k, 2)
    n = chain.n
    A = np.zeros(phi.shape[:-1] + (3, n + 1))
    A[..., 0, :] = -P[..., 1]
    A[..., 1, :] = P[..., 0]
    A[..., 2, n] = 1.0
    J_psi = A.sum(axis=-1)
    J_theta = A @ kin.T
    Jg = J_theta + J_psi[..., :, None] * Jbm_psi[..., None, :]
    # Base centroid velocity: r_0_dot = sum_k phi_dot_k S V[0, k].
    V0 = V[..., 0, :, :]  # (..., k, 2)
    S0 = np.stack([-V0[..., 1], V0[..., 0]], axis=-2)  # (..., 2, k)
    dphi = kin.T + np.ones((n + 1, 1)) * Jbm_psi[..., None, :]  # (..., k, n)
    Jbm_v = S0 @ dphi
    return Jacobians(Jg=Jg, Jbm_psi=Jbm_psi, Jbm_v=Jbm_v, J_psi=J_psi, J_theta=J_theta)


def generalized_jacobian(kin: Kinematics, theta, psi0) -> tuple[np.ndarray, np.ndarray]:
    """(J_g (..., 3, n), J_bm_psi (..., n)) as in :func:`jacobians`, in fewer operations.

    The angular-momentum weights h_l = I_l + sum_i m_i r_i . V_il of :func:`jacobians` are
    written with the constant matrices of :func:`kinematics_of`: since
    (R(phi_k) u) . (R(phi_l) v) = cos(phi_l - phi_k) u . v - sin(phi_l - phi_k) u x v,
    h_l = I_l + sum_k (hA[k, l] cos(phi_l - phi_k) + hB[k, l] sin(phi_l - phi_k)), which depends on
    theta only (a turn of the whole system changes no h_l). For the grid-wide checks of
    :mod:`rsplan.planar.constraints`, where :func:`jacobians` is the slow part.
    """
    chain = kin.chain
    n = chain.n
    phi = link_angles(kin, theta, psi0)  # (..., n+1)
    # With c_k = cos phi_k, s_k = sin phi_k the angle-difference formulas give
    # h = I + c * (c hA - s hB) + s * (s hA + c hB) (matrix products over k).
    c, s = np.cos(phi), np.sin(phi)
    h = chain.inertias + c * (c @ kin.hA - s @ kin.hB) + s * (s @ kin.hA + c @ kin.hB)
    Jbm_psi = -(h @ kin.T) / h.sum(axis=-1)[..., None]
    v = kin.vm.vectors
    px = c * v[:, 0] - s * v[:, 1]  # the rotated VM vectors (..., k)
    py = s * v[:, 0] + c * v[:, 1]
    # d p_e / d theta_j = s_j sum_{k >= j} S R(phi_k) vm_k and d p_e / d Psi0 = the sum over all k;
    # d Psi_e / d theta_j = s_j and d Psi_e / d Psi0 = 1.
    tx = np.cumsum(px[..., ::-1], axis=-1)[..., ::-1]
    ty = np.cumsum(py[..., ::-1], axis=-1)[..., ::-1]
    Jg = np.empty(phi.shape[:-1] + (3, n))
    Jg[..., 0, :] = -ty[..., 1:] * chain.signs - ty[..., :1] * Jbm_psi
    Jg[..., 1, :] = tx[..., 1:] * chain.signs + tx[..., :1] * Jbm_psi
    Jg[..., 2, :] = chain.signs + Jbm_psi
    return Jg, Jbm_psi


def theta_jacobian(kin: Kinematics, theta, psi0) -> np.ndarray:
    """(..., 3, n) d xi / d theta at fixed Psi0 (the J_theta of :func:`jacobians`), in fewer
    operations: d p_e / d theta_j = s_j sum_{k >= j} S R(phi_k) vm_k, d Psi_e / d theta_j = s_j."""
    chain = kin.chain
    phi = link_angles(kin, theta, psi0)
    c, s = np.cos(phi), np.sin(phi)
    v = kin.vm.vectors
    tx = np.cumsum((c * v[:, 0] - s * v[:, 1])[..., ::-1], axis=-1)[..., ::-1]
    ty = np.cumsum((s * v[:, 0] + c * v[:, 1])[..., ::-1], axis=-1)[..., ::-1]
    J = np.empty(phi.shape[:-1] + (3, chain.n))
    J[..., 0, :] = -ty[..., 1:] * chain.signs
    J[..., 1, :] = tx[..., 1:] * chain.signs
    J[..., 2, :] = chain.signs
    return J


def smallest_singular_value(J) -> np.ndarray:
    """Smallest singular value of (..., 3, n) matrices, in closed form for n >= 3 (by SVD for
    n < 3, where J J^T is singular and its smallest eigenvalue is not sigma_min).

    sigma_min^2 is the smallest eigenvalue of the symmetric 3x3 G = J J^T, from the
    trigonometric solution of its characteristic cubic (eigenvalues 2 sqrt(p/3) cos(...) +
    tr G / 3). Absolute error about 1e-15 times the largest eigenvalue: far below the margins
    it is compared with. Batched; numpy's SVD is ~10x slower on 3x3 stacks.
    """
    J = np.asarray(J, dtype=float)
    if J.shape[-1] < J.shape[-2]:
        return np.linalg.svd(J, compute_uv=False)[..., -1]
    G = J @ np.swapaxes(J, -1, -2)
    q = np.trace(G, axis1=-2, axis2=-1) / 3.0
    a, b, c = G[..., 0, 0] - q, G[..., 1, 1] - q, G[..., 2, 2] - q
    d, e, f = G[..., 0, 1], G[..., 0, 2], G[..., 1, 2]
    p2 = (a * a + b * b + c * c + 2.0 * (d * d + e * e + f * f)) / 6.0
    p = np.sqrt(p2)
    det = a * (b * c - f * f) - d * (d * c - f * e) + e * (d * f - b * e)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(p > 0, det / (2.0 * p2 * p), 0.0)
    ang = np.arccos(np.clip(r, -1.0, 1.0)) / 3.0
    lam_min = q + 2.0 * p * np.cos(ang + 2.0 * np.pi / 3.0)
    return np.sqrt(np.maximum(lam_min, 0.0))


def angular_momentum_inertia(kin: Kinematics, theta, psi0):
    """(H_psi, H_theta): L = H_psi Psi0_dot + H_theta . theta_dot about C_G (Eq. 51), batched."""
    chain = kin.chain
    phi = link_angles(kin, theta, psi0)
    V = _rotate(kin.w, phi[..., None, :])
    r = V.sum(axis=-2)
    h = chain.inertias + np.einsum("i,...id,...ild->...l", chain.masses, r, V)
    return h.sum(axis=-1), h @ kin.T
