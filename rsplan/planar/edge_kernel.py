"""The attitude-aware search's hot loop, compiled: one state's edges to its 26 grid neighbours
(rsplan.planar.attitude_search._edges for one state), in numba.

Each edge is what the numpy implementation computes, operation for operation: the midpoint rule
on the joint rates of rsplan.planar.redundancy (generalized Jacobian of rsplan.planar.kinematics, Eq. 53-55;
for a redundant chain the right inverse J^T (J J^T)^-1, the damped "min_base_rotation" term and
the joint-limit push), the bounds on Psi0 and the joint ranges at the midpoint and the end, one
Newton pull-back onto the neighbour's centre at fixed Psi0, and the stored state's range,
singular-value and determinant-sign tests. tests/unit/planar/test_edge_kernel.py compares the two on random
chains and states. Only the chains of kinds with a kernel (``kind.edge_kernel``: square J_g, or a
right inverse) use it; numpy serves the rest, and everything when numba is not installed.

Why: the search expands thousands of states on a light-base arm, and the numpy version spends
~4 ms on each (some 250 small array operations on 26 rows); compiled, one expansion is tens of
microseconds. The first call compiles (a few seconds, cached on disk afterwards).
"""
from __future__ import annotations

import math

import numpy as np

from rsplan.core.compiled import available, jit, limit_push_one  # noqa: F401  (available: the callers' test)

SQUARE, RIGHT_INVERSE = 0, 1
MODE_CODES = {"pinv": 0, "min_base_rotation": 1}


@jit
def mm(A, B):
    """A @ B for small matrices, in loops (numba's @ calls BLAS, whose overhead dominates at 3 x n)."""
    out = np.zeros((A.shape[0], B.shape[1]))
    for i in range(A.shape[0]):
        for k in range(A.shape[1]):
            a = A[i, k]
            for j in range(B.shape[1]):
                out[i, j] += a * B[k, j]
    return out


@jit
def mv(A, x):
    out = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        acc = 0.0
        for k in range(A.shape[1]):
            acc += A[i, k] * x[k]
        out[i] = acc
    return out


@jit
def gram(J):
    """J J^T."""
    return mm(J, J.T)


@jit
def jg(theta, psi0, beta, T, signs, inertias, hA, hB, vm, Jg, jbm):
    n = theta.shape[0]
    m = n + 1
    c = np.empty(m)
    s = np.empty(m)
    for k in range(m):
        phi = psi0 + beta[k]
        for j in range(n):
            phi += T[k, j] * theta[j]
        c[k] = math.cos(phi)
        s[k] = math.sin(phi)
    h = np.empty(m)
    hsum = 0.0
    for l in range(m):
        a1 = 0.0
        a2 = 0.0
        for k in range(m):
            a1 += c[k] * hA[k, l] - s[k] * hB[k, l]
            a2 += s[k] * hA[k, l] + c[k] * hB[k, l]
        h[l] = inertias[l] + c[l] * a1 + s[l] * a2
        hsum += h[l]
    for j in range(n):
        acc = 0.0
        for l in range(m):
            acc += h[l] * T[l, j]
        jbm[j] = -acc / hsum
    tx = np.zeros(m + 1)
    ty = np.zeros(m + 1)
    for k in range(m - 1, -1, -1):
        tx[k] = tx[k + 1] + c[k] * vm[k, 0] - s[k] * vm[k, 1]
        ty[k] = ty[k + 1] + s[k] * vm[k, 0] + c[k] * vm[k, 1]
    for j in range(n):
        Jg[0, j] = -ty[j + 1] * signs[j] - ty[0] * jbm[j]
        Jg[1, j] = tx[j + 1] * signs[j] + tx[0] * jbm[j]
        Jg[2, j] = signs[j] + jbm[j]
    return tx[0], ty[0], c, s

@jit
def inv3(G):
    a, b, cc = G[0, 0], G[0, 1], G[0, 2]
    d, e, f = G[1, 0], G[1, 1], G[1, 2]
    g, hh, i = G[2, 0], G[2, 1], G[2, 2]
    det = a * (e * i - f * hh) - b * (d * i - f * g) + cc * (d * hh - e * g)
    out = np.empty((3, 3))
    out[0, 0] = (e * i - f * hh) / det
    out[0, 1] = (cc * hh - b * i) / det
    out[0, 2] = (b * f - cc * e) / det
    out[1, 0] = (f * g - d * i) / det
    out[1, 1] = (a * i - cc * g) / det
    out[1, 2] = (cc * d - a * f) / det
    out[2, 0] = (d * hh - e * g) / det
    out[2, 1] = (b * g - a * hh) / det
    out[2, 2] = (a * e - b * d) / det
    return out, det

@jit
def pinv(J):
    """Right inverse J^T (J J^T)^-1 (rsplan.planar.redundancy.right_inverse). Where J J^T is numerically
    singular (rank lost: numpy's rule there is the SVD pseudo-inverse) it is damped by 1e-12 of
    its trace instead, which numba compiles far faster than an SVD."""
    Jt = np.ascontiguousarray(J.T)
    G = mm(J, Jt)
    scale = G[0, 0] + G[1, 1] + G[2, 2]
    Gi, det = inv3(G)
    if abs(det) > 1e-12 * max(scale, 1e-300) ** 3:
        return mm(Jt, Gi)
    for i in range(3):
        G[i, i] += 1e-12 * max(scale, 1e-300)
    Gi, det = inv3(G)
    return mm(Jt, Gi)


@jit
def rates(theta, psi0, dxi, beta, T, signs, inertias, hA, hB, vm, kernel, mode, avoid, ranges, reach,
          damping, zone, gain, out):
    """Joint rates into ``out``; returns Psi0's rate (rsplan.planar.redundancy.joint_rates)."""
    n = theta.shape[0]
    Jg = np.empty((3, n))
    jbm = np.empty(n)
    jg(theta, psi0, beta, T, signs, inertias, hA, hB, vm, Jg, jbm)
    if kernel == SQUARE:
        Ji, _ = inv3(Jg)
        out[:] = mv(Ji, dxi)
    else:
        P_inv = pinv(Jg)
        td = mv(P_inv, dxi)
        if mode == 1 or avoid:
            P = np.eye(n) - mm(P_inv, Jg)
            w = 0.0
            if avoid:
                g, w = limit_push_one(theta, ranges, zone)
                speed = math.sqrt(dxi[0] ** 2 + dxi[1] ** 2 + (reach * dxi[2]) ** 2)
                td = td + mv(P, g) * (gain / reach * speed)
            if mode == 1:
                Pc = mv(P, jbm)
                cPc = np.sum(jbm * Pc)
                mu2 = damping * damping * np.sum(jbm * jbm)
                r = np.sum(jbm * td)
                kk = r / (cPc + mu2) if cPc + mu2 > 0 else 0.0
                td = td - Pc * (kk * (1.0 - w))
        out[:] = td
    return np.sum(jbm * out)

@jit
def inside(theta, ranges, margin):
    for k in range(theta.shape[0]):
        if theta[k] < ranges[k, 0] + margin or theta[k] > ranges[k, 1] - margin:
            return False
    return True

@jit
def sigma_min(J):
    G = gram(J)
    q = (G[0, 0] + G[1, 1] + G[2, 2]) / 3.0
    a, b, c = G[0, 0] - q, G[1, 1] - q, G[2, 2] - q
    d, e, f = G[0, 1], G[0, 2], G[1, 2]
    p2 = (a * a + b * b + c * c + 2.0 * (d * d + e * e + f * f)) / 6.0
    p = math.sqrt(p2)
    det = a * (b * c - f * f) - d * (d * c - f * e) + e * (d * f - b * e)
    r = det / (2.0 * p2 * p) if p > 0 else 0.0
    ang = math.acos(min(max(r, -1.0), 1.0)) / 3.0
    lam = q + 2.0 * p * math.cos(ang + 2.0 * math.pi / 3.0)
    return math.sqrt(max(lam, 0.0))

@jit
def edges(cell, theta, psi0, free, shape, size, cell_size, offsets, lo, hi, sigma_floor, det_sign,
          limit_margin, beta, T, signs, inertias, hA, hB, vm, ee_offset, kernel, mode, avoid, ranges, reach,
          damping, zone, gain):
    """The edges of one state: (offset index (m,), theta (m, n), psi0 (m,))."""
    n = theta.shape[0]
    K = offsets.shape[0]
    idx = np.empty(K, np.int64)
    th_out = np.empty((K, n))
    ps_out = np.empty(K)
    m = 0
    k1 = np.empty(n)
    k2 = np.empty(n)
    Jg = np.empty((3, n))
    jbm = np.empty(n)
    c0 = np.empty(3)
    for a in range(3):
        c0[a] = -size[a] / 2.0 + (cell[a] + 0.5) * cell_size[a]
    dxi = np.empty(3)
    tgt = np.empty(3)
    for o in range(K):
        ok = True
        for a in range(3):
            v = cell[a] + offsets[o, a]
            if v < 0 or v >= shape[a]:
                ok = False
        if not ok:
            continue
        i0, i1, i2 = cell[0] + offsets[o, 0], cell[1] + offsets[o, 1], cell[2] + offsets[o, 2]
        if not free[i0, i1, i2]:
            continue
        for a in range(3):
            tgt[a] = -size[a] / 2.0 + (cell[a] + offsets[o, a] + 0.5) * cell_size[a]
            dxi[a] = tgt[a] - c0[a]
        p1 = rates(theta, psi0, dxi, beta, T, signs, inertias, hA, hB, vm, kernel, mode, avoid, ranges, reach,
                   damping, zone, gain, k1)
        mt = theta + k1 / 2
        mp = psi0 + p1 / 2
        p2 = rates(mt, mp, dxi, beta, T, signs, inertias, hA, hB, vm, kernel, mode, avoid, ranges, reach,
                   damping, zone, gain, k2)
        nth = theta + k2
        nps = psi0 + p2
        if not (mp >= lo and mp <= hi and nps >= lo and nps <= hi):
            continue
        if not (inside(mt, ranges, limit_margin) and inside(nth, ranges, limit_margin)):
            continue
        # One Newton step back onto the neighbour's centre at fixed Psi0.
        x, y, _, _ = jg(nth, nps, beta, T, signs, inertias, hA, hB, vm, Jg, jbm)
        Jt = np.empty((3, n))
        err = np.empty(3)
        err[0] = tgt[0] - x
        err[1] = tgt[1] - y
        psi_e = 0.0
        for j in range(n):
            psi_e += T[n, j] * nth[j]
        psi_e += nps + beta[n] + ee_offset
        dpsi = tgt[2] - psi_e
        err[2] = (dpsi + math.pi) % (2 * math.pi) - math.pi
        # d xi / d theta at fixed Psi0: J_g without its J_psi J_bm part.
        for j in range(n):
            Jt[0, j] = Jg[0, j] + y * jbm[j]
            Jt[1, j] = Jg[1, j] - x * jbm[j]
            Jt[2, j] = Jg[2, j] - jbm[j]
        if kernel == SQUARE:
            Ji, _ = inv3(Jt)
            nth = nth + mv(Ji, err)
        else:
            nth = nth + mv(pinv(Jt), err)
        if not inside(nth, ranges, limit_margin):
            continue
        if sigma_floor > 0:
            jg(nth, nps, beta, T, signs, inertias, hA, hB, vm, Jg, jbm)
            if sigma_min(Jg) < sigma_floor:
                continue
            if det_sign != 0.0 and np.sign(inv3(Jg)[1]) != det_sign:
                continue
        idx[m] = o
        th_out[m] = nth
        ps_out[m] = nps
        m += 1
    return idx[:m], th_out[:m], ps_out[:m]


@jit
def joint_rates_one(theta, psi0, dxi, mode, beta, T, signs, inertias, hA, hB, vm, kernel, avoid, ranges, reach,
                    damping, zone, gain):
    """(theta_dot, Psi0_dot, sigma_min(J_g)) at one state (rsplan.planar.redundancy.joint_rates)."""
    n = theta.shape[0]
    out = np.empty(n)
    pd = rates(theta, psi0, dxi, beta, T, signs, inertias, hA, hB, vm, kernel, mode, avoid, ranges, reach, damping,
               zone, gain, out)
    Jg = np.empty((3, n))
    jbm = np.empty(n)
    jg(theta, psi0, beta, T, signs, inertias, hA, hB, vm, Jg, jbm)
    return out, pd, sigma_min(Jg)


@jit
def straight(theta0, psi0, dxi, steps, mode, beta, T, signs, inertias, hA, hB, vm, kernel, avoid, ranges, reach,
             damping, zone, gain):
    """RK4 of (theta, Psi0) along straight segments, ``steps`` steps of dxi (k, 3) each, from one
    state (rsplan.planar.attitude_search.integrate_straight): theta (k, steps+1, n), Psi0 (k, steps+1)."""
    n = theta0.shape[0]
    K = dxi.shape[0]
    ths = np.empty((K, steps + 1, n))
    pss = np.empty((K, steps + 1))
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    for j in range(K):
        th = theta0.copy()
        ps = psi0
        d = dxi[j]
        ths[j, 0] = th
        pss[j, 0] = ps
        for i in range(steps):
            p1 = rates(th, ps, d, beta, T, signs, inertias, hA, hB, vm, kernel, mode, avoid, ranges, reach, damping,
                       zone, gain, k1)
            p2 = rates(th + k1 / 2, ps + p1 / 2, d, beta, T, signs, inertias, hA, hB, vm, kernel, mode, avoid,
                       ranges, reach, damping, zone, gain, k2)
            p3 = rates(th + k2 / 2, ps + p2 / 2, d, beta, T, signs, inertias, hA, hB, vm, kernel, mode, avoid,
                       ranges, reach, damping, zone, gain, k3)
            p4 = rates(th + k3, ps + p3, d, beta, T, signs, inertias, hA, hB, vm, kernel, mode, avoid, ranges, reach,
                       damping, zone, gain, k4)
            th = th + (k1 + 2 * k2 + 2 * k3 + k4) / 6
            ps = ps + (p1 + 2 * p2 + 2 * p3 + p4) / 6
            ths[j, i + 1] = th
            pss[j, i + 1] = ps
    return ths, pss


def constants(kin, kernel: int, damping: float, zone: float, gain: float) -> tuple:
    """The chain's constants in the order the kernels take them after the state (see
    :func:`edges` and :func:`joint_rates_one`)."""
    c = kin.chain
    f64 = lambda a: np.ascontiguousarray(a, dtype=float)  # noqa: E731
    ranges = c.joint_ranges if c.joint_ranges is not None else np.tile([-np.inf, np.inf], (c.n, 1))
    return (f64(c.beta), f64(kin.T), f64(c.signs), f64(c.inertias), f64(kin.hA), f64(kin.hB), f64(kin.vm.vectors),
            int(kernel), bool(kin.avoid_limits), f64(ranges), float(kin.vm.lengths.sum()), float(damping), float(zone),
            float(gain))
