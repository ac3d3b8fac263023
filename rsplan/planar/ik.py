"""Closed-form inverse kinematics at a given base attitude (Eq. 1, 27-28).

With zero momentum the end-effector pose is that of the Virtual Manipulator,
p_e = R(Psi0) b^_0 + sum_k R(phi_k) l^_k and Psi_e = phi_n + delta. For a pose and a base
attitude Psi0, phi_n = Psi_e - delta fixes the last VM link, so the wrist W = p_e - R(phi_n) l^_n
and the base vector B = R(Psi0) b^_0 are known. Given the first n - 3 joints (none for the
paper's 3-joint arm), the VM links n - 2 and n - 1 must reach what is left of W - B: a planar
two-link problem with two solutions (law of cosines), the elbow branches.

The branch is the sign of sin(alpha_{n-1} - alpha_{n-2}), alpha_k the inertial angle of VM link
k; it depends on theta_{n-1} only, and for 3 joints it changes only where the two middle links
line up, |D| = L1 + L2 or |L1 - L2|, the boundary of the annulus of :mod:`rsplan.planar.attitude`. A
path that stays strictly inside PGRS (margin > 0 for every Psi0 of the practical range)
therefore keeps the branch it starts on.

Joint angles come back in [-pi, pi); all batched over leading dimensions.
"""
from __future__ import annotations

import numpy as np

from rsplan.planar.kinematics import Kinematics, wrap_angle


def vm_angles(kin: Kinematics) -> np.ndarray:
    """(n+1,) gamma_k: angle of VM vector k in body k's frame, rad."""
    v = kin.vm.vectors
    return np.arctan2(v[:, 1], v[:, 0])


def elbow_of(kin: Kinematics, theta) -> np.ndarray:
    """The elbow branch (+1 or -1; 0 exactly aligned) of configurations theta (..., n): the sign
    of the turn from VM link n - 2 to VM link n - 1."""
    ch = kin.chain
    i, j = kin.n - 2, kin.n - 1
    g = vm_angles(kin)
    theta = np.asarray(theta, dtype=float)
    rel = (ch.beta[j] - ch.beta[i]) + ch.signs[j - 1] * theta[..., j - 1] + g[j] - g[i]
    return np.sign(np.sin(rel))


def ik_with_prefix(kin: Kinematics, poses, psi0, prefix, elbow) -> tuple[np.ndarray, np.ndarray]:
    """Configurations for poses (..., 3) at base attitudes psi0 (...) whose first n - 3 joints
    are ``prefix`` (..., n - 3): joints n - 2 and n - 1 in closed form on elbow branch ``elbow``
    (+1 / -1, broadcast), joint n from Psi_e. Returns (theta (..., n) in [-pi, pi), reachable
    (...)): reachable where |cos| <= 1; elsewhere the angles are those of the nearest aligned
    configuration."""
    ch, vm = kin.chain, kin.vm
    n = kin.n
    poses = np.asarray(poses, dtype=float)
    psi0 = np.asarray(psi0, dtype=float)
    prefix = np.asarray(prefix, dtype=float)
    shape = np.broadcast_shapes(poses.shape[:-1], psi0.shape, prefix.shape[:-1])
    poses = np.broadcast_to(poses, shape + (3,))
    psi0 = np.broadcast_to(psi0, shape)
    prefix = np.broadcast_to(prefix, shape + (n - 3,))
    g = vm_angles(kin)
    v = vm.vectors
    phin = poses[..., 2] - ch.ee_offset
    c, s = np.cos(phin), np.sin(phin)
    dx = poses[..., 0] - (c * v[n, 0] - s * v[n, 1])
    dy = poses[..., 1] - (s * v[n, 0] + c * v[n, 1])
    c0, s0 = np.cos(psi0), np.sin(psi0)
    dx = dx - (c0 * v[0, 0] - s0 * v[0, 1])
    dy = dy - (s0 * v[0, 0] + c0 * v[0, 1])
    u = [psi0]  # u_k = phi_k - beta_k = Psi0 + sum_{j <= k} s_j theta_j
    for k in range(1, n - 2):
        u.append(u[-1] + ch.signs[k - 1] * prefix[..., k - 1])
        phi = u[-1] + ch.beta[k]
        ck, sk = np.cos(phi), np.sin(phi)
        dx = dx - (ck * v[k, 0] - sk * v[k, 1])
        dy = dy - (sk * v[k, 0] + ck * v[k, 1])
    i, j = n - 2, n - 1
    L1, L2 = vm.lengths[i], vm.lengths[j]
    cosq = (dx * dx + dy * dy - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
    ok = np.abs(cosq) <= 1.0 + 1e-12
    q = np.asarray(elbow, dtype=float) * np.arccos(np.clip(cosq, -1.0, 1.0))  # alpha_j - alpha_i
    a1 = np.arctan2(dy, dx) - np.arctan2(L2 * np.sin(q), L1 + L2 * np.cos(q))
    a2 = a1 + q
    u.append(a1 - g[i] - ch.beta[i])
    u.append(a2 - g[j] - ch.beta[j])
    u.append(phin - ch.beta[n])
    U = np.stack(u, axis=-1)
    th = np.diff(U, axis=-1) * ch.signs
    return wrap_angle(th), ok


def ik3(kin: Kinematics, poses, psi0, elbow) -> tuple[np.ndarray, np.ndarray]:
    """:func:`ik_with_prefix` with no sampled joint: the complete inverse of a 3-joint chain at a
    base attitude, on elbow branch ``elbow``."""
    poses = np.asarray(poses, dtype=float)
    return ik_with_prefix(kin, poses, psi0, np.zeros(poses.shape[:-1] + (0,)), elbow)
