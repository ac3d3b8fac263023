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
:func:`rsplan.trajectory.integrate`; if that leaves the limits, the margin grows and the search
runs again.

Objectives: "length" (shortest path under the limit, the default) and "peak" (smallest peak
|Psi0 - Psi0_start|, ties by length).
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from .attitude import Annulus, segments_in_pgrs
from .grid import GridSpec
from .kinematics import Kinematics, forward, jacobians, wrap_angle
from .redundancy import joint_rates
from .search import _OFFSETS, _attach, octile, psi_scale


SIGMA_FLOOR = 0.01  # smallest singular value of J_g a search state may have
MAX_EXPANSIONS = 30_000  # states a search may expand (about 20 s here) before it gives up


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


def _det_sign(kin: Kinematics, theta, psi0) -> float:
    """Sign of det J_g for a square J_g (n = 3), else 0 (no sign test)."""
    if kin.n != 3:
        return 0.0
    return float(np.sign(np.linalg.det(jacobians(kin, theta, psi0).Jg)))


def _regular(kin: Kinematics, Jg, sigma_floor: float, det_sign: float) -> np.ndarray:
    """States away from dynamic singularities: sigma_min(J_g) >= floor and, for a square J_g,
    det J_g of the start's sign. Sampled states on both sides of the singular surface can each
    have a comfortable sigma_min while the straight motion between them crosses sigma = 0; the
    sign test keeps the whole search on the start's side."""
    ok = np.linalg.svd(Jg, compute_uv=False)[..., -1] >= sigma_floor
    if det_sign != 0.0:
        ok &= np.sign(np.linalg.det(Jg)) == det_sign
    return ok


def _joint_rates(kin: Kinematics, theta, psi0, dxi):
    """d theta and d Psi0 for pose steps dxi at configurations (theta, psi0), batched, resolved
    like the trajectory's (rsplan.redundancy.joint_rates with ``kin.redundancy``)."""
    dth, dpsi, _ = joint_rates(kin, theta, psi0, dxi, kin.redundancy, with_sigma=False)
    return dth, dpsi


def _pose_delta(target, pose):
    d = target - pose
    d[..., 2] = wrap_angle(d[..., 2])
    return d


def integrate_straight(kin: Kinematics, theta0, psi00, a, b, *, steps: int):
    """RK4 of (theta, Psi0) along straight segments a -> b[j] (batched over j), in ``steps``.

    Returns theta (k, steps+1, n), psi0 (k, steps+1).
    """
    b = np.atleast_2d(b)
    k = len(b)
    dxi = (b - a[None, :]) / steps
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


def attitude_astar(kin: Kinematics, grid: GridSpec, free: np.ndarray, an: Annulus, start, theta0,
                   psi0_start: float, goal, bounds: tuple[float, float], *, margin: float,
                   bin_width: float, objective: str = "length", sigma_floor: float = SIGMA_FLOOR,
                   max_expansions: int = MAX_EXPANSIONS) -> AttitudePath | None:
    """A* over (cell, Psi0 bin) from the exact start state to the exact goal pose.

    States whose configuration has a smallest singular value of J_g below ``sigma_floor`` are
    not entered: the search routes around dynamic singularities.
    """
    lo, hi = bounds[0] + margin, bounds[1] - margin
    if not lo <= psi0_start <= hi:
        return None
    det_sign = _det_sign(kin, theta0, psi0_start)
    rho = psi_scale(grid)
    metric = np.array([grid.cell_size[0], grid.cell_size[1], grid.cell_size[2] * rho])
    cube = bool(np.allclose(metric, metric[0], rtol=1e-12))
    scale = np.array([1.0, 1.0, rho])
    shape = np.asarray(grid.shape)
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)
    practical = bounds

    s_cells, _ = _attach(grid, free, an, start, practical, rho)
    g_cells, g_cost = _attach(grid, free, an, goal, practical, rho)
    if len(s_cells) == 0 or len(g_cells) == 0:
        return None
    goal_cost = {tuple(c): float(x) for c, x in zip(g_cells, g_cost)}
    goal_pts = g_cells * metric
    step_cost = np.linalg.norm(_OFFSETS * metric, axis=1)

    def h(cells):
        pts = np.atleast_2d(cells) * metric
        if not cube:
            gp = ((goal + np.asarray(grid.size) / 2) / grid.cell_size - 0.5) * metric
            return np.linalg.norm(pts - gp, axis=-1)
        return np.min(octile(pts[:, None, :] - goal_pts[None], metric[0]) + g_cost[None], axis=1)

    # Node storage: parallel lists; key (cell tuple, bin) -> node id.
    cells_l, theta_l, psi_l, g_l, peak_l, parent_l = [], [], [], [], [], []
    best: dict = {}
    heap: list = []
    counter = 0

    def push(cell, th, ps, g, peak, parent):
        nonlocal counter
        key = (cell, int(np.floor((ps - lo) / bin_width)))
        old = best.get(key)
        prio_g = (peak, g) if objective == "peak" else (g, peak)
        if old is not None:
            og = (peak_l[old], g_l[old]) if objective == "peak" else (g_l[old], peak_l[old])
            if og <= prio_g:
                return
        nid = len(cells_l)
        cells_l.append(cell)
        theta_l.append(th)
        psi_l.append(ps)
        g_l.append(g)
        peak_l.append(peak)
        parent_l.append(parent)
        best[key] = nid
        hh = float(h(np.array(cell))[0])
        f = (peak, g + hh) if objective == "peak" else (g + hh, peak)
        heapq.heappush(heap, (f, counter, nid, key))
        counter += 1

    # Seed: straight from the exact start to nearby cells, integrated.
    centres = grid.centre_of(s_cells)
    ths, pss = integrate_straight(kin, theta0, psi0_start, start, centres, steps=4)
    for c, cen, th, ps in zip(s_cells, centres, ths, pss):
        if np.all((ps >= lo) & (ps <= hi)):
            push(tuple(int(x) for x in c), th[-1], float(ps[-1]),
                 float(np.linalg.norm((cen - start) * scale)), float(np.max(np.abs(ps - psi0_start))), -1)
    closed = set()
    expanded = 0
    best_goal, best_f = -1, None
    while heap:
        f, _, nid, key = heapq.heappop(heap)
        if best.get(key) != nid or key in closed:
            continue
        if best_f is not None and f >= best_f:
            break
        closed.add(key)
        expanded += 1
        if expanded > max_expansions:
            if best_goal < 0:
                raise SearchBudgetExceeded(expanded - 1)
            break  # keep the best path found so far (optimal only when the heap ran dry)
        cell = cells_l[nid]
        th, ps, g, peak = theta_l[nid], psi_l[nid], g_l[nid], peak_l[nid]
        if cell in goal_cost:
            # Finish with the straight attach segment to the exact goal.
            cen = grid.centre_of(cell)
            ths_, pss_ = integrate_straight(kin, th, ps, cen, goal[None], steps=4)
            if np.all((pss_ >= lo) & (pss_ <= hi)):
                pk = max(peak, float(np.max(np.abs(pss_ - psi0_start))))
                gg = g + goal_cost[cell]
                fg = (pk, gg) if objective == "peak" else (gg, pk)
                if best_f is None or fg < best_f:
                    best_goal, best_f = nid, fg
                    best_goal_state = (ths_[0, -1], float(pss_[0, -1]))
        nb = np.asarray(cell) + _OFFSETS
        ok = np.all((nb >= 0) & (nb < shape), axis=1)
        nb, costs = nb[ok], step_cost[ok]
        okf = free[nb[:, 0], nb[:, 1], nb[:, 2]]
        nb, costs = nb[okf], costs[okf]
        if len(nb) == 0:
            continue
        cen = grid.centre_of(cell)
        targets = grid.centre_of(nb)
        dxi = targets - cen
        k1t, k1p = _joint_rates(kin, th, ps, dxi)
        mt, mp = th + k1t / 2, ps + k1p / 2
        k2t, k2p = _joint_rates(kin, mt, mp, dxi)
        nth, nps = th + k2t, ps + k2p
        good = (mp >= lo) & (mp <= hi) & (nps >= lo) & (nps <= hi)
        if not np.any(good):
            continue
        nb, costs, nth, nps, targets = nb[good], costs[good], nth[good], nps[good], targets[good]
        # Pull theta back onto the cell centre at fixed Psi0 (one Newton step on J_theta).
        J = jacobians(kin, nth, nps)
        err = _pose_delta(targets, forward(kin, nth, nps))
        if kin.n == 3:
            nth = nth + np.linalg.solve(J.J_theta, err[..., None])[..., 0]
        else:
            nth = nth + (np.linalg.pinv(J.J_theta) @ err[..., None])[..., 0]
        if sigma_floor > 0:
            # Judge the state that is stored: the configuration after the pull-back.
            regular = _regular(kin, jacobians(kin, nth, nps).Jg, sigma_floor, det_sign)
            nb, costs, nth, nps = nb[regular], costs[regular], nth[regular], nps[regular]
        for c, t_, p_, cst in zip(nb, nth, nps, costs):
            pk = max(peak, abs(float(p_) - psi0_start))
            push(tuple(int(x) for x in c), t_, float(p_), g + float(cst), pk, nid)
    if best_goal < 0:
        return None
    chain = [best_goal]
    while parent_l[chain[-1]] >= 0:
        chain.append(parent_l[chain[-1]])
    chain.reverse()
    pts = [start] + [grid.centre_of(cells_l[i]) for i in chain] + [goal]
    thetas = [np.asarray(theta0, float)] + [theta_l[i] for i in chain] + [best_goal_state[0]]
    psis = [psi0_start] + [psi_l[i] for i in chain] + [best_goal_state[1]]
    psis = np.array(psis)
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
    det_sign = _det_sign(kin, path.theta[0], path.psi0[0])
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
        ok = np.all((pss >= lo) & (pss <= hi), axis=1) & (np.abs(pss[:, -1] - path.psi0[cand]) <= margin)
        if sigma_floor > 0 and ok.any():
            reg = _regular(kin, jacobians(kin, ths[ok], pss[ok]).Jg, sigma_floor, det_sign)
            ok[np.flatnonzero(ok)] = np.all(reg, axis=1)
        if not ok.any():
            ok[cand == i + 1] = True
        j_idx = int(np.max(np.flatnonzero(ok)))
        j = int(cand[j_idx])
        th, ps = ths[j_idx, -1], float(pss[j_idx, -1])
        cut.append(j)
        i = j
    return cut, th, ps
