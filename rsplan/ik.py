"""Closed-form inverse kinematics of a 3-joint chain at a given base attitude (Eq. 1, 27-28).

With zero momentum the end-effector pose is that of the Virtual Manipulator,
p_e = R(Psi0) b^_0 + sum_k R(phi_k) l^_k and Psi_e = phi_n + delta. For a pose and a base
attitude Psi0, phi_n = Psi_e - delta fixes the last VM link, so the wrist W = p_e - R(phi_n) l^_n
and the base vector B = R(Psi0) b^_0 are known, and for n = 3 the two middle VM links must
reach D = W - B: a planar two-link problem with two solutions (law of cosines), the elbow
branches. The branch is the sign of sin(alpha_2 - alpha_1), alpha_k the inertial angle of VM
link k; it depends on theta_2 only, and it changes only where the two middle links line up,
|D| = L1 + L2 or |L1 - L2|, the boundary of the annulus of :mod:`rsplan.attitude`. A path that
stays strictly inside PGRS (margin > 0 for every Psi0 of the practical range) therefore keeps
the branch it starts on.

Joint angles come back in [-pi, pi); all batched over leading dimensions.
"""
from __future__ import annotations

import numpy as np

from .errors import PlanningError
from .kinematics import Kinematics, wrap_angle


def _vm_angles(kin: Kinematics) -> np.ndarray:
    """gamma_k: angle of VM vector k in body k's frame, rad."""
    v = kin.vm.vectors
    return np.arctan2(v[:, 1], v[:, 0])


def elbow_of(kin: Kinematics, theta) -> np.ndarray:
    """The elbow branch (+1 or -1; 0 exactly aligned) of configurations theta (..., 3)."""
    _require3(kin)
    ch = kin.chain
    g = _vm_angles(kin)
    theta = np.asarray(theta, dtype=float)
    rel = (ch.beta[2] - ch.beta[1]) + ch.signs[1] * theta[..., 1] + g[2] - g[1]
    return np.sign(np.sin(rel))


def _require3(kin: Kinematics):
    if kin.n != 3:
        raise PlanningError(f"closed-form inverse kinematics needs 3 joints, the chain has {kin.n}")


def ik3(kin: Kinematics, poses, psi0, elbow) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles (..., 3) that put the end-effector at ``poses`` (..., 3) with base attitude
    ``psi0`` (...) on elbow branch ``elbow`` (+1 or -1, broadcast), and a boolean mask of the
    poses that are reachable there (|cos| <= 1; elsewhere the angles are those of the nearest
    aligned configuration)."""
    _require3(kin)
    ch, vm = kin.chain, kin.vm
    poses = np.asarray(poses, dtype=float)
    psi0 = np.asarray(psi0, dtype=float)
    g = _vm_angles(kin)
    L1, L2 = vm.lengths[1], vm.lengths[2]
    phi3 = poses[..., 2] - ch.ee_offset
    c3, s3 = np.cos(phi3), np.sin(phi3)
    last = vm.vectors[3]
    c0, s0 = np.cos(psi0), np.sin(psi0)
    b = vm.vectors[0]
    dx = poses[..., 0] - (c3 * last[0] - s3 * last[1]) - (c0 * b[0] - s0 * b[1])
    dy = poses[..., 1] - (s3 * last[0] + c3 * last[1]) - (s0 * b[0] + c0 * b[1])
    cosq = (dx * dx + dy * dy - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
    ok = np.abs(cosq) <= 1.0 + 1e-12
    q = np.asarray(elbow, dtype=float) * np.arccos(np.clip(cosq, -1.0, 1.0))  # alpha_2 - alpha_1
    a1 = np.arctan2(dy, dx) - np.arctan2(L2 * np.sin(q), L1 + L2 * np.cos(q))
    a2 = a1 + q
    # phi_k - beta_k = Psi0 + sum_{j <= k} s_j theta_j
    u0 = psi0
    u1 = a1 - g[1] - ch.beta[1]
    u2 = a2 - g[2] - ch.beta[2]
    u3 = phi3 - ch.beta[3]
    th = np.stack([u1 - u0, u2 - u1, u3 - u2], axis=-1) * ch.signs
    th = wrap_angle(th)
    return th, np.broadcast_to(ok, th.shape[:-1])
