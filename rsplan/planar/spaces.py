"""Representation spaces on the grid: CRS(Psi0), FRS, MRS, GRS and PGRS (Eq. 16-22, 29-34).

Default membership is exact at each cell centre (closed form, see :mod:`rsplan.planar.attitude`).
Two other rasterizations are kept as named cross-checks:

- :func:`crs_any_pose`: the paper's rule, "a cell belongs when it contains any reachable pose";
  exact in x, y for each Psi_e, with Psi_e sub-sampled inside the cell.
- :func:`crs_sampled`: the paper's Step 3, sampling joint space on a uniform grid and binning
  the poses into cells with Eq. 26.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.planar.attitude import Annulus, annulus_radii, wrist
from rsplan.core.grid import GridSpec, sorted_unique
from rsplan.planar.kinematics import Kinematics, forward


@dataclass(frozen=True)
class CellWrists:
    """The wrist point of every in-band cell centre, flattened, with the thresholds of in_crs.

    A cell is in CRS(Psi0) iff lo_thr <= Wx cos(Psi0 + gamma0) + Wy sin(Psi0 + gamma0) <= hi_thr,
    which is r_in^2 <= |W - B(Psi0)|^2 <= r_out^2 rearranged (one dot product a cell an attitude).
    """

    flat: np.ndarray  # (m,) flat cell indices, candidates only
    wx: np.ndarray
    wy: np.ndarray
    lo_thr: np.ndarray
    hi_thr: np.ndarray


def cell_wrists(grid: GridSpec, an: Annulus) -> CellWrists:
    """Wrist points of the in-band cells that can be in some CRS (|W| within L0 of the annulus)."""
    nx, ny, npsi = grid.shape
    xs, ys, ps = (grid.axis_centres(i) for i in range(3))
    # W = p - R(Psi_e - delta) l^_n: separable in (x, y) and Psi_e.
    lx, ly = wrist(an, np.stack([np.zeros_like(ps), np.zeros_like(ps), ps], axis=-1))
    WX = xs[:, None, None] + lx[None, None, :]
    WY = ys[None, :, None] + ly[None, None, :]
    WX, WY = np.broadcast_arrays(WX, WY)
    rw2 = WX * WX + WY * WY
    band = np.broadcast_to(grid.band()[None, None, :], (nx, ny, npsi))
    lo_r = max(an.r_in - an.L0, 0.0)
    cand = band & (rw2 <= (an.r_out + an.L0) ** 2) & (rw2 >= lo_r ** 2)
    flat = np.flatnonzero(cand)
    wx = WX.ravel()[flat]
    wy = WY.ravel()[flat]
    K = wx * wx + wy * wy + an.L0 ** 2
    if an.L0 > 0:
        lo_thr = (K - an.r_out ** 2) / (2.0 * an.L0)
        hi_thr = (K - an.r_in ** 2) / (2.0 * an.L0)
    else:  # no base offset: membership does not depend on Psi0
        inside = (K >= an.r_in ** 2) & (K <= an.r_out ** 2)
        lo_thr = np.where(inside, -np.inf, np.inf)
        hi_thr = np.where(inside, np.inf, -np.inf)
    return CellWrists(flat=flat, wx=wx, wy=wy, lo_thr=lo_thr, hi_thr=hi_thr)


def _crs_candidates(cw: CellWrists, an: Annulus, psi0: float) -> np.ndarray:
    g = psi0 + an.gamma0
    dot = cw.wx * np.cos(g) + cw.wy * np.sin(g)
    return (dot >= cw.lo_thr) & (dot <= cw.hi_thr)


def _scatter(grid: GridSpec, cw: CellWrists, values: np.ndarray) -> np.ndarray:
    out = np.zeros(grid.total, dtype=bool)
    out[cw.flat] = values
    return out.reshape(grid.shape)


def crs(grid: GridSpec, an: Annulus, psi0: float, cw: CellWrists | None = None) -> np.ndarray:
    """CRS(Psi0) (Eq. 30) as a boolean grid (nx, ny, npsi): exact at each cell centre."""
    cw = cw or cell_wrists(grid, an)
    return _scatter(grid, cw, _crs_candidates(cw, an, psi0))


STACK_CHUNK = 16384  # candidate cells per block: four float64 arrays of it stay in L2 cache


def crs_stack_candidates(cw: CellWrists, an: Annulus, psi0s, *, chunk: int = STACK_CHUNK) -> np.ndarray:
    """(len(psi0s), m) CRS(Psi0) of every candidate cell for every attitude.

    The test of :func:`crs`, bit for bit, computed block by block over the cells (each block
    through every attitude while it is in cache): twice as fast as one attitude at a time over
    all cells, which is memory-bound.
    """
    psi0s = np.asarray(psi0s, dtype=float)
    g = psi0s + an.gamma0
    cs, sn = np.cos(g), np.sin(g)
    m = len(cw.wx)
    out = np.empty((len(psi0s), m), dtype=bool)
    for a in range(0, m, chunk):
        wx, wy = cw.wx[a:a + chunk], cw.wy[a:a + chunk]
        lo, hi = cw.lo_thr[a:a + chunk], cw.hi_thr[a:a + chunk]
        dot = np.empty_like(wx)
        below = np.empty(len(wx), dtype=bool)
        for k in range(len(psi0s)):
            np.multiply(wx, cs[k], out=dot)
            dot += wy * sn[k]
            row = out[k, a:a + chunk]
            np.greater_equal(dot, lo, out=row)
            np.less_equal(dot, hi, out=below)
            row &= below
    return out


def crs_stack(grid: GridSpec, an: Annulus, psi0s, cw: CellWrists | None = None) -> np.ndarray:
    """(len(psi0s), nx, ny, npsi) boolean CRS for each base attitude."""
    cw = cw or cell_wrists(grid, an)
    cand = crs_stack_candidates(cw, an, psi0s)
    out = np.zeros((len(cand), grid.total), dtype=bool)
    out[:, cw.flat] = cand
    return out.reshape((len(cand),) + grid.shape)


@dataclass(frozen=True)
class Spaces:
    """MRS, GRS and PGRS on the grid (Eq. 16, 18, 21), as unions/intersections of CRS.

    Attributes:
      mrs, grs, pgrs: boolean grids (nx, ny, npsi).
      full_attitudes: the Psi0 samples of [-pi, pi] used for MRS and GRS, rad.
      practical_attitudes: the Psi0 samples of the practical range used for PGRS, rad.
    """

    mrs: np.ndarray
    grs: np.ndarray
    pgrs: np.ndarray
    full_attitudes: np.ndarray
    practical_attitudes: np.ndarray


def spread_order(k: int) -> np.ndarray:
    """0..k-1 reordered so that each next index is far from those already taken (ends first,
    then midpoints, ...): intersections and unions over attitudes settle after a few of them."""
    if k <= 2:
        return np.arange(k)
    order, seen = [0, k - 1], {0, k - 1}
    step = k - 1
    while len(order) < k:
        step = max(step // 2, 1)
        for i in range(step, k, step):
            if i not in seen:
                seen.add(i)
                order.append(i)
    return np.array(order)


def _loop_intersection(cw: CellWrists, an: Annulus, psi0s, idx: np.ndarray) -> np.ndarray:
    """The cells of ``idx`` in every CRS of ``psi0s``, attitude after attitude (:func:`spread_order`),
    each cell dropped at its first miss (the arrays kept compact, not gathered per attitude)."""
    wx, wy, lo, hi = (a[idx] for a in (cw.wx, cw.wy, cw.lo_thr, cw.hi_thr))
    for k in spread_order(len(psi0s)):
        if not len(idx):
            break
        g = float(psi0s[k]) + an.gamma0
        dot = wx * np.cos(g) + wy * np.sin(g)
        keep = (dot >= lo) & (dot <= hi)
        if not keep.all():
            idx, wx, wy, lo, hi = (a[keep] for a in (idx, wx, wy, lo, hi))
    return idx


ROUNDING = 1e-9  # relative margin between a cell's test and its bound (the two differ by ~1e-15)
COVER_GAP = 0.1  # rad: attitudes whose largest gap around the circle is wider are tested one by one


def _bounded_intersection(cw: CellWrists, an: Annulus, psi0s) -> np.ndarray | None:
    """The cells in every CRS of ``psi0s`` (increasing, around the whole circle), decided for most
    cells by bounds and for the rest by the test itself, so that the answer is the loop's bit for
    bit; None for attitudes that do not increase or leave a gap wider than COVER_GAP.

    A cell's test at g = Psi0 + gamma0 is lo <= d(g) <= hi with d(g) = wx cos g + wy sin g
    = r cos(g - phi), between -r and r at every g. Attitudes at most delta apart around the
    circle come within delta / 2 of phi and of phi + pi, so their largest d is at least
    r cos(delta / 2) and their smallest at most -r cos(delta / 2). A cell with lo <= -r and
    hi >= r passes at every attitude; one with hi below r cos(delta / 2) or lo above its
    negative fails at one; only a cell between, within r (1 - cos(delta / 2)) of a threshold
    (GRS's rim), is tested at every attitude (:func:`_loop_intersection`)."""
    g = np.asarray(psi0s, dtype=float) + an.gamma0
    if len(g) < 2 or not np.all(np.diff(g) > 0):
        return None
    delta = max(float(np.diff(g).max()), 2 * np.pi - float(g[-1] - g[0]))
    if delta > COVER_GAP:
        return None
    r = np.hypot(cw.wx, cw.wy)
    eps = ROUNDING * (1.0 + r)
    reach = r * np.cos(delta / 2) - eps
    surely_in = (cw.lo_thr <= -r - eps) & (cw.hi_thr >= r + eps)
    surely_out = (reach > cw.hi_thr) | (-reach < cw.lo_thr)
    inter = surely_in.copy()
    inter[_loop_intersection(cw, an, psi0s, np.flatnonzero(~surely_in & ~surely_out))] = True
    return inter


def _loop_union(cw: CellWrists, an: Annulus, psi0s) -> np.ndarray:
    """The cells in some CRS of ``psi0s``: attitude after attitude (:func:`spread_order`), a cell
    no longer tested after its first hit."""
    union = np.zeros(len(cw.flat), dtype=bool)
    idx = np.arange(len(cw.flat))
    wx, wy, lo, hi = cw.wx, cw.wy, cw.lo_thr, cw.hi_thr
    for k in spread_order(len(psi0s)):
        if not len(idx):
            break
        g = float(psi0s[k]) + an.gamma0
        dot = wx * np.cos(g) + wy * np.sin(g)
        hit = (dot >= lo) & (dot <= hi)
        if hit.any():
            union[idx[hit]] = True
            miss = ~hit
            idx, wx, wy, lo, hi = (a[miss] for a in (idx, wx, wy, lo, hi))
    return union


def union_intersection(cw: CellWrists, an: Annulus, psi0s, *, union: bool = True,
                       intersection: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(union, intersection) of CRS over psi0s, on the candidate cells of ``cw``.

    Each cell is tested with exactly the expression of :func:`crs`, but only while its answer
    can still change: the union stops testing a cell at its first hit, attitudes visited in
    :func:`spread_order` so that it settles after a few. The intersection is decided by bounds
    for the cells far from its thresholds and by the test for the rest
    (:func:`_bounded_intersection`). The result equals the plain loop over every attitude bit
    for bit (tests/unit/planar/test_spaces.py).
    """
    m = len(cw.flat)
    psi0s = np.asarray(psi0s, dtype=float)
    out_union = _loop_union(cw, an, psi0s) if union and len(psi0s) else np.zeros(m, dtype=bool)
    inter = np.zeros(m, dtype=bool)
    if intersection and len(psi0s):
        bounded = _bounded_intersection(cw, an, psi0s)
        if bounded is None:
            inter[_loop_intersection(cw, an, psi0s, np.arange(m))] = True
        else:
            inter = bounded
    return out_union, inter


def spaces(grid: GridSpec, an: Annulus, practical: tuple[float, float] | None) -> Spaces:
    """MRS and GRS over Psi0 in [-180 deg, 180 deg], PGRS over the practical range (Eq. 16-22)."""
    cw = cell_wrists(grid, an)
    full = grid.base_attitudes(-np.pi, np.pi)
    if practical is None:
        prac = np.zeros(0)
        pgrs = np.zeros(grid.shape, dtype=bool)
    else:
        prac = grid.base_attitudes(*practical)
        _, pg_c = union_intersection(cw, an, prac, union=False)
        pgrs = _scatter(grid, cw, pg_c)
        # The practical range's ends need not be multiples of base_step; sample MRS and GRS
        # at them too, so that Eq. 24 (GRS <= PGRS <= CRS(Psi0) <= MRS) holds on the grid.
        full = sorted_unique(np.concatenate([full, prac]))
    mrs_c, grs_c = union_intersection(cw, an, full)
    return Spaces(mrs=_scatter(grid, cw, mrs_c), grs=_scatter(grid, cw, grs_c), pgrs=pgrs,
                  full_attitudes=full, practical_attitudes=prac)


def frs(grid: GridSpec, kin: Kinematics, base_position, base_attitude: float) -> np.ndarray:
    """FRS (Eq. 29): the real (unscaled) manipulator on a base fixed at ``base_position``
    (the base centroid, m) and ``base_attitude`` (rad); exact at each cell centre."""
    chain = kin.chain
    L = chain.link_vectors
    r_in, r_out = annulus_radii(np.hypot(L[1:-1, 0], L[1:-1, 1]))
    c = grid.centres()
    phi_n = c[..., 2] - chain.ee_offset
    cn, sn = np.cos(phi_n), np.sin(phi_n)
    ln = L[-1]
    c0, s0 = np.cos(base_attitude), np.sin(base_attitude)
    bx = base_position[0] + c0 * L[0, 0] - s0 * L[0, 1]
    by = base_position[1] + s0 * L[0, 0] + c0 * L[0, 1]
    dx = c[..., 0] - (cn * ln[0] - sn * ln[1]) - bx
    dy = c[..., 1] - (sn * ln[0] + cn * ln[1]) - by
    d2 = dx * dx + dy * dy
    band = grid.band()[None, None, :]
    return band & (d2 >= r_in ** 2) & (d2 <= r_out ** 2)


def crs_any_pose(grid: GridSpec, an: Annulus, psi0: float, *, psi_subsamples: int = 9) -> np.ndarray:
    """The paper's rasterization: a cell belongs to CRS(Psi0) when it contains a reachable pose.

    For each Psi_e the reachable (x, y) set is the annulus r_in <= |p - C| <= r_out around
    C = B(Psi0) + R(Psi_e - delta) l^_n; a cell's rectangle meets it iff the nearest point of the
    rectangle is within r_out of C and the farthest is at least r_in away. That test is exact; Psi_e
    is sampled at ``psi_subsamples`` evenly spaced values across the cell (ends included), so the
    result can only miss cells whose reachable poses all fall between those samples.
    Cells whose centre is outside the [-pi, pi] band belong to no RS, as for :func:`crs`.
    """
    nx, ny, npsi = grid.shape
    g = grid.cell_size
    xs, ys, ps = (grid.axis_centres(i) for i in range(3))
    out = np.zeros(grid.shape, dtype=bool)
    bx = an.L0 * np.cos(psi0 + an.gamma0)
    by = an.L0 * np.sin(psi0 + an.gamma0)
    x0, x1 = (xs - g[0] / 2)[None, :, None], (xs + g[0] / 2)[None, :, None]
    y0, y1 = (ys - g[1] / 2)[None, None, :], (ys + g[1] / 2)[None, None, :]
    offs = np.linspace(-g[2] / 2, g[2] / 2, psi_subsamples)
    band = grid.band()
    for k in range(npsi):
        if not band[k]:
            continue
        # the annulus centre at each Psi_e sample of the cell, (s, 1, 1); then each rectangle's
        # nearest and farthest squared distance from it, x and y apart: (s, nx, 1) + (s, 1, ny)
        phi_n = [ps[k] + o - an.ee_offset for o in offs]
        cx = np.array([bx + (np.cos(f) * an.last[0] - np.sin(f) * an.last[1]) for f in phi_n])[:, None, None]
        cy = np.array([by + (np.sin(f) * an.last[0] + np.cos(f) * an.last[1]) for f in phi_n])[:, None, None]
        ndx = np.maximum(np.maximum(x0 - cx, 0.0), cx - x1)
        ndy = np.maximum(np.maximum(y0 - cy, 0.0), cy - y1)
        fdx = np.maximum(np.abs(x0 - cx), np.abs(x1 - cx))
        fdy = np.maximum(np.abs(y0 - cy), np.abs(y1 - cy))
        near2 = ndx * ndx + ndy * ndy
        far2 = fdx * fdx + fdy * fdy
        out[:, :, k] = ((near2 <= an.r_out ** 2) & (far2 >= an.r_in ** 2)).any(axis=0)
    return out


def bin_poses(grid: GridSpec, poses) -> np.ndarray:
    """Boolean grid of the cells holding any of ``poses`` (M, 3) (Eq. 26); poses outside the
    cuboid or outside the [-pi, pi] band of cell centres are dropped."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    half = np.asarray(grid.size, dtype=float) / 2.0
    inside = np.all((poses >= -half) & (poses <= half), axis=1)
    idx = np.floor((poses[inside] + half) / grid.cell_size).astype(np.int64)
    idx = np.minimum(idx, np.asarray(grid.shape) - 1)
    out = np.zeros(grid.shape, dtype=bool)
    out[idx[:, 0], idx[:, 1], idx[:, 2]] = True
    out &= grid.band()[None, None, :]
    return out


def crs_sampled(grid: GridSpec, kin: Kinematics, psi0: float, samples_per_joint: int,
                *, chunk: int = 1 << 20) -> np.ndarray:
    """The paper's Step 3: sample each joint uniformly on [-pi, pi), bin the poses (Eq. 26).

    ``samples_per_joint ** n`` poses are evaluated, in chunks to bound memory.
    """
    n = kin.n
    axis = -np.pi + (np.arange(samples_per_joint) + 0.5) * (2 * np.pi / samples_per_joint)
    total = samples_per_joint ** n
    out = np.zeros(grid.shape, dtype=bool)
    for start in range(0, total, chunk):
        ids = np.arange(start, min(total, start + chunk))
        theta = np.empty((len(ids), n))
        rem = ids
        for j in range(n - 1, -1, -1):
            theta[:, j] = axis[rem % samples_per_joint]
            rem = rem // samples_per_joint
        poses = forward(kin, theta, np.full(len(ids), psi0))
        out |= bin_poses(grid, poses)
    return out


def prune_free(grid: GridSpec, free: np.ndarray, attitudes, keeps) -> tuple[np.ndarray, int]:
    """The cells of ``free`` for which ``keeps(centres (k, 3), psi0) -> (k,) bool`` holds at every
    attitude, and how many were removed. A cell dropped at one attitude is not tested at the
    next (constraints on PGRS: Eq. 3's unreachable regions removed from Eq. 22's set)."""
    flat = np.flatnonzero(free)
    centres = grid.centre_of(np.stack(np.unravel_index(flat, grid.shape), axis=-1))
    alive = np.ones(len(flat), dtype=bool)
    for psi0 in np.atleast_1d(attitudes):
        idx = np.flatnonzero(alive)
        if len(idx) == 0:
            break
        alive[idx[~np.asarray(keeps(centres[idx], float(psi0)), dtype=bool)]] = False
    out = np.zeros(grid.total, dtype=bool)
    out[flat[alive]] = True
    return out.reshape(grid.shape), int((~alive).sum())
