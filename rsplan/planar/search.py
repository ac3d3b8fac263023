"""A* on the rasterized PGRS and the cut of its cell path into straight segments (paper §III).

Metric. The search runs in the scaled space (x_e, y_e, rho * Psi_e) with
rho = a_g,x / a_g,Psi (m per rad), which makes every grid cell a cube: for the paper grid
rho = 0.2 m / 0.0875 rad = 2.286 m/rad. Edges join the 26 neighbours of a cell; an edge costs
its Euclidean length in the scaled space (one cell: a_g,x; a face diagonal: sqrt(2) a_g,x; a
body diagonal: sqrt(3) a_g,x). The heuristic is the 26-connected grid distance to each goal cell
plus that cell's straight-line cost to the exact goal (exact without obstacles, admissible and
consistent), so A* returns a shortest cell path; ties go to the deeper node.

Start and goal are the exact poses, not cell centres: the search starts from every PGRS cell
of the 4 x 4 x 4 block around the start whose centre the start sees in a straight line inside the
continuous PGRS, and likewise for the goal. The cell path is then cut into the fewest straight
segments (breadth-first over the path's points) whose every point lies in the continuous PGRS,
certified along each segment by :func:`rsplan.planar.attitude.segment_in_pgrs`.
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from rsplan.planar.attitude import Annulus, segment_in_pgrs, segments_in_pgrs
from rsplan.core.grid import GridSpec

OFFSETS = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)
                     if (i, j, k) != (0, 0, 0)])


@dataclass(frozen=True)
class SearchResult:
    """Outcome of one A* leg.

    Attributes:
      cells: (m, 3) cell indices from start to goal, or None when there is no path.
      expanded: number of cells expanded.
    """

    cells: np.ndarray | None
    expanded: int


def psi_scale(grid: GridSpec) -> float:
    """rho, m per rad: the factor that makes grid cells cubes in the search metric."""
    g = grid.cell_size
    return float(g[0] / g[2])


def scaled(grid: GridSpec, poses) -> np.ndarray:
    poses = np.asarray(poses, dtype=float)
    return poses * np.array([1.0, 1.0, psi_scale(grid)])


def _heuristic(strides, cell_size, goals, goal_costs, goal_point):
    """h(flat cell ids) of :func:`astar` (cells padded by one, flattened with ``strides``)."""
    cube = bool(np.allclose(cell_size, cell_size[0], rtol=1e-12, atol=0.0))
    goal_pts = goals * cell_size
    target = None if goal_point is None else np.asarray(goal_point, float)

    def h_of(flat_ids):
        i, r = np.divmod(flat_ids, strides[0])
        j, k = np.divmod(r, strides[1])
        pts = np.stack([i - 1, j - 1, k - 1], axis=-1) * cell_size
        if not cube:
            if target is not None:
                return np.linalg.norm(pts - target, axis=-1)
            # Straight-line distance to each goal cell plus its cost: admissible with several
            # goal cells (the distance to the first one alone is not).
            return np.min(np.linalg.norm(pts[:, None, :] - goal_pts[None, :, :], axis=-1)
                          + goal_costs[None, :], axis=1)
        # The 26-connected grid distance to each goal cell plus that cell's cost to the goal:
        # exact without obstacles, so admissible, and consistent as a min of consistent terms.
        return np.min(octile(pts[:, None, :] - goal_pts[None, :, :], cell_size[0])
                      + goal_costs[None, :], axis=1)

    return h_of


def astar(free: np.ndarray, starts, goals, cell_size: np.ndarray, goal_point=None,
          start_costs=None, goal_costs=None) -> SearchResult:
    """A* over a boolean grid, 26-connected.

    Args:
      free: (nx, ny, nz) boolean traversable cells.
      starts: (s, 3) seed cells; start_costs (s,) their initial cost (default 0).
      goals: (t, 3) goal cells; goal_costs (t,) cost from each goal cell to the true goal.
      cell_size: (3,) edge lengths of a cell in the metric space.
      goal_point: (3,) point in the metric space, in cell-index units scaled by cell_size,
        toward which the heuristic points when cells are not cubes; admissible when each goal
        cost is at least its cell's distance to goal_point (default: the nearest goal cell,
        counting its goal cost).
    """
    nx, ny, nz = free.shape
    padded = np.zeros((nx + 2, ny + 2, nz + 2), dtype=bool)
    padded[1:-1, 1:-1, 1:-1] = free
    flat_free = padded.ravel()
    strides = np.array([(ny + 2) * (nz + 2), nz + 2, 1])
    starts = np.atleast_2d(np.asarray(starts, dtype=int))
    goals = np.atleast_2d(np.asarray(goals, dtype=int))
    if len(starts) == 0 or len(goals) == 0:
        return SearchResult(None, 0)
    start_costs = np.zeros(len(starts)) if start_costs is None else np.asarray(start_costs, float)
    goal_costs = np.zeros(len(goals)) if goal_costs is None else np.asarray(goal_costs, float)
    goal_extra = {int((g + 1) @ strides): float(c) for g, c in zip(goals, goal_costs)}
    h_of = _heuristic(strides, cell_size, goals, goal_costs, goal_point)
    offs = OFFSETS @ strides
    costs = np.linalg.norm(OFFSETS * cell_size, axis=1)

    # Sparse bookkeeping: A* touches a few thousand cells of a grid of ~10^5-10^6.
    gscore: dict[int, float] = {}
    parent: dict[int, int] = {}
    closed = np.zeros(flat_free.size, dtype=bool)  # calloc'd: free until touched
    heap: list = []
    counter = 0
    seeds = (starts + 1) @ strides
    for f, c, hh in zip(seeds.tolist(), start_costs.tolist(), h_of(seeds).tolist()):
        if flat_free[f] and c < gscore.get(f, np.inf):
            gscore[f] = c
            heapq.heappush(heap, (c + hh, -c, counter, f))
            counter += 1
    best_goal, best_total = -1, np.inf
    expanded = 0
    inf = float("inf")
    while heap:
        fval, _, _, cur = heapq.heappop(heap)
        if closed[cur]:
            continue
        if fval >= best_total:
            break
        closed[cur] = True
        expanded += 1
        gcur = gscore[cur]
        if cur in goal_extra and gcur + goal_extra[cur] < best_total:
            best_goal, best_total = cur, gcur + goal_extra[cur]
        nb = cur + offs
        ok = flat_free[nb] & ~closed[nb]
        cand, tent = [], []
        for node, t in zip(nb[ok].tolist(), (gcur + costs[ok]).tolist()):
            if t < gscore.get(node, inf):
                gscore[node] = t
                parent[node] = cur
                cand.append(node)
                tent.append(t)
        if not cand:
            continue
        fs = np.asarray(tent) + h_of(np.asarray(cand, dtype=np.int64))
        # Ties on f go to the deeper node: 26-connected grids have many equally short paths.
        for fv, gv, node in zip(fs.tolist(), tent, cand):
            heapq.heappush(heap, (fv, -gv, counter, node))
            counter += 1
    if best_goal < 0:
        return SearchResult(None, expanded)
    return SearchResult(_cells_back(best_goal, parent, strides), expanded)


def _cells_back(goal: int, parent: dict, strides) -> np.ndarray:
    """(m, 3) cell indices from the seed to ``goal`` along ``parent`` (padded flat ids)."""
    path = [goal]
    while path[-1] in parent:
        path.append(parent[path[-1]])
    i, r = np.divmod(np.array(path[::-1], dtype=np.int64), strides[0])
    j, k = np.divmod(r, strides[1])
    return np.stack([i - 1, j - 1, k - 1], axis=-1).astype(int)


def octile(delta: np.ndarray, cell: float) -> np.ndarray:
    """Shortest 26-connected path length over a free grid of cubes of side ``cell`` (..., 3).

    With |delta| sorted as d1 >= d2 >= d3 (in cells): sqrt(3) d3 + sqrt(2) (d2 - d3) + (d1 - d2).
    """
    a = np.abs(delta)
    mx = a.max(axis=-1)
    mn = a.min(axis=-1)
    md = a.sum(axis=-1) - mx - mn
    return (np.sqrt(3.0) - np.sqrt(2.0)) * mn + (np.sqrt(2.0) - 1.0) * md + mx


def _neighbourhood(grid: GridSpec, pose) -> np.ndarray:
    """The 4 x 4 x 4 block of cells around ``pose`` (up to 64): every cell whose centre lies
    within 1.5 cells of the pose on each axis."""
    idx = np.floor((np.asarray(pose) + np.asarray(grid.size) / 2.0) / grid.cell_size - 0.5).astype(int)
    cand = np.array([(idx[0] + i, idx[1] + j, idx[2] + k)
                     for i in (0, 1) for j in (0, 1) for k in (0, 1)] +
                    [(idx[0] + i, idx[1] + j, idx[2] + k)
                     for i in (-1, 2) for j in (-1, 0, 1, 2) for k in (-1, 0, 1, 2)] +
                    [(idx[0] + i, idx[1] + j, idx[2] + k)
                     for i in (0, 1) for j in (-1, 2) for k in (-1, 0, 1, 2)] +
                    [(idx[0] + i, idx[1] + j, idx[2] + k)
                     for i in (0, 1) for j in (0, 1) for k in (-1, 2)])
    shape = np.asarray(grid.shape)
    ok = np.all((cand >= 0) & (cand < shape), axis=1)
    return cand[ok]


def attach(grid: GridSpec, free, an: Annulus, pose, practical, rho) -> tuple[np.ndarray, np.ndarray]:
    """Free cells near ``pose`` that the pose sees inside the continuous PGRS, and their costs."""
    cells = _neighbourhood(grid, pose)
    cells = cells[free[cells[:, 0], cells[:, 1], cells[:, 2]]] if len(cells) else cells
    if len(cells) == 0:
        return np.zeros((0, 3), dtype=int), np.zeros(0)
    centres = grid.centre_of(cells)
    seen = segments_in_pgrs(an, np.broadcast_to(pose, centres.shape), centres, *practical)
    if not np.any(seen):
        return np.zeros((0, 3), dtype=int), np.zeros(0)
    scale = np.array([1.0, 1.0, rho])
    keep = cells[seen]
    cost = np.linalg.norm((centres[seen] - pose) * scale, axis=1)
    order = np.lexsort(keep.T[::-1])
    return keep[order], cost[order]


@dataclass(frozen=True)
class Leg:
    """A searched leg between two exact poses: the points of its cell path, ends exact."""

    points: np.ndarray | None  # (m, 3) poses: start, cell centres..., goal
    expanded: int


def search_leg(grid: GridSpec, free: np.ndarray, an: Annulus, start, goal, practical) -> Leg:
    """A* from the exact pose ``start`` to the exact pose ``goal`` through ``free`` cells."""
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    if segment_in_pgrs(an, start, goal, *practical) and np.all(np.abs(goal - start) <= grid.cell_size):
        return Leg(np.array([start, goal]), 0)
    rho = psi_scale(grid)
    s_cells, s_cost = attach(grid, free, an, start, practical, rho)
    g_cells, g_cost = attach(grid, free, an, goal, practical, rho)
    if len(s_cells) == 0 or len(g_cells) == 0:
        return Leg(None, 0)
    metric_cell = np.array([grid.cell_size[0], grid.cell_size[1], grid.cell_size[2] * rho])
    goal_idx = (goal + np.asarray(grid.size) / 2.0) / grid.cell_size - 0.5
    res = astar(free, s_cells, g_cells, metric_cell, goal_point=goal_idx * metric_cell,
                start_costs=s_cost, goal_costs=g_cost)
    if res.cells is None:
        return Leg(None, res.expanded)
    centres = grid.centre_of(res.cells)
    return Leg(np.vstack([start, centres, goal]), res.expanded)


def fewest_segments(an: Annulus, points: np.ndarray, practical, rho: float) -> list[int] | None:
    """Indices into ``points`` of the fewest straight segments that stay in the continuous PGRS.

    Breadth-first over the path's points: layer k holds the points reachable with k segments
    (segments only go forward along the path). Among cuts with the fewest segments, the
    shortest (in the search metric) is kept. Returns None when the last point cannot be reached
    at all, e.g. when a diagonal step between two cell centres leaves the continuous PGRS and
    no longer segment jumps over it.
    """
    m = len(points)
    scale = np.array([1.0, 1.0, rho])
    dist = np.full(m, np.inf)
    layer = np.full(m, -1)
    parent = np.full(m, -1)
    layer[0], dist[0] = 0, 0.0
    frontier = [0]
    k = 0
    while frontier and layer[m - 1] < 0:
        k += 1
        todo = np.flatnonzero(layer < 0)
        fr = np.asarray(frontier)
        I, J = np.meshgrid(fr, todo, indexing="ij")
        pairs = I < J
        I, J = I[pairs], J[pairs]
        if len(I) == 0:
            break
        ok = segments_in_pgrs(an, points[I], points[J], *practical)
        I, J = I[ok], J[ok]
        d = dist[I] + np.linalg.norm((points[J] - points[I]) * scale, axis=1)
        # For each newly reached point keep the shortest way in (ties: the smaller index).
        order = np.lexsort((I, d, J))
        nxt = []
        for i, j, dd in zip(I[order], J[order], d[order]):
            if layer[j] < 0:
                layer[j], dist[j], parent[j] = k, dd, i
                nxt.append(int(j))
        frontier = nxt
    if layer[m - 1] < 0:
        return None
    cut = [m - 1]
    while cut[-1] != 0:
        cut.append(int(parent[cut[-1]]))
    return cut[::-1]
