"""Joint rates for a task-space rate: Eq. 55, and the choice a redundant chain leaves open.

For n = 3 joints J_g (3 x 3) is square and theta_dot = J_g^-1 xi_dot (Eq. 55). For n > 3 every
theta_dot = theta_dot_p + N z with theta_dot_p = J_g^+ xi_dot (the Moore-Penrose
pseudo-inverse, the smallest joint rate) and N z in the null space of J_g moves the end-effector
alike. Two resolutions (``[timing] redundancy`` in the task file):

- ``"pinv"`` (default): z = 0, the pseudo-inverse alone.
- ``"min_base_rotation"``: in the spirit of the reaction null space (Yoshida, Nenchev), the
  null-space motion that cancels the base rotation the pseudo-inverse would cause. With
  c = J_bm_psi (Psi0_dot = c . theta_dot, Eq. 53) and the null-space projector
  P = I - J_g^+ J_g, it minimises

      (c . theta_dot)^2 + mu^2 |theta_dot - theta_dot_p|^2   subject to  J_g theta_dot = xi_dot,

  whose solution is theta_dot = theta_dot_p - P c (c . theta_dot_p) / (c^T P c + mu^2). The base
  rate drops by the factor mu^2 / (c^T P c + mu^2): to almost zero where the null space can turn
  the base (c^T P c >> mu^2), and smoothly less where it cannot (c^T P c -> 0, an algorithmic
  singularity of the plain "cancel the base rotation" rule, where its joint rates blow up). The
  damping is relative, mu = NULL_DAMPING |c|, so the extra joint rate stays below
  |theta_dot_p| / (2 NULL_DAMPING) whatever the chain's scale. J_g theta_dot = xi_dot holds
  exactly either way, and theta_dot stays linear in xi_dot, so the system stays driftless
  (rsplan.drift: the timing law still cannot steer the base).

For n = 3 both modes are Eq. 55 itself (there is no null space). Which formula a chain uses is
its kind's choice (rsplan.chains): the functions here take arrays, not chains.
"""
from __future__ import annotations

import numpy as np

from .kinematics import MODES, Kinematics, generalized_jacobian

NULL_DAMPING = 0.05  # mu / |J_bm_psi|

__all__ = ["MODES", "NULL_DAMPING", "inverse_rates", "joint_rates", "pinv_rates"]


def inverse_rates(Jg, xi_dot) -> np.ndarray:
    """theta_dot = J_g^-1 xi_dot for square J_g (..., n, n) (Eq. 55)."""
    return np.linalg.solve(Jg, np.asarray(xi_dot, dtype=float)[..., None])[..., 0]


def pinv_rates(Jg, Jbm_psi, xi_dot, mode: str) -> np.ndarray:
    """theta_dot for a J_g (..., 3, n) with a null space: the pseudo-inverse, plus for
    "min_base_rotation" the damped null-space term of the module docstring."""
    xi_dot = np.asarray(xi_dot, dtype=float)
    pinv = np.linalg.pinv(Jg)
    theta_dot = (pinv @ xi_dot[..., None])[..., 0]
    if mode == "min_base_rotation":
        c = Jbm_psi
        P = np.eye(Jg.shape[-1]) - pinv @ Jg
        Pc = (P @ c[..., None])[..., 0]
        cPc = np.sum(c * Pc, axis=-1)
        mu2 = (NULL_DAMPING ** 2) * np.sum(c * c, axis=-1)
        r = np.sum(c * theta_dot, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            k = np.where(cPc + mu2 > 0, r / (cPc + mu2), 0.0)
        theta_dot = theta_dot - Pc * k[..., None]
    return theta_dot


def joint_rates(kin: Kinematics, theta, psi0, xi_dot, mode: str | None = None, *, with_sigma: bool = True):
    """(theta_dot, Psi0_dot, sigma_min(J_g)) for task rates xi_dot at (theta, psi0), batched.

    The chain's kind (``kin.kind``) says how J_g is inverted; ``mode`` ("pinv" or
    "min_base_rotation", default ``kin.redundancy``) how a null space is used. With
    ``with_sigma=False`` the singular value is skipped (None), for callers that do not need it.
    """
    mode = kin.redundancy if mode is None else mode
    if mode not in MODES:
        raise ValueError(f"unknown redundancy resolution {mode!r}; expected one of {', '.join(MODES)}")
    Jg, Jbm_psi = generalized_jacobian(kin, theta, psi0)
    theta_dot = kin.kind.rates(Jg, Jbm_psi, xi_dot, mode)
    sigma = np.linalg.svd(Jg, compute_uv=False)[..., -1] if with_sigma else None
    psi_dot = np.sum(Jbm_psi * theta_dot, axis=-1)
    return theta_dot, psi_dot, sigma
