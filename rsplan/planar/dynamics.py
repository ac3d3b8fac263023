"""Joint-space dynamics of the free-floating planar chain at zero momentum (Eq. 50-52).

With the inertial frame at the system's centre of mass (zero linear momentum keeps it fixed),
every centroid is r_i = sum_k R(phi_k) w_ik (rsplan.planar.kinematics), so the kinetic energy is
T = 1/2 phi_dot^T H phi_dot with

    H_kl = hA_kl cos(phi_l - phi_k) + hB_kl sin(phi_l - phi_k) + delta_kl I_k

(the constants hA, hB of rsplan.planar.kinematics). With phi_dot = 1 Psi0_dot + T theta_dot the base
attitude is cyclic and its momentum, the angular momentum, is zero; Routh's reduction then
leaves the joint-space Lagrangian R = 1/2 theta_dot^T M~ theta_dot with

    M~ = T^T H T - (T^T H 1)(1^T H T) / (1^T H 1),

and the joint torques of a motion are tau = M~ theta_dd + c~, c~_k = sum_ij (dM~_ki/dtheta_j -
1/2 dM~_ij/dtheta_k) theta_dot_i theta_dot_j (the derivatives by central differences). This is
the free-base joint-space dynamics the sim's controller takes from MuJoCo's mass matrix
(sim.physics.control.reduced_dynamics), derived here from the chain alone, for the timing law that
respects torque limits (rsplan.planar.toppra); tests/unit/planar/test_dynamics.py checks the two agree.
"""
from __future__ import annotations

import numpy as np

from rsplan.planar.kinematics import Kinematics, link_angles

FD_STEP = 1e-6  # rad, central differences of M~


def _H(kin: Kinematics, theta) -> np.ndarray:
    """(..., n+1, n+1) the kinetic-energy matrix over the absolute body angles."""
    phi = link_angles(kin, theta, np.zeros(np.shape(theta)[:-1]))
    d = phi[..., None, :] - phi[..., :, None]  # phi_l - phi_k
    H = kin.hA * np.cos(d) + kin.hB * np.sin(d)
    return H + np.diag(kin.chain.inertias)


def mass_matrix(kin: Kinematics, theta) -> np.ndarray:
    """(..., n, n) M~(theta), kg m^2: the joint-space inertia of the free-floating chain."""
    H = _H(kin, theta)
    T = kin.T
    one = np.ones(len(T))
    HT = H @ T  # (..., n+1, n)
    TtHT = T.T @ HT
    b = one @ HT  # (..., n): 1^T H T
    a = np.einsum("k,...kl,l->...", one, H, one)
    return TtHT - b[..., :, None] * b[..., None, :] / a[..., None, None]


def bias(kin: Kinematics, theta, theta_dot) -> np.ndarray:
    """(..., n) c~(theta, theta_dot), N m: the Coriolis and centrifugal torques."""
    theta = np.asarray(theta, dtype=float)
    qd = np.asarray(theta_dot, dtype=float)
    n = theta.shape[-1]
    eye = np.eye(n) * FD_STEP
    dM = np.stack([(mass_matrix(kin, theta + eye[j]) - mass_matrix(kin, theta - eye[j])) / (2 * FD_STEP)
                   for j in range(n)], axis=-1)  # (..., k, i, j): dM_ki / dtheta_j
    term1 = np.einsum("...kij,...i,...j->...k", dM, qd, qd)
    term2 = 0.5 * np.einsum("...ijk,...i,...j->...k", dM, qd, qd)
    return term1 - term2


def inverse_dynamics(kin: Kinematics, theta, theta_dot, theta_dd) -> np.ndarray:
    """(..., n) joint torques tau = M~ theta_dd + c~, N m."""
    M = mass_matrix(kin, theta)
    return (M @ np.asarray(theta_dd, dtype=float)[..., None])[..., 0] + bias(kin, theta, theta_dot)
