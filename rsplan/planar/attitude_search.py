"""Attitude-aware search: keep the predicted base attitude inside its limits along the path.

With zero momentum the system is driftless: along a task-space path xi(s),
d Psi0 / ds = J_bm J_g^-1 xi'(s) (Eq. 53-55) does not depend on how fast the path is travelled,
so the timing law (a5, Eq. 41) cannot steer the base; the path is the lever.

Design: A* over states (cell, Psi0 bin). A state carries the full configuration (theta, Psi0)
reached along its best parent chain. An edge to one of the 26 neighbouring PGRS cells is
integrated with the midpoint rule, d theta = J_g^-1 d xi and d Psi0 = J_bm d theta; an edge is
kept only when Psi0 stays inside [lo + margin, hi - margin] at its midpoint and end. After each
step the configuration is pulled back onto the cell centre by one Newton step at fixed Psi0, so
that theta stays consistent with the pose it stands for; Psi0 keeps its integrated value.
States are merged by Psi0 bins of ``bin_width``: two arrivals in one cell with base attitudes in
the same bin count as the same state (the first, cheapest, wins).

The resulting cell path is then cut into straight segments greedily (the farthest point that
the current point sees inside the continuous PGRS with Psi0 inside the limits, integrated along
the straight segment from the current state), and the whole path is re-integrated exactly by
:func:`rsplan.planar.trajectory.integrate`; if that leaves the limits, the margin grows and the search
runs again.

Objectives: "length" (shortest path under the limit, the default) and "peak" (smallest peak
|Psi0 - Psi0_start|, ties by length).
"""
from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from rsplan.planar.attitude import Annulus, segments_in_pgrs
from rsplan.core.grid import GridSpec
from rsplan.planar.kinematics import (Kinematics, forward, generalized_jacobian, jacobians, smallest_singular_value,
    theta_jacobian, wrap_angle)
from rsplan.planar import edge_kernel
from rsplan.planar.redundancy import joint_rates, kernel_constants
from rsplan.planar.search import OFFSETS, attach, octile, psi_scale
from rsplan.core.errors import JointLimitError, SingularityError
from rsplan.planar.trajectory import Trajectory, timed_trajectory


SIGMA_FLOOR = 0.01  # smallest singular value of J_g a search state may have
MAX_EXPANSIONS = 30_000  # states a search may expand (about 20 s here) before it gives up
PROGRESS_EVERY = 50  # states between two progress calls of the search (the console throttles what it prints)
MARGINS_DEG = (0.1, 0.3, 1.0)  # margins to the base limit tried in turn (attitude_route)
BIN_DEG = (0.25, 1.0)  # Psi0 bin width of a search state: BIN_SHARE of the practical range, within these
BIN_SHARE = 1 / 50
LIMIT_MARGIN_DEG = 0.5  # how far inside its range the search, the cut and the merge keep a joint


class SearchBudgetExceeded(Exception):
    """The attitude-aware search expanded ``MAX_EXPANSIONS`` states without reaching the goal:
    no verdict about the task can be drawn from it."""

    def __init__(self, expanded: int):
        super().__init__(f"the attitude-aware search gave up after {expanded} states")
        self.expanded = expanded


@dataclass(frozen=True)
class AttitudePath:
    """A path found by the attitude-aware search.

    Attributes:
      points: (m, 3) poses: start, cell centres..., goal.
      theta: (m, n) configurations predicted at the points; psi0: (m,) base attitudes.
      expanded: states expanded.
      peak: largest |Psi0 - Psi0_start| over the points, rad.
    """

    points: np.ndarray
    theta: np.ndarray
    psi0: np.ndarray
    expanded: int
    peak: float


def start_side(kin: Kinematics, theta, psi0) -> float:
    """The sign of det J_g at the start configuration (0 where the kind defines none)."""
    return float(kin.kind.det_sign(jacobians(kin, theta, psi0).Jg))


def regular(kin: Kinematics, Jg, sigma_floor: float, det_sign: float) -> np.ndarray:
    """States away from dynamic singularities: sigma_min(J_g) >= floor and, where J_g has a
    determinant, det J_g of the start's sign ``det_sign`` (0: no sign test). Sampled states on
    both sides of the singular surface can each have a comfortable sigma_min while the straight
    motion between them crosses sigma = 0; the sign test keeps the whole search on the start's
    side."""
    ok = smallest_singular_value(Jg) >= sigma_floor
    if det_sign != 0.0:
        ok &= kin.kind.det_sign(Jg) == det_sign
    return ok


def _joint_rates(kin: Kinematics, theta, psi0, dxi):
    """d theta and d Psi0 for pose steps dxi at configurations (theta, psi0), batched, resolved
    like the trajectory's (rsplan.planar.redundancy.joint_rates)."""
    dth, dpsi, _ = joint_rates(kin, theta, psi0, dxi, with_sigma=False)
    return dth, dpsi


def _pose_delta(target, pose):
    d = target - pose
    d[..., 2] = wrap_angle(d[..., 2])
    return d


def integrate_straight(kin: Kinematics, theta0, psi00, a, b, *, steps: int):
    """RK4 of (theta, Psi0) along straight segments a -> b[j] (batched over j), in ``steps``
    (compiled, rsplan.planar.edge_kernel.straight, where the chain's kind has a kernel).

    Returns theta (k, steps+1, n), psi0 (k, steps+1).
    """
    b = np.atleast_2d(b)
    k = len(b)
    dxi = (b - a[None, :]) / steps
    if kin.kind.edge_kernel is not None and edge_kernel.available():
        return edge_kernel.straight(np.ascontiguousarray(theta0, dtype=float), float(psi00),
                                    np.ascontiguousarray(dxi, dtype=float), int(steps),
                                    edge_kernel.MODE_CODES[kin.redundancy],
                                    *kernel_constants(kin))
    th = np.broadcast_to(theta0, (k, kin.n)).copy()
    ps = np.full(k, float(psi00))
    ths, pss = [th.copy()], [ps.copy()]
    for _ in range(steps):
        k1t, k1p = _joint_rates(kin, th, ps, dxi)
        k2t, k2p = _joint_rates(kin, th + k1t / 2, ps + k1p / 2, dxi)
        k3t, k3p = _joint_rates(kin, th + k2t / 2, ps + k2p / 2, dxi)
        k4t, k4p = _joint_rates(kin, th + k3t, ps + k3p, dxi)
        th = th + (k1t + 2 * k2t + 2 * k3t + k4t) / 6
        ps = ps + (k1p + 2 * k2p + 2 * k3p + k4p) / 6
        ths.append(th.copy())
        pss.append(ps.copy())
    return np.stack(ths, axis=1), np.stack(pss, axis=1)


class _States:
    """The search's states, kept in parallel lists, merged by (cell, Psi0 bin): a new arrival
    replaces the stored one only when it is better under the objective ("length": (g, peak),
    "peak": (peak, g), compared as tuples)."""

    def __init__(self, lo: float, bin_width: float, objective: str, h):
        self.lo, self.bin_width, self.objective, self.h = lo, bin_width, objective, h
        self.cell, self.theta, self.psi, self.g, self.peak, self.parent = [], [], [], [], [], []
        self.best: dict = {}
        self.heap: list = []
        self.counter = 0

    def order(self, g: float, peak: float) -> tuple:
        return (peak, g) if self.objective == "peak" else (g, peak)

    def push(self, cell, th, ps, g, peak, parent, hh: float | None = None):
        """Store the state unless its (cell, bin) holds a better one; ``hh`` its heuristic (computed
        here when not given)."""
        key = (cell, int(np.floor((ps - self.lo) / self.bin_width)))
        old = self.best.get(key)
        if old is not None and self.order(self.g[old], self.peak[old]) <= self.order(g, peak):
            return
        nid = len(self.cell)
        self.cell.append(cell)
        self.theta.append(th)
        self.psi.append(ps)
        self.g.append(g)
        self.peak.append(peak)
        self.parent.append(parent)
        self.best[key] = nid
        if hh is None:
            hh = float(self.h(np.array(cell))[0])
        f = (peak, g + hh) if self.objective == "peak" else (g + hh, peak)
        heapq.heappush(self.heap, (f, self.counter, nid, key))
        self.counter += 1

    def push_edges(self, cells, thetas, psis, g0: float, peak0: float, psi_start: float, parent: int, hs):
        """:meth:`push` for each edge of one expansion, in order (the same states, in fewer
        Python operations: the search's inner loop)."""
        lo, bw, best, gl, pl, by_peak = self.lo, self.bin_width, self.best, self.g, self.peak, self.objective == "peak"
        for c, th, ps, cost, hh in zip(cells, thetas, psis, *hs):
            c = tuple(c)
            key = (c, math.floor((ps - lo) / bw))
            g, peak = g0 + cost, max(peak0, abs(ps - psi_start))
            old = best.get(key)
            if old is not None and ((pl[old], gl[old]) <= (peak, g) if by_peak else (gl[old], pl[old]) <= (g, peak)):
                continue
            nid = len(self.cell)
            self.cell.append(c)
            self.theta.append(th)
            self.psi.append(ps)
            gl.append(g)
            pl.append(peak)
            self.parent.append(parent)
            best[key] = nid
            heapq.heappush(self.heap, ((peak, g + hh) if by_peak else (g + hh, peak), self.counter, nid, key))
            self.counter += 1

    def chain_to(self, nid: int) -> list[int]:
        """State ids from the first seed to ``nid``."""
        out = [nid]
        while self.parent[out[-1]] >= 0:
            out.append(self.parent[out[-1]])
        return out[::-1]


def within_ranges(kin: Kinematics, theta, margin: float = None) -> np.ndarray:
    """(...) the configurations (continuous angles, as integrated) inside every joint range by
    ``margin`` rad (default LIMIT_MARGIN_DEG: the search and the cut integrate coarsely, and the
    exact trajectory must not then touch an end the coarse steps missed)."""
    ranges = kin.chain.joint_ranges
    if ranges is None:
        return np.ones(np.shape(theta)[:-1], dtype=bool)
    m = np.radians(LIMIT_MARGIN_DEG) if margin is None else margin
    return np.all((theta >= ranges[:, 0] + m) & (theta <= ranges[:, 1] - m), axis=-1)


def _edges(kin: Kinematics, grid: GridSpec, free: np.ndarray, cells, th, ps, lo, hi, step_cost,
           sigma_floor: float, det_sign: float):
    """The states reachable in one step to a free neighbour from states (cells (K, 3), theta
    (K, n), Psi0 (K,)), all edges at once: each integrated with the midpoint rule, kept while
    Psi0 stays in [lo, hi] and the joints inside their ranges at its midpoint and end, theta
    pulled back onto the neighbour's centre at fixed Psi0 (one Newton step), and the stored
    configuration regular (:func:`regular`) and inside the ranges. Returns (parent index (m,),
    cells (m, 3), costs (m,), theta (m, n), psi0 (m,))."""
    shape = np.asarray(grid.shape)
    k = len(cells)
    nb = (cells[:, None, :] + OFFSETS[None]).reshape(-1, 3)
    parent = np.repeat(np.arange(k), len(OFFSETS))
    costs = np.tile(step_cost, k)
    ok = np.all((nb >= 0) & (nb < shape), axis=1)
    ok[ok] = free[nb[ok, 0], nb[ok, 1], nb[ok, 2]]
    nb, parent, costs = nb[ok], parent[ok], costs[ok]
    if len(nb) == 0:
        return parent, nb, costs, np.zeros((0, kin.n)), np.zeros(0)
    targets = grid.centre_of(nb)
    dxi = targets - grid.centre_of(cells)[parent]
    th0, ps0 = th[parent], ps[parent]
    k1t, k1p = _joint_rates(kin, th0, ps0, dxi)
    mt, mp = th0 + k1t / 2, ps0 + k1p / 2
    k2t, k2p = _joint_rates(kin, mt, mp, dxi)
    nth, nps = th0 + k2t, ps0 + k2p
    good = (mp >= lo) & (mp <= hi) & (nps >= lo) & (nps <= hi) & within_ranges(kin, mt) & within_ranges(kin, nth)
    nb, parent, costs, nth, nps, targets = nb[good], parent[good], costs[good], nth[good], nps[good], targets[good]
    if len(nb) == 0:
        return parent, nb, costs, nth, nps
    nth = nth + kin.kind.correct(theta_jacobian(kin, nth, nps), _pose_delta(targets, forward(kin, nth, nps)))
    # Judge the state that is stored: the configuration after the pull-back.
    keep = within_ranges(kin, nth)
    if sigma_floor > 0:
        keep &= regular(kin, generalized_jacobian(kin, nth, nps)[0], sigma_floor, det_sign)
    return parent[keep], nb[keep], costs[keep], nth[keep], nps[keep]


def compiled_edges(kin: Kinematics, grid: GridSpec, free: np.ndarray, step_cost, lo: float, hi: float,
                   sigma_floor: float, det_sign: float):
    """One state's edges by the compiled kernel (rsplan.planar.edge_kernel), as a function of (cell,
    theta, psi0) returning what :func:`_edges` returns; None where the chain's kind has no kernel
    or numba is missing (the search then uses :func:`_edges`)."""
    if kin.kind.edge_kernel is None or not edge_kernel.available():
        return None
    fn = edge_kernel.edges
    k = kernel_constants(kin)
    beta, T, signs, inertias, hA, hB, vm, kernel, avoid, ranges, reach, damping, zone, gain = k
    const = (np.ascontiguousarray(free, dtype=np.bool_), np.asarray(grid.shape, np.int64),
             np.asarray(grid.size, float), np.asarray(grid.cell_size, float),
             np.ascontiguousarray(OFFSETS, dtype=np.int64), float(lo), float(hi), float(sigma_floor), float(det_sign),
             float(np.radians(LIMIT_MARGIN_DEG)), beta, T, signs, inertias, hA, hB, vm, float(kin.chain.ee_offset),
             kernel, edge_kernel.MODE_CODES[kin.redundancy], avoid, ranges, reach, damping, zone, gain)
    step_cost = np.asarray(step_cost, float)

    def edges(cell, theta, psi0):
        idx, nth, nps = fn(np.asarray(cell, np.int64), np.ascontiguousarray(theta, dtype=float), float(psi0), *const)
        return np.asarray(cell)[None, :] + OFFSETS[idx], step_cost[idx], nth, nps

    return edges


def _seed(kin, grid, st: _States, cells, start, theta0, psi0_start, lo, hi, scale):
    """The first states: straight from the exact start to the attached cells, integrated, kept
    where Psi0 stays in [lo, hi] all the way."""
    centres = grid.centre_of(cells)
    ths, pss = integrate_straight(kin, theta0, psi0_start, start, centres, steps=4)
    for c, cen, th, ps in zip(cells, centres, ths, pss):
        if np.all((ps >= lo) & (ps <= hi)):
            st.push(tuple(int(x) for x in c), th[-1], float(ps[-1]),
                    float(np.linalg.norm((cen - start) * scale)), float(np.max(np.abs(ps - psi0_start))), -1)


def _heuristic(grid: GridSpec, metric, goal, g_cells, g_cost):
    """The search's heuristic: the octile distance to the nearest goal attach cell plus its
    attach cost on a cube metric (else the straight distance to the goal), per cell (k, 3),
    each cell's computed once."""
    cube = bool(np.allclose(metric, metric[0], rtol=1e-12))
    goal_pts = g_cells * metric
    gp = ((goal + np.asarray(grid.size) / 2) / grid.cell_size - 0.5) * metric

    def h_of(cells):
        pts = np.atleast_2d(cells) * metric
        if not cube:
            return np.linalg.norm(pts - gp, axis=-1)
        return np.min(octile(pts[:, None, :] - goal_pts[None], metric[0]) + g_cost[None], axis=1)

    known = np.full(grid.shape, np.nan)

    def h(cells):
        cells = np.atleast_2d(cells)
        out = known[cells[:, 0], cells[:, 1], cells[:, 2]]
        new = np.isnan(out)
        if new.any():
            out[new] = h_of(cells[new])
            known[cells[new, 0], cells[new, 1], cells[new, 2]] = out[new]
        return out

    return h


def attitude_astar(kin: Kinematics, grid: GridSpec, free: np.ndarray, an: Annulus, start, theta0,
                   psi0_start: float, goal, bounds: tuple[float, float], *, margin: float,
                   bin_width: float, objective: str = "length", sigma_floor: float = SIGMA_FLOOR,
                   max_expansions: int = MAX_EXPANSIONS, compiled: bool = True,
                   progress=None) -> AttitudePath | None:
    """A* over (cell, Psi0 bin) from the exact start state to the exact goal pose.

    States whose configuration has a smallest singular value of J_g below ``sigma_floor`` are
    not entered: the search routes around dynamic singularities. Each state's edges come from
    the compiled kernel (rsplan.planar.edge_kernel) where there is one, unless ``compiled`` is False.
    ``progress`` (rsplan.planners.planar.plan's) hears every PROGRESS_EVERY states expanded.
    """
    lo, hi = bounds[0] + margin, bounds[1] - margin
    if not lo <= psi0_start <= hi:
        return None
    det_sign = start_side(kin, theta0, psi0_start)
    rho = psi_scale(grid)
    metric = np.array([grid.cell_size[0], grid.cell_size[1], grid.cell_size[2] * rho])
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)

    s_cells, _ = attach(grid, free, an, start, bounds, rho)
    g_cells, g_cost = attach(grid, free, an, goal, bounds, rho)
    if len(s_cells) == 0 or len(g_cells) == 0:
        return None
    goal_cost = {tuple(c): float(x) for c, x in zip(g_cells, g_cost)}
    step_cost = np.linalg.norm(OFFSETS * metric, axis=1)
    h = _heuristic(grid, metric, goal, g_cells, g_cost)
    st = _States(lo, bin_width, objective, h)
    _seed(kin, grid, st, s_cells, start, theta0, psi0_start, lo, hi, np.array([1.0, 1.0, rho]))
    closed = set()
    expanded = 0
    best_goal, best_f, best_goal_state = -1, None, None
    fast = compiled_edges(kin, grid, free, step_cost, lo, hi, sigma_floor, det_sign) if compiled else None
    while st.heap:
        f, _, nid, key = heapq.heappop(st.heap)
        if st.best.get(key) != nid or key in closed:
            continue
        if best_f is not None and f >= best_f:
            break
        closed.add(key)
        expanded += 1
        if progress is not None and expanded % PROGRESS_EVERY == 0:
            progress(f"attitude-aware search: {expanded} states expanded (budget {max_expansions})",
                     expanded / max_expansions)
        if expanded > max_expansions:
            if best_goal < 0:
                raise SearchBudgetExceeded(expanded - 1)
            break  # keep the best path found so far (optimal only when the heap ran dry)
        cell, th, ps, g, peak = st.cell[nid], st.theta[nid], st.psi[nid], st.g[nid], st.peak[nid]
        if cell in goal_cost:
            # Finish with the straight attach segment to the exact goal.
            ths_, pss_ = integrate_straight(kin, th, ps, grid.centre_of(cell), goal[None], steps=4)
            if np.all((pss_ >= lo) & (pss_ <= hi)) and np.all(within_ranges(kin, ths_)):
                fg = st.order(g + goal_cost[cell], max(peak, float(np.max(np.abs(pss_ - psi0_start)))))
                if best_f is None or fg < best_f:
                    best_goal, best_f = nid, fg
                    best_goal_state = (ths_[0, -1], float(pss_[0, -1]))
        if fast is not None:
            cells, costs, nth, nps = fast(cell, th, ps)
        else:
            _, cells, costs, nth, nps = _edges(kin, grid, free, np.array([cell]), th[None], np.array([ps]), lo, hi,
                                               step_cost, sigma_floor, det_sign)
        st.push_edges(cells.tolist(), nth, nps.tolist(), g, peak, psi0_start, nid, (costs.tolist(), h(cells).tolist()))
    if best_goal < 0:
        return None
    chain = st.chain_to(best_goal)
    pts = [start] + [grid.centre_of(st.cell[i]) for i in chain] + [goal]
    thetas = [np.asarray(theta0, float)] + [st.theta[i] for i in chain] + [best_goal_state[0]]
    psis = np.array([psi0_start] + [st.psi[i] for i in chain] + [best_goal_state[1]])
    return AttitudePath(points=np.array(pts), theta=np.array(thetas), psi0=psis, expanded=expanded,
                        peak=float(np.max(np.abs(psis - psi0_start))))


def cut_with_attitude(kin: Kinematics, an: Annulus, path: AttitudePath, bounds, *, margin: float,
                      step_m: float = 0.05, pgrs_range=None,
                      sigma_floor: float = SIGMA_FLOOR) -> tuple[list[int], np.ndarray, float] | None:
    """Greedy straight cut of ``path``: from the current point, the farthest point it sees inside
    the continuous PGRS[pgrs_range] with the integrated Psi0 inside [lo + margin, hi - margin]
    of ``bounds`` (pgrs_range defaults to bounds), and the smallest singular value of J_g at
    least ``sigma_floor`` along the way. When no farther point qualifies the next point of the
    cell path is taken, provided the straight step to it lies in the continuous PGRS; when even
    that step does not, the cut fails (None). Returns (cut indices, theta, Psi0) with the state
    the straight segments end in, from which a following leg must start."""
    pgrs_range = bounds if pgrs_range is None else pgrs_range
    lo, hi = bounds[0] + margin, bounds[1] - margin
    det_sign = start_side(kin, path.theta[0], path.psi0[0])
    pts = path.points
    m = len(pts)
    rho = 1.0
    cut = [0]
    i, th, ps = 0, path.theta[0], float(path.psi0[0])
    while i < m - 1:
        cand = np.arange(i + 1, m)
        vis = segments_in_pgrs(an, np.broadcast_to(pts[i], (len(cand), 3)), pts[cand], *pgrs_range)
        cand = cand[vis]
        if len(cand) == 0 or cand[0] != i + 1:
            # The step between two neighbouring cell centres can graze the PGRS boundary (the
            # search checks only centres): without it the cut cannot follow the path.
            return None
        length = np.max(np.hypot(*(pts[cand, :2] - pts[i, :2]).T) + rho * np.abs(pts[cand, 2] - pts[i, 2]))
        steps = int(max(4, np.ceil(length / step_m)))
        ths, pss = integrate_straight(kin, th, ps, pts[i], pts[cand], steps=steps)
        # Keep the cut's base attitude close to the searched path's at the point it jumps to:
        # the rest of the path was found feasible from that attitude, and Psi0 is path-dependent.
        ok = (np.all((pss >= lo) & (pss <= hi), axis=1) & (np.abs(pss[:, -1] - path.psi0[cand]) <= margin)
              & np.all(within_ranges(kin, ths), axis=1))
        if sigma_floor > 0 and ok.any():
            reg = regular(kin, generalized_jacobian(kin, ths[ok], pss[ok])[0], sigma_floor, det_sign)
            ok[np.flatnonzero(ok)] = np.all(reg, axis=1)
        if not ok.any():
            ok[cand == i + 1] = True
        j_idx = int(np.max(np.flatnonzero(ok)))
        j = int(cand[j_idx])
        th, ps = ths[j_idx, -1], float(pss[j_idx, -1])
        cut.append(j)
        i = j
    return cut, th, ps


def merge_segments(kin: Kinematics, an: Annulus, corners, keep, theta0, psi0: float, bounds, *, margin: float,
                   pgrs_range, sigma_floor: float = SIGMA_FLOOR, step_m: float = 0.005) -> np.ndarray:
    """Fewer straight segments through ``corners`` (k, 3) (a cut path; ``keep`` (k,) marks the
    corners that must stay, the via poses and the goal): from each corner, the farthest later
    one, up to the next kept corner, that a straight segment reaches inside the continuous
    PGRS[pgrs_range] with Psi0 inside [lo + margin, hi - margin] of ``bounds``, the joints inside
    their ranges and J_g regular all along, integrated from the state reached so far, and from
    whose end state the rest of the cut path still qualifies segment by segment (the
    configuration at a pose depends on the path behind it). The corners are returned as they
    were when no later corner qualifies."""
    pts = np.asarray(corners, dtype=float)
    lo, hi = bounds[0] + margin, bounds[1] - margin
    det_sign = start_side(kin, theta0, psi0)

    def leg(th, ps, i, cand):
        """(ok (m,), end theta (m, n), end Psi0 (m,)) of the straight segments pts[i] -> pts[cand]."""
        vis = segments_in_pgrs(an, np.broadcast_to(pts[i], (len(cand), 3)), pts[cand], *pgrs_range)
        length = np.max(np.hypot(*(pts[cand, :2] - pts[i, :2]).T) + np.abs(pts[cand, 2] - pts[i, 2]))
        ths, pss = integrate_straight(kin, th, ps, pts[i], pts[cand], steps=int(max(4, np.ceil(length / step_m))))
        ok = vis & np.all((pss >= lo) & (pss <= hi), axis=1) & np.all(within_ranges(kin, ths), axis=1)
        if sigma_floor > 0 and ok.any():
            reg = regular(kin, generalized_jacobian(kin, ths[ok], pss[ok])[0], sigma_floor, det_sign)
            ok[np.flatnonzero(ok)] = np.all(reg, axis=1)
        return ok, ths[:, -1], pss[:, -1]

    def rest_qualifies(th, ps, j) -> bool:
        for k in range(j, len(pts) - 1):
            ok, th_, ps_ = leg(th, ps, k, np.array([k + 1]))
            if not ok[0]:
                return False
            th, ps = th_[0], float(ps_[0])
        return True

    out, i, th, ps = [0], 0, np.asarray(theta0, float), float(psi0)
    while i < len(pts) - 1:
        stop = next(k for k in range(i + 1, len(pts)) if keep[k])
        cand = np.arange(i + 1, stop + 1)
        ok, th_end, ps_end = leg(th, ps, i, cand)
        pick = next((m for m in np.flatnonzero(ok)[::-1] if rest_qualifies(th_end[m], float(ps_end[m]), int(cand[m]))),
                    None)
        if pick is None:
            return pts  # nothing qualifies from the merged state: keep the cut
        th, ps, i = th_end[pick], float(ps_end[pick]), int(cand[pick])
        out.append(i)
    return pts[out]


@dataclass(frozen=True)
class Rerouted:
    """An attitude-aware path: its corners, the exact trajectory, the states expanded."""

    waypoints: np.ndarray
    trajectory: Trajectory
    expanded: int


def bin_width(practical) -> float:
    """The Psi0 bin of a search state, rad: a fiftieth of the practical range, within BIN_DEG
    (0.25 deg for a narrow range; 1 deg over 50 deg, where finer bins multiplied the states a
    light-base reach expanded by 6 and found no better path)."""
    lo, hi = np.radians(BIN_DEG)
    return float(np.clip((practical[1] - practical[0]) * BIN_SHARE, lo, hi))


def _legs(kin, grid, free, an, stops, practical, clock, margin, *, theta0, psi0, objective, floor):
    """(corners, states expanded) of the searched and cut legs at one margin; corners None when
    a cut fails; raises _NoPath when a search finds nothing (a larger margin has fewer states)."""
    theta, psi = np.asarray(theta0, float), float(psi0)
    corners = [stops[0]]
    expanded = 0
    for a, b in zip(stops[:-1], stops[1:]):
        path = attitude_astar(kin, grid, free, an, a, theta, psi, b, practical, margin=margin,
                              bin_width=bin_width(practical), objective=objective, sigma_floor=floor,
                              progress=getattr(clock, "progress", None))
        clock.lap("attitude_search")
        if path is None:
            raise _NoPath
        expanded += path.expanded
        bounds = practical
        if objective == "peak":
            # Keep the straight cut within the peak the search achieved (plus the margin).
            bounds = (max(practical[0], psi0 - path.peak - margin), min(practical[1], psi0 + path.peak + margin))
        cut = cut_with_attitude(kin, an, path, bounds, margin=margin / 2, pgrs_range=practical, sigma_floor=floor)
        clock.lap("segments")
        if cut is None:
            return None, expanded
        cut, theta, psi = cut
        corners.extend(path.points[cut[1:]])
        psi = float(psi)
    return corners, expanded


class _NoPath(Exception):
    pass


def attitude_route(kin: Kinematics, grid: GridSpec, free: np.ndarray, an: Annulus, stops, practical, clock, *,
                   theta0, psi0: float, timing, objective: str = "length",
                   sigma_min: float = 0.0) -> Rerouted | None:
    """Attitude-aware legs through ``stops`` (:func:`attitude_astar`, :func:`cut_with_attitude`),
    re-integrated exactly with ``timing`` (a task's [timing], by the quintic: the base attitude
    along a path does not depend on the timing law); the margin grows through
    :data:`MARGINS_DEG` until the exact prediction stays inside the practical range. With a
    singular-value margin (``sigma_min`` > 0) the search and the cut enter no configuration below
    it, and the exact trajectory must keep it too. ``clock.lap`` times "attitude_search",
    "segments" and "integration". Raises :class:`SearchBudgetExceeded`."""
    floor = max(SIGMA_FLOOR, sigma_min)
    expanded = 0
    say = getattr(clock, "progress", None) or (lambda description, fraction=None: None)
    for margin_deg in MARGINS_DEG:
        say(f"attitude-aware search: a path {margin_deg:g} deg inside the base limits")
        try:
            corners, n = _legs(kin, grid, free, an, stops, practical, clock, np.radians(margin_deg),
                               theta0=theta0, psi0=psi0, objective=objective, floor=floor)
        except _NoPath:
            return None
        expanded += n
        if corners is None:
            continue
        say(f"attitude-aware search: merging and integrating the path found ({len(corners) - 1} segments)")
        corners = np.array(corners)
        keep = np.array([any(np.array_equal(c, s) for s in stops[1:]) for c in corners])
        # Merging keeps the practical range, not the peak the "peak" objective achieved: only for "length".
        merged = corners if objective != "length" else merge_segments(
            kin, an, corners, keep, theta0, psi0, practical, margin=np.radians(margin_deg) / 2, pgrs_range=practical,
            sigma_floor=floor)
        clock.lap("segments")
        for waypoints in ([merged, corners] if len(merged) < len(corners) else [corners]):
            try:
                traj = timed_trajectory(kin, waypoints, timing, theta0, psi0)
            except (SingularityError, JointLimitError):
                clock.lap("integration")
                continue
            clock.lap("integration")
            if traj.inside(practical) and traj.keeps_margin(sigma_min):
                return Rerouted(waypoints, traj, expanded)
    return None
