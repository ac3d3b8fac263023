"""The held-attitude reach map's inner loop, compiled: the closed-form wrist of every sample and the
end-effector position it gives (rsplan.spatial.spaces.SampledReach.configurations) in numba.

Operation for operation what the numpy code computes (rsplan.spatial.reach.solve_wrist, the
Paden-Kahan subproblem 2, then the wrist links turned back onto the arm point), one sample at a
time instead of some 60 array passes over all of them. tests/unit/spatial/test_reach_kernel.py
compares the two. With the attitude held, the map is rebuilt at every base attitude of the
practical set (21 for a 16-axis, 2-level ball), 2 x 40 000 wrist solutions each: numpy takes
about 0.09 s per attitude, the kernel a few milliseconds. RSPLAN_KERNEL=0 runs the numpy code.
"""
from __future__ import annotations

import math

import numpy as np

from rsplan.spatial.kernel import available, jit

__all__ = ["available", "wrist_configurations"]


# Vectors are 3-tuples of floats here: numba keeps them in registers, where a small array would
# be allocated on the heap (some 50 allocations per sample, most of the time the first version took).


@jit
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@jit
def _add(a, b, k):
    """a + k b."""
    return (a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2])


@jit
def _rod(u, t, v):
    """v turned by t about the unit axis u (rsplan.spatial.reach.rodrigues)."""
    c, s = math.cos(t), math.sin(t)
    w = _cross(u, v)
    k = _dot(v, u) * (1.0 - c)
    return (v[0] * c + w[0] * s + u[0] * k, v[1] * c + w[1] * s + u[1] * k, v[2] * c + w[2] * s + u[2] * k)


@jit
def _angle_about(u, a, b):
    """rsplan.spatial.reach.angle_about for one pair."""
    ap = _add(a, u, -_dot(a, u))
    bp = _add(b, u, -_dot(b, u))
    return math.atan2(_dot(u, _cross(ap, bp)), _dot(ap, bp))


@jit
def _mv(A, x):
    return (A[0, 0] * x[0] + A[0, 1] * x[1] + A[0, 2] * x[2], A[1, 0] * x[0] + A[1, 1] * x[1] + A[1, 2] * x[2],
            A[2, 0] * x[0] + A[2, 1] * x[1] + A[2, 2] * x[2])


@jit
def _mtv(A, x):
    """A^T x."""
    return (A[0, 0] * x[0] + A[1, 0] * x[1] + A[2, 0] * x[2], A[0, 1] * x[0] + A[1, 1] * x[1] + A[2, 1] * x[2],
            A[0, 2] * x[0] + A[1, 2] * x[1] + A[2, 2] * x[2])


@jit
def _vec(a):
    return (a[0], a[1], a[2])


@jit
def wrist_configurations(P_arm, R_arm, M, R0, u, Qw, w_ref, cs):
    """For each sample i: the wrist angles t (2, N, 3) (less the joint refs) of both branches,
    the end-effector positions (2, N, 3) at base attitude R0, and ok (N,) whether the wrist reaches
    the attitude. ``M`` = R0^T R_ee Q_site^T; R_rel = R_arm[i]^T M (solve_wrist's argument)."""
    N = P_arm.shape[0]
    t_out = np.empty((2, N, 3))
    pos = np.empty((2, N, 3))
    ok = np.empty(N, dtype=np.bool_)
    u1, u2, u3, wr = _vec(u[0]), _vec(u[1]), _vec(u[2]), _vec(w_ref)
    c0, c1, c2 = _vec(cs[0]), _vec(cs[1]), _vec(cs[2])
    c12 = _dot(u1, u2)
    r2 = _dot(u3, u2)
    det = 1.0 - c12 * c12
    cx = _cross(u1, u2)
    cxx = _dot(cx, cx)
    MQ = M @ Qw.T  # Tp = R_arm[i]^T (M Q_w^T): v = Tp u_3, Tp w_ref
    mu3 = _mv(MQ, u3)
    mw = _mv(MQ, wr)
    for i in range(N):
        Ri = R_arm[i]
        v = _mtv(Ri, mu3)
        Tw = _mtv(Ri, mw)
        r1 = _dot(v, u1)
        alpha = (r1 - c12 * r2) / det
        beta = (r2 - c12 * r1) / det
        base = _add((alpha * u1[0], alpha * u1[1], alpha * u1[2]), u2, beta)
        g2 = (1.0 - _dot(base, base)) / cxx
        ok[i] = g2 >= -1e-12
        gamma = math.sqrt(max(g2, 0.0))
        P = _vec(P_arm[i])
        for b in range(2):
            z = _add(base, cx, gamma if b == 0 else -gamma)
            t2 = _angle_about(u2, u3, z)
            t1 = _angle_about(u1, z, v)
            Mw = _rod(u2, -t2, _rod(u1, -t1, Tw))
            t3 = _angle_about(u3, wr, Mw)
            t_out[b, i, 0], t_out[b, i, 1], t_out[b, i, 2] = t1, t2, t3
            acc = _rod(u3, t3, c2)
            acc = _rod(u2, t2, _add(c1, acc, 1.0))
            acc = _rod(u1, t1, _add(c0, acc, 1.0))
            p = _mv(R0, _add(P, _mv(Ri, acc), 1.0))
            pos[b, i, 0], pos[b, i, 1], pos[b, i, 2] = p[0], p[1], p[2]
    return t_out, pos, ok
