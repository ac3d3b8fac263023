"""Joint rates for a task-space rate: Eq. 55, and the choice a redundant chain leaves open.

For n = 3 joints J_g (3 x 3) is square and theta_dot = J_g^-1 xi_dot (Eq. 55). For n > 3 every
theta_dot = theta_dot_p + N z with theta_dot_p = J_g^+ xi_dot (the Moore-Penrose
pseudo-inverse, the smallest joint rate) and N z in the null space of J_g moves the end-effector
alike. Two resolutions (``[timing] redundancy`` in the task file):

- ``"pinv"``: z = 0, the pseudo-inverse alone.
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
  (rsplan.planar.drift: the timing law still cannot steer the base).

- ``"auto"`` (the default): ``"min_base_rotation"`` for a chain with a null space (the base held
  steadiest), Eq. 55 without one.

**Joint limits** (``[timing] avoid_joint_limits``, on by default; it acts only on a redundant
chain with limited joints): a second null-space term pushes each joint away from the end of its
range it is near. A joint is pushed once it is in the outer quarter of its half-range, with the
activation a_k = (|theta_k - mid_k| / half_k - 3/4) / (1/4) clipped to [0, 1], along
g_k = -sign(theta_k - mid_k) a_k^2; the null-space rate asked for is
y_H = LIMIT_GAIN / L |xi_dot|_L P g (L the Virtual Manipulator's reach, |xi_dot|_L the task rate
with Psi_e scaled by L), and with w = max_k a_k the base-rotation term yields to it as the
joints near their ends:

    theta_dot = theta_dot_p + y_H - (1 - w) P c (c . (theta_dot_p + y_H)) / (c^T P c + mu^2).

Both terms are homogeneous of degree one in xi_dot (the joint path does not depend on how fast
it is travelled), so the system stays driftless. With a one-dimensional null space (4 joints) the
two terms share one direction: near a limit the limit wins, elsewhere the base.

For n = 3 every mode is Eq. 55 itself (there is no null space). Which formula a chain uses is
its kind's choice (rsplan.planar.kinds): the functions here take arrays, not chains.
"""
from __future__ import annotations

import math

import numpy as np

from rsplan.core.joint_limits import LIMIT_GAIN, LIMIT_ZONE, limit_push  # noqa: F401
from rsplan.planar import edge_kernel
from rsplan.planar.kinematics import MODES, Kinematics, generalized_jacobian

NULL_DAMPING = 0.05  # mu / |J_bm_psi|

__all__ = ["MODES", "NULL_DAMPING", "inverse_rates", "joint_rates", "kernel_constants", "limit_push", "pinv_rates"]


def inverse_rates(Jg, xi_dot) -> np.ndarray:
    """theta_dot = J_g^-1 xi_dot for square J_g (..., n, n) (Eq. 55)."""
    return np.linalg.solve(Jg, np.asarray(xi_dot, dtype=float)[..., None])[..., 0]


def right_inverse(J) -> np.ndarray:
    """The Moore-Penrose pseudo-inverse of (..., 3, n) matrices, n >= 3: J^T (J J^T)^-1 where J
    has full row rank (a 3 x 3 inverse, several times faster than an SVD of each), the SVD
    pseudo-inverse where J J^T is numerically singular."""
    J = np.asarray(J, dtype=float)
    G = J @ np.swapaxes(J, -1, -2)
    scale = np.trace(G, axis1=-2, axis2=-1)
    det = np.linalg.det(G)
    good = np.abs(det) > 1e-12 * np.maximum(scale, 1e-300) ** 3
    if np.all(good):
        return np.swapaxes(J, -1, -2) @ np.linalg.inv(G)
    out = np.linalg.pinv(J)
    if np.any(good):
        out[good] = np.swapaxes(J[good], -1, -2) @ np.linalg.inv(G[good])
    return out


def pinv_rates(Jg, Jbm_psi, xi_dot, mode: str, push=None) -> np.ndarray:
    """theta_dot for a J_g (..., 3, n) with a null space: the pseudo-inverse, plus for
    "min_base_rotation" the damped null-space term of the module docstring, and with ``push``
    = (g, w, L) the joint-limit term (g, w from :func:`limit_push`; L the reach, m)."""
    xi_dot = np.asarray(xi_dot, dtype=float)
    pinv = right_inverse(Jg)
    theta_dot = (pinv @ xi_dot[..., None])[..., 0]
    if mode != "min_base_rotation" and push is None:
        return theta_dot
    P = np.eye(Jg.shape[-1]) - pinv @ Jg
    w = 0.0
    if push is not None:
        g, w, reach = push
        speed = np.sqrt(xi_dot[..., 0] ** 2 + xi_dot[..., 1] ** 2 + (reach * xi_dot[..., 2]) ** 2)
        theta_dot = theta_dot + (P @ g[..., None])[..., 0] * (LIMIT_GAIN / reach * speed)[..., None]
    if mode == "min_base_rotation":
        c = Jbm_psi
        Pc = (P @ c[..., None])[..., 0]
        cPc = np.sum(c * Pc, axis=-1)
        mu2 = (NULL_DAMPING ** 2) * np.sum(c * c, axis=-1)
        r = np.sum(c * theta_dot, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            k = np.where(cPc + mu2 > 0, r / (cPc + mu2), 0.0) * (1.0 - w)
        theta_dot = theta_dot - Pc * k[..., None]
    return theta_dot


_CONSTANTS: dict = {}


def kernel_constants(kin: Kinematics) -> tuple:
    """The kernel's constants of ``kin`` (rsplan.planar.edge_kernel.constants), computed once per chain."""
    key = id(kin)
    hit = _CONSTANTS.get(key)
    if hit is None or hit[0] is not kin:
        if len(_CONSTANTS) > 64:
            _CONSTANTS.clear()
        hit = (kin, edge_kernel.constants(kin, kin.kind.edge_kernel, NULL_DAMPING, LIMIT_ZONE, LIMIT_GAIN))
        _CONSTANTS[key] = hit
    return hit[1]


_SCALARS: dict = {}


def _scalars(kin: Kinematics) -> tuple:
    """``kin``'s constants as Python floats (:func:`square_rates_one`), computed once per chain."""
    hit = _SCALARS.get(id(kin))
    if hit is None or hit[0] is not kin:
        if len(_SCALARS) > 64:
            _SCALARS.clear()
        c = kin.chain
        hit = (kin, (c.beta.tolist(), kin.T.tolist(), c.signs.tolist(), c.inertias.tolist(), kin.hA.tolist(),
                     kin.hB.tolist(), kin.vm.vectors.tolist()))
        _SCALARS[id(kin)] = hit
    return hit[1]


def square_rates_one(kin: Kinematics, theta, psi0: float, xi_dot) -> tuple[list, float, float]:
    """(theta_dot, Psi0_dot, a lower bound of sigma_min(J_g)) at one state of a chain with a
    square J_g (Eq. 55: theta_dot = J_g^-1 xi_dot, J_g as rsplan.planar.kinematics.generalized_jacobian
    writes it), in Python floats: the exact integrator's right-hand side, a few times faster than
    the batched numpy code at one state. The bound is 2 |det J_g| / |J_g|_F^2 (sigma_1 sigma_2
    <= |J_g|_F^2 / 2); the caller asks for the exact sigma_min only where it falls low."""
    beta, T, signs, inertias, hA, hB, v = _scalars(kin)
    th = [float(x) for x in theta]
    n = len(th)
    phi = [psi0 + beta[k] + sum(T[k][j] * th[j] for j in range(n)) for k in range(n + 1)]
    c = [math.cos(a) for a in phi]
    s = [math.sin(a) for a in phi]
    m = n + 1
    h = [inertias[l] + c[l] * sum(c[k] * hA[k][l] - s[k] * hB[k][l] for k in range(m))
         + s[l] * sum(s[k] * hA[k][l] + c[k] * hB[k][l] for k in range(m)) for l in range(m)]
    total = sum(h)
    jbm = [-sum(h[k] * T[k][j] for k in range(m)) / total for j in range(n)]
    tx, ty, ax, ay = [0.0] * m, [0.0] * m, 0.0, 0.0
    for k in range(m - 1, -1, -1):
        ax += c[k] * v[k][0] - s[k] * v[k][1]
        ay += s[k] * v[k][0] + c[k] * v[k][1]
        tx[k], ty[k] = ax, ay
    J = [[-ty[j + 1] * signs[j] - ty[0] * jbm[j] for j in range(n)],
         [tx[j + 1] * signs[j] + tx[0] * jbm[j] for j in range(n)],
         [signs[j] + jbm[j] for j in range(n)]]
    (a, b, cc), (d, e, f), (g, hh, i) = J
    A, B, C = e * i - f * hh, f * g - d * i, d * hh - e * g
    det = a * A + b * B + cc * C
    if det == 0.0:  # exactly singular: no rates, the bound 0 (the caller's exact check decides)
        return [math.nan] * n, math.nan, 0.0
    x0, x1, x2 = (float(z) for z in xi_dot)
    td = [(A * x0 + (cc * hh - b * i) * x1 + (b * f - cc * e) * x2) / det,
          (B * x0 + (a * i - cc * g) * x1 + (cc * d - a * f) * x2) / det,
          (C * x0 + (b * g - a * hh) * x1 + (a * e - b * d) * x2) / det]
    frob = sum(x * x for row in J for x in row)
    return td, sum(jbm[j] * td[j] for j in range(n)), 2.0 * abs(det) / frob


def joint_rates(kin: Kinematics, theta, psi0, xi_dot, mode: str | None = None, *, with_sigma: bool = True):
    """(theta_dot, Psi0_dot, sigma_min(J_g)) for task rates xi_dot at (theta, psi0), batched.

    The chain's kind (``kin.kind``) says how J_g is inverted; ``mode`` ("pinv" or
    "min_base_rotation", default ``kin.redundancy``) how a null space is used. With
    ``with_sigma=False`` the singular value is skipped (None), for callers that do not need it.

    One state (the exact integrator's right-hand side) runs this numpy code too, not the
    compiled kernel (rsplan.planar.edge_kernel.joint_rates_one, ~10 us against ~70 us here): a
    plan that needs no kernel otherwise then never loads numba (0.5 s), and the integrated
    trajectory does not depend on whether some other plan in the process loaded it.
    """
    mode = kin.redundancy if mode is None else mode
    if mode not in MODES:
        raise ValueError(f"unknown redundancy resolution {mode!r}; expected one of {', '.join(MODES)}")
    Jg, Jbm_psi = generalized_jacobian(kin, theta, psi0)
    push = None
    if kin.avoid_limits:
        g, w = limit_push(theta, kin.chain.joint_ranges)
        push = (g, w, float(kin.vm.lengths.sum()))
    theta_dot = kin.kind.rates(Jg, Jbm_psi, xi_dot, mode, push)
    sigma = np.linalg.svd(Jg, compute_uv=False)[..., -1] if with_sigma else None
    psi_dot = np.sum(Jbm_psi * theta_dot, axis=-1)
    return theta_dot, psi_dot, sigma
