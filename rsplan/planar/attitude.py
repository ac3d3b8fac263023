"""Base-attitude ranges of a pose (Eq. 31), the practical range (Eq. 20) and PGRS margins.

Membership of a pose in CRS(Psi0) has a closed form for chains without joint limits. With the
end-effector attitude fixed, the last VM link is fixed, so the wrist point
W = p_e - R(phi_n) l^_n is known. The middle VM links l^_1..l^_{n-1} turn freely and reach
exactly the annulus r_in <= |W - B| <= r_out around the base vector B = R(Psi0) b^_0, with
r_out = sum |l^_k| and r_in = max(0, 2 max |l^_k| - r_out) over k = 1..n-1.

|W - B|^2 = |W|^2 + |b^_0|^2 - 2 |W| |b^_0| cos(u), u = Psi0 + gamma_0 - angle(W), so the set of
Psi0 that reach the pose is where cos(u) lies in an interval: at most two arcs of the circle.

Intervals are lists of (lo, hi) in radians on [-pi, pi], sorted and disjoint.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.planar.kinematics import Kinematics

TWO_PI = 2.0 * np.pi
FULL = ((-np.pi, np.pi),)


@dataclass(frozen=True)
class Annulus:
    """Constants of the closed-form membership test of a Virtual Manipulator.

    Attributes:
      L0: |b^_0|, m; gamma0: angle of b^_0 in the base frame, rad.
      last: l^_n in body n's frame (2,), m; ee_offset: site rotation delta, rad.
      r_in, r_out: radii of the annulus reached by l^_1..l^_{n-1}, m.
      lipschitz_psi: |l^_n|, m/rad: how fast W moves when Psi_e turns.
    """

    L0: float
    gamma0: float
    last: np.ndarray
    ee_offset: float
    r_in: float
    r_out: float

    @property
    def lipschitz_psi(self) -> float:
        return float(np.hypot(*self.last))


def annulus_radii(lengths) -> tuple[float, float]:
    """(r_in, r_out) of the annulus that links of ``lengths`` (the middle links) reach when they
    turn freely: r_out = sum, r_in = max(0, 2 max - sum)."""
    mid = np.asarray(lengths, dtype=float)
    r_out = float(mid.sum())
    r_in = float(max(0.0, 2.0 * mid.max() - r_out)) if len(mid) else 0.0
    if r_in <= 1e-12 * r_out:
        # Equal middle links (the paper's l^_1 = l^_2) leave a rounding residue of ~4e-16 m,
        # which would put the fully folded wrist a hair outside the annulus.
        r_in = 0.0
    return r_in, r_out


def annulus(kin: Kinematics) -> Annulus:
    """The membership constants of ``kin``'s Virtual Manipulator. Fixed frame rotations beta_k
    enter through phi_n = Psi_e - delta, and b^_0's frame is the base's."""
    vm = kin.vm
    L = vm.lengths
    r_in, r_out = annulus_radii(L[1:-1])
    return Annulus(L0=float(L[0]), gamma0=float(np.arctan2(vm.vectors[0, 1], vm.vectors[0, 0])),
                   last=np.array(vm.vectors[-1], dtype=float), ee_offset=kin.chain.ee_offset,
                   r_in=r_in, r_out=r_out)


def wrist(an: Annulus, poses) -> tuple[np.ndarray, np.ndarray]:
    """(Wx, Wy) of (..., 3) poses: the point the middle links must reach, base vector added."""
    poses = np.asarray(poses, dtype=float)
    phi_n = poses[..., 2] - an.ee_offset
    c, s = np.cos(phi_n), np.sin(phi_n)
    lx, ly = an.last
    return poses[..., 0] - (c * lx - s * ly), poses[..., 1] - (s * lx + c * ly)


def in_crs(an: Annulus, poses, psi0) -> np.ndarray:
    """Exact membership of poses (..., 3) in CRS(psi0) (Eq. 30), broadcasting psi0."""
    wx, wy = wrist(an, poses)
    g = np.asarray(psi0) + an.gamma0
    dx = wx - an.L0 * np.cos(g)
    dy = wy - an.L0 * np.sin(g)
    d2 = dx * dx + dy * dy
    return (d2 >= an.r_in ** 2) & (d2 <= an.r_out ** 2)


def _cos_bounds(an: Annulus, wx, wy):
    """cos(u) must lie in [c_lo, c_hi]; also returns |W| and angle(W)."""
    rw = np.hypot(wx, wy)
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = 2.0 * rw * an.L0
        c_lo = (rw ** 2 + an.L0 ** 2 - an.r_out ** 2) / denom
        c_hi = (rw ** 2 + an.L0 ** 2 - an.r_in ** 2) / denom
    return c_lo, c_hi, rw, np.arctan2(wy, wx)


def normalize_intervals(intervals) -> list[tuple[float, float]]:
    """Wrap arcs given as (lo, hi) with hi - lo <= 2 pi onto [-pi, pi], split and merge."""
    pieces = []
    for lo, hi in intervals:
        if hi - lo >= TWO_PI - 1e-15:
            return [(-np.pi, np.pi)]
        lo_w = (lo + np.pi) % TWO_PI - np.pi
        hi_w = lo_w + (hi - lo)
        if hi_w > np.pi:
            pieces.append((lo_w, np.pi))
            pieces.append((-np.pi, hi_w - TWO_PI))
        else:
            pieces.append((lo_w, hi_w))
    pieces.sort()
    merged: list[list[float]] = []
    for lo, hi in pieces:
        if merged and lo <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return [(float(lo), float(hi)) for lo, hi in merged]


def base_attitude_ranges(an: Annulus, pose) -> list[tuple[float, float]]:
    """Exact set of base attitudes Psi0 in [-pi, pi] that reach ``pose`` (Eq. 31).

    The result is a list of disjoint intervals; it may be empty, one interval, two intervals, or
    the whole circle [(-pi, pi)]. It is computed for the pose itself, not for its cell.
    """
    wx, wy = wrist(an, np.asarray(pose, dtype=float))
    wx, wy = float(wx), float(wy)
    rw = np.hypot(wx, wy)
    if rw * an.L0 < 1e-15:
        # |W - B| = max(|W|, L0) whatever Psi0 is: all or nothing.
        d = max(rw, an.L0)
        return [FULL[0]] if an.r_in <= d <= an.r_out else []
    c_lo, c_hi, rw, ang = _cos_bounds(an, wx, wy)
    if c_lo > 1.0 or c_hi < -1.0:
        return []
    a2 = float(np.arccos(max(c_lo, -1.0)))  # |u| <= a2  (outer radius)
    a1 = float(np.arccos(min(c_hi, 1.0)))  # |u| >= a1  (inner radius)
    shift = float(ang) - an.gamma0  # Psi0 = u + shift
    if a1 <= 0.0:
        arcs = [(shift - a2, shift + a2)]
    else:
        arcs = [(shift + a1, shift + a2), (shift - a2, shift - a1)]
    return normalize_intervals(arcs)


def outside_mrs_detail(an: Annulus, pose) -> str:
    """Why ``pose`` is outside MRS, in figures (Eq. 31): its wrist point W (the pose less the last
    link l^_n) lies |W| from the system's centre of mass; the base joint turns on a circle of L0 about
    it, so |W - B| spans [| |W| - L0 |, |W| + L0] over every base attitude, and the middle links
    reach [r_in, r_out]: the two never meet."""
    wx, wy = wrist(an, np.asarray(pose, dtype=float))
    rw = float(np.hypot(wx, wy))
    lo, hi = abs(rw - an.L0), rw + an.L0
    side = "beyond" if lo > an.r_out else "inside"
    return (f"its wrist point (the pose less the last link) is {rw:.4f} m from the system's centre of mass, so over "
            f"every base attitude it lies [{lo:.4f}, {hi:.4f}] m from the base joint, {side} the "
            f"[{an.r_in:.4f}, {an.r_out:.4f}] m the Virtual Manipulator's middle links reach (Eq. 31): no base "
            "attitude reaches it")


def intersect_intervals(a, b) -> list[tuple[float, float]]:
    """Intersection of two sorted disjoint interval lists."""
    out = []
    for lo1, hi1 in a:
        for lo2, hi2 in b:
            lo, hi = max(lo1, lo2), min(hi1, hi2)
            if lo <= hi:
                out.append((lo, hi))
    out.sort()
    return out


def practical_range(start_ranges, goal_ranges, allowed, start_psi0: float):
    """Eq. 20: the interval of start ∩ goal ∩ allowed that contains the start's base attitude.

    ``allowed`` is (lo, hi) in rad, inside [-pi, pi]. Returns (lo, hi) or None when the start's
    attitude is not in the intersection.
    """
    inter = intersect_intervals(intersect_intervals(start_ranges, goal_ranges), [tuple(allowed)])
    for lo, hi in inter:
        if lo - 1e-12 <= start_psi0 <= hi + 1e-12:
            return (lo, hi)
    return None


def pgrs_margin(an: Annulus, poses, lo: float, hi: float) -> np.ndarray:
    """Signed distance-like margin of poses (..., 3) to the boundary of PGRS[lo, hi] (Eq. 21).

    margin >= 0 exactly when the pose is in CRS(Psi0) for every Psi0 in [lo, hi]. The margin is
    min(d_min - r_in, r_out - d_max) where d_min, d_max are the smallest and largest |W - B(Psi0)|
    over the arc; it is 1-Lipschitz in W, and W moves by at most |dp| + |l^_n| |dPsi_e|.
    """
    wx, wy = wrist(an, poses)
    rw = np.hypot(wx, wy)
    ang = np.arctan2(wy, wx)
    # u = Psi0 + gamma0 - angle(W) over [lo, hi]: find max and min of cos(u) on the arc.
    ua = lo + an.gamma0 - ang
    width = hi - lo
    ua_w = np.mod(ua, TWO_PI)  # in [0, 2 pi)
    contains_zero = (ua_w + width >= TWO_PI) | (ua_w == 0.0)
    rel_pi = np.mod(np.pi - ua_w, TWO_PI)
    contains_pi = rel_pi <= width
    ca, cb = np.cos(ua), np.cos(ua + width)
    cmax = np.where(contains_zero, 1.0, np.maximum(ca, cb))
    cmin = np.where(contains_pi, -1.0, np.minimum(ca, cb))
    base2 = rw * rw + an.L0 * an.L0
    dmin = np.sqrt(np.maximum(base2 - 2.0 * rw * an.L0 * cmax, 0.0))
    dmax = np.sqrt(np.maximum(base2 - 2.0 * rw * an.L0 * cmin, 0.0))
    return np.minimum(dmin - an.r_in, an.r_out - dmax)


def segments_in_pgrs(an: Annulus, a, b, lo: float, hi: float, *, max_depth: int = 40,
                     samples: int = 33) -> np.ndarray:
    """Certify, for each straight segment a[i] -> b[i] (poses, (m, 3)), that every point of it
    lies in PGRS[lo, hi]. Returns (m,) booleans.

    Sampled margins with the Lipschitz bound K = |dp| + |l^_n| |dPsi_e| of each segment: on
    [s_j, s_j+1] the margin is at least (m_j + m_j+1)/2 - K h / 2. Intervals that this does not
    certify are bisected; a negative sampled margin refutes. A segment still undecided after
    ``max_depth`` halvings counts as outside (conservative).
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.atleast_2d(np.asarray(b, dtype=float))
    m_seg = len(a)
    d = b - a
    K = np.hypot(d[:, 0], d[:, 1]) + an.lipschitz_psi * np.abs(d[:, 2])
    s = np.linspace(0.0, 1.0, samples)
    m = pgrs_margin(an, a[:, None, :] + s[None, :, None] * d[:, None, :], lo, hi)  # (m, samples)
    refuted = np.any(m < 0, axis=1)
    seg = np.repeat(np.arange(m_seg), samples - 1)
    lefts = np.tile(s[:-1], m_seg)
    rights = np.tile(s[1:], m_seg)
    ml = m[:, :-1].ravel()
    mr = m[:, 1:].ravel()
    for depth in range(max_depth + 1):
        keep = ~refuted[seg]
        bad = keep & ((ml + mr) / 2.0 < K[seg] * (rights - lefts) / 2.0)
        if not np.any(bad):
            return ~refuted
        seg, lefts, rights, ml, mr = seg[bad], lefts[bad], rights[bad], ml[bad], mr[bad]
        if depth == max_depth:
            break
        mid = (lefts + rights) / 2.0
        mm = pgrs_margin(an, a[seg] + mid[:, None] * d[seg], lo, hi)
        np.logical_or.at(refuted, seg[mm < 0], True)
        seg = np.concatenate([seg, seg])
        lefts, rights = np.concatenate([lefts, mid]), np.concatenate([mid, rights])
        ml, mr = np.concatenate([ml, mm]), np.concatenate([mm, mr])
    undecided = np.zeros(m_seg, dtype=bool)
    undecided[seg] = True
    return ~refuted & ~undecided


def segment_in_pgrs(an: Annulus, a, b, lo: float, hi: float, **kw) -> bool:
    """:func:`segments_in_pgrs` for one segment."""
    return bool(segments_in_pgrs(an, np.asarray(a)[None], np.asarray(b)[None], lo, hi, **kw)[0])
