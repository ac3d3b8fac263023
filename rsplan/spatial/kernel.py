"""The spatial integration's right-hand side, compiled: the joint rates of one state
(rsplan.spatial.path.joint_rates) in numba.

Operation for operation what the numpy code computes at one state: the frames of
rsplan.spatial.chain.frames (Eq. 42-43 with Eq. 57), the generalized Jacobian J_g and the base
rate map J_b of spatial_jacobians (Eq. 49-54 at zero momentum), and the resolution of
rsplan.spatial.path (J_g^-1, J^+, the joint-limit push, the damped reaction null space).
tests/unit/spatial/test_kernel.py compares the two on random chains and states.

Why: an integration step of DOP853 evaluates the rates 12 times, and a 7-joint arm's path takes
a few thousand steps at rtol 1e-10; numpy spends about a millisecond on each evaluation (some 200
small array operations), the kernel tens of microseconds. The first call compiles (a few seconds,
cached on disk afterwards); RSPLAN_KERNEL=0 runs the numpy code instead.
"""
from __future__ import annotations

import math

import numpy as np

from rsplan.core.compiled import available, jit, limit_push_one  # noqa: F401  (available: the callers' test)

MODE_CODES = {"pinv": 0, "min_base_rotation": 1}
@jit
def _quat_mat(q):
    nq = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    w, x, y, z = q[0] / nq, q[1] / nq, q[2] / nq, q[3] / nq
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    R[1, 0], R[1, 1], R[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    R[2, 0], R[2, 1], R[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    return R


quat_mat = _quat_mat  # (3, 3) of a wxyz quaternion, normalized first: for other compiled code (benchmarks/spatial_hold.py)


@jit
def _axis_angle(k, angle):
    K = np.zeros((3, 3))
    K[0, 1], K[0, 2], K[1, 0], K[1, 2], K[2, 0], K[2, 1] = -k[2], k[1], k[2], -k[0], -k[1], k[0]
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


@jit
def _cross(a, b):
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@jit
def jacobians(theta, quat, masses, inertias, centroids, body_pos, body_rot, joint_pos, joint_axis, joint_ref,
              site_pos):
    """(J_g (6, n), J_b (3, n)) at one state (rsplan.spatial.chain.spatial_jacobians)."""
    n = theta.shape[0]
    R = _quat_mat(quat)
    origin = -(R @ centroids[0])
    rots = np.empty((n + 1, 3, 3))
    cents = np.zeros((n + 1, 3))
    anchors = np.empty((n, 3))
    axes = np.empty((n, 3))
    rots[0] = R
    for k in range(1, n + 1):
        R_pre = R @ body_rot[k]
        anchor = origin + R @ body_pos[k] + R_pre @ joint_pos[k - 1]
        axes[k - 1] = R_pre @ joint_axis[k - 1]
        R = R_pre @ _axis_angle(joint_axis[k - 1], theta[k - 1] - joint_ref[k - 1])
        origin = anchor - R @ joint_pos[k - 1]
        rots[k] = R
        cents[k] = origin + R @ centroids[k]
        anchors[k - 1] = anchor
    M = masses.sum()
    com = np.zeros(3)
    for i in range(n + 1):
        com += masses[i] * cents[i]
    com /= M
    pe = origin + R @ site_pos - com
    r = cents - com
    p = anchors - com
    JT = np.zeros((n + 1, n, 3))
    for i in range(1, n + 1):
        for j in range(i):
            JT[i, j] = _cross(axes[j], r[i] - p[j])
    JTw = np.zeros((n, 3))
    for j in range(n):
        for i in range(n + 1):
            JTw[j] += masses[i] * JT[i, j]
    Iw = np.empty((n + 1, 3, 3))
    H_w = np.zeros((3, 3))
    for i in range(n + 1):
        Iw[i] = rots[i] @ inertias[i] @ rots[i].T
        H_w += Iw[i] + masses[i] * (np.dot(r[i], r[i]) * np.eye(3) - np.outer(r[i], r[i]))
    H_t = np.zeros((3, n))
    Isum = np.zeros((3, 3))
    for j in range(n - 1, -1, -1):  # sum of the inertias of the bodies joint j moves
        Isum = Isum + Iw[j + 1]
        col = Isum @ axes[j]
        for i in range(n + 1):
            col = col + masses[i] * _cross(r[i], JT[i, j])
        H_t[:, j] = col
    Jb = -np.linalg.solve(H_w, H_t)
    Jg = np.zeros((6, n))
    for j in range(n):
        lin = _cross(axes[j], pe - p[j]) - JTw[j] / M
        Jg[0:3, j] = lin + _cross(Jb[:, j], pe)  # J_base J_b: -[p_e]x J_b = J_b x p_e
        Jg[3:6, j] = axes[j] + Jb[:, j]
    return Jg, Jb


@jit
def rates(theta, quat, v, omega, held, mode, avoid, masses, inertias, centroids, body_pos, body_rot, joint_pos,
          joint_axis, joint_ref, site_pos, ranges, reach, zone, gain, damping):
    """(theta_dot (n,), base angular velocity (3,), sigma_min) at one state
    (rsplan.spatial.path.joint_rates; mode 0 pinv, 1 min_base_rotation)."""
    n = theta.shape[0]
    Jg, Jb = jacobians(theta, quat, masses, inertias, centroids, body_pos, body_rot, joint_pos, joint_axis,
                       joint_ref, site_pos)
    if held:
        J = Jg.copy()
        xd = np.empty(6)
        xd[0:3], xd[3:6] = v, omega
    else:
        J = Jg[0:3].copy()
        xd = v.copy()
    sv = np.linalg.svd(J)[1]
    sigma = sv[sv.shape[0] - 1]
    if J.shape[0] == n:
        if sigma > 0:
            td = np.linalg.solve(J, xd)
        else:
            td = np.full(n, np.nan)
        return td, Jb @ td, sigma
    Jp = np.linalg.pinv(J)
    td = Jp @ xd
    w = 0.0
    if avoid:
        g, w = limit_push_one(theta, ranges, zone)
        if w > 0:
            if held:
                speed = math.sqrt(np.dot(v, v) + reach * reach * np.dot(omega, omega))
            else:
                speed = math.sqrt(np.dot(v, v))
            td = td + (np.eye(n) - Jp @ J) @ g * (gain / reach * speed)
    if mode == 1 and J.shape[0] < n:  # a null space to spend
        N = np.eye(n) - np.linalg.pinv(J) @ J
        A = Jb @ N
        smax = np.linalg.svd(A)[1][0]
        if smax > 0.0:
            mu2 = (damping * np.linalg.svd(Jb)[1][0]) ** 2
            td = td - (1.0 - w) * (N @ (A.T @ np.linalg.solve(A @ A.T + mu2 * np.eye(3), Jb @ td)))
    return td, Jb @ td, sigma


def constants(chain) -> tuple:
    """The chain's arrays in the order :func:`rates` takes them (after the state and the mode)."""
    from rsplan.core.joint_limits import LIMIT_GAIN, LIMIT_ZONE
    from rsplan.spatial.chain import spatial_vm

    c = np.ascontiguousarray
    return (c(chain.masses, dtype=float), c(chain.inertias, dtype=float), c(chain.centroids, dtype=float),
            c(chain.body_pos, dtype=float), c(chain.body_rot, dtype=float), c(chain.joint_pos, dtype=float),
            c(chain.joint_axis, dtype=float), c(chain.joint_ref, dtype=float), c(chain.site_pos, dtype=float),
            c(chain.joint_ranges, dtype=float), float(spatial_vm(chain).lengths[1:].sum()), LIMIT_ZONE, LIMIT_GAIN)
