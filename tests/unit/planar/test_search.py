"""A* on boolean grids against an independent Dijkstra, and the cut of the cell path into the
fewest straight segments inside the continuous PGRS (paper §III)."""
from __future__ import annotations

import heapq
import itertools
import math

import numpy as np
import pytest

from rs_helpers import paper_kin
from rsplan.planar.attitude import annulus, pgrs_margin, segment_in_pgrs
from rsplan.core.grid import GridSpec
from rsplan.planar.kinematics import forward
from rsplan.planar.search import astar, fewest_segments, octile, psi_scale, search_leg
from rsplan.planar.spaces import spaces

DEG = math.pi / 180
OFFS = [o for o in itertools.product((-1, 0, 1), repeat=3) if o != (0, 0, 0)]


def dijkstra(free, starts, goals, cell, start_costs, goal_costs):
    """Plain heapq Dijkstra over the 26-connected free cells, from a virtual source joined to
    each start cell (its start cost) to a virtual sink joined from each goal cell (its goal cost)."""
    dist = {}
    heap = []
    for s, c in zip(map(tuple, starts), start_costs):
        if free[s] and c < dist.get(s, np.inf):
            dist[s] = c
            heapq.heappush(heap, (c, s))
    goal_cost = {tuple(g): c for g, c in zip(goals, goal_costs)}
    best = np.inf
    done = set()
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        if u in goal_cost:
            best = min(best, d + goal_cost[u])
        for o in OFFS:
            v = (u[0] + o[0], u[1] + o[1], u[2] + o[2])
            if all(0 <= v[i] < free.shape[i] for i in range(3)) and free[v]:
                nd = d + math.sqrt(sum((o[i] * cell[i]) ** 2 for i in range(3)))
                if nd < dist.get(v, np.inf):
                    dist[v] = nd
                    heapq.heappush(heap, (nd, v))
    return best


def path_cost(cells, free, starts, goals, cell, start_costs, goal_costs):
    cells = np.asarray(cells)
    assert all(free[tuple(c)] for c in cells)
    steps = np.diff(cells, axis=0)
    assert np.all(np.abs(steps) <= 1) and np.all(np.abs(steps).sum(axis=1) > 0)  # 26-neighbours
    si = [i for i, s in enumerate(starts) if tuple(s) == tuple(cells[0])]
    gi = [i for i, g in enumerate(goals) if tuple(g) == tuple(cells[-1])]
    assert si and gi
    return (min(start_costs[i] for i in si) + np.linalg.norm(steps * cell, axis=1).sum()
            + min(goal_costs[i] for i in gi))


CELLS = [np.array([1.0, 1.0, 1.0]), np.array([0.2, 0.2, 0.2]), np.array([1.0, 1.0, 2.5]),
         np.array([0.5, 1.3, 0.8])]


@pytest.mark.parametrize("seed", range(16))
def test_astar_is_shortest(seed):
    rng = np.random.default_rng(seed)
    shape = tuple(rng.integers(5, 10, 3))
    free = rng.random(shape) > rng.uniform(0.1, 0.45)
    cell = CELLS[seed % len(CELLS)]
    idx = np.argwhere(free)
    ns, ng = (1, 1) if seed % 3 == 0 else (int(rng.integers(1, 5)), int(rng.integers(1, 5)))
    starts = idx[rng.choice(len(idx), ns, replace=False)]
    goals = idx[rng.choice(len(idx), ng, replace=False)]
    sc = rng.uniform(0, 1, ns) if ns > 1 else np.zeros(1)
    gc = rng.uniform(0, 1, ng) if ng > 1 else np.zeros(1)
    want = dijkstra(free, starts, goals, cell, sc, gc)
    res = astar(free, starts, goals, cell, start_costs=sc, goal_costs=gc)
    if not np.isfinite(want):
        assert res.cells is None
        return
    assert res.cells is not None and res.expanded > 0
    got = path_cost(res.cells, free, starts, goals, cell, sc, gc)
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_astar_with_a_goal_point_heuristic():
    """The heuristic may aim at an exact goal point when goal costs are distances to it."""
    rng = np.random.default_rng(3)
    for _ in range(10):
        free = rng.random((9, 9, 9)) > 0.3
        cell = np.array([1.0, 1.4, 0.7])
        idx = np.argwhere(free)
        goal_pt = rng.uniform(0, 8, 3) * cell
        near = idx[np.all(np.abs(idx * cell - goal_pt) <= 1.5 * cell, axis=1)]
        if len(near) == 0:
            continue
        gc = np.linalg.norm(near * cell - goal_pt, axis=1)
        starts = idx[:1]
        want = dijkstra(free, starts, near, cell, [0.0], gc)
        res = astar(free, starts, near, cell, goal_point=goal_pt, goal_costs=gc)
        if np.isfinite(want):
            assert path_cost(res.cells, free, starts, near, cell, [0.0], gc) == pytest.approx(want, rel=1e-12)
        else:
            assert res.cells is None


def test_astar_none_when_disconnected():
    free = np.ones((6, 6, 6), dtype=bool)
    free[3] = False  # a wall
    res = astar(free, [(0, 0, 0)], [(5, 5, 5)], np.ones(3))
    assert res.cells is None
    # Not even a body diagonal slips through a full wall; a hole lets the path through.
    free[3, 2, 2] = True
    res = astar(free, [(0, 0, 0)], [(5, 5, 5)], np.ones(3))
    assert res.cells is not None and tuple(res.cells[3]) == (3, 2, 2)
    assert astar(free, np.zeros((0, 3), int), [(5, 5, 5)], np.ones(3)).cells is None
    # A blocked start cell is no start.
    free[0, 0, 0] = False
    assert astar(free, [(0, 0, 0)], [(5, 5, 5)], np.ones(3)).cells is None


def test_astar_straight_line_costs():
    free = np.ones((7, 7, 7), dtype=bool)
    res = astar(free, [(0, 0, 0)], [(6, 6, 6)], np.full(3, 0.2))
    assert len(res.cells) == 7
    np.testing.assert_allclose(path_cost(res.cells, free, [(0, 0, 0)], [(6, 6, 6)], np.full(3, 0.2), [0], [0]),
                               6 * math.sqrt(3) * 0.2)
    np.testing.assert_allclose(octile(np.array([6.0, 2.0, 0.0]) * 0.2, 0.2),
                               0.2 * (2 * math.sqrt(2) + 4))


# --- the leg search and the straight segments, on the paper task ------------------------------

@pytest.fixture(scope="module")
def paper():
    kin = paper_kin()
    an = annulus(kin)
    grid = GridSpec()
    practical = (-20 * DEG, 20 * DEG)
    sp = spaces(grid, an, practical)
    start = forward(kin, np.radians([30, 90, -30]), 0.0)
    via = np.array([2.1, 0.7, -12.5363 * DEG])
    goal = np.array([0.0, -4.0, -90 * DEG])
    return kin, an, grid, practical, sp.pgrs, start, via, goal


def dense_ok(an, a, b, practical, k=4001):
    s = np.linspace(0, 1, k)[:, None]
    return bool(np.all(pgrs_margin(an, a + s * (b - a), *practical) >= 0))


def min_segments(an, points, practical):
    """Fewest segments by exhaustive DP over the same visibility oracle."""
    m = len(points)
    best = [0] + [math.inf] * (m - 1)
    for j in range(1, m):
        for i in range(j):
            if best[i] + 1 < best[j] and segment_in_pgrs(an, points[i], points[j], *practical):
                best[j] = best[i] + 1
    return best[-1]


def _check_leg(an, grid, pgrs, practical, a, b, leg, exhaustive=False):
    pts = leg.points
    assert pts is not None
    np.testing.assert_array_equal(pts[0], a)  # exact poses, not cell centres
    np.testing.assert_array_equal(pts[-1], b)
    for p in pts[1:-1]:
        idx = grid.index_of(p)
        assert pgrs[idx]
        np.testing.assert_allclose(grid.centre_of(idx), p)
    cut = fewest_segments(an, pts, practical, psi_scale(grid))
    assert cut is not None and cut[0] == 0 and cut[-1] == len(pts) - 1
    assert all(i < j for i, j in zip(cut[:-1], cut[1:]))
    for i, j in zip(cut[:-1], cut[1:]):
        assert dense_ok(an, pts[i], pts[j], practical)
    if exhaustive:
        assert len(cut) - 1 == min_segments(an, pts, practical)
    return cut


def test_paper_legs_are_one_segment_each(paper):
    kin, an, grid, practical, pgrs, start, via, goal = paper
    for a, b in [(start, via), (via, goal)]:
        assert dense_ok(an, a, b, practical)  # the straight line is inside ...
        leg = search_leg(grid, pgrs, an, a, b, practical)
        cut = _check_leg(an, grid, pgrs, practical, a, b, leg)
        assert cut == [0, len(leg.points) - 1]  # ... so one segment is the fewest


def test_paper_start_to_goal_without_via(paper):
    """Without the paper's via point the straight start -> goal line is already inside
    PGRS[-20, 20] (so one segment), although it is not the shortest cell path."""
    kin, an, grid, practical, pgrs, start, via, goal = paper
    assert dense_ok(an, start, goal, practical)
    leg = search_leg(grid, pgrs, an, start, goal, practical)
    cut = _check_leg(an, grid, pgrs, practical, start, goal, leg)
    assert cut == [0, len(leg.points) - 1]


@pytest.mark.parametrize("goal_deg", [(1.8, 1.3, -168.0), (-1.4, 0.05, -174.0)])
def test_legs_around_the_unreachable_middle(paper, goal_deg):
    """Goals whose straight line from the start leaves PGRS: several segments, each inside,
    and no fewer than an exhaustive search over the same path points finds."""
    kin, an, grid, practical, pgrs, start, via, goal = paper
    g = np.array([goal_deg[0], goal_deg[1], goal_deg[2] * DEG])
    assert pgrs_margin(an, g, *practical) > 0.1
    assert not dense_ok(an, start, g, practical)
    leg = search_leg(grid, pgrs, an, start, g, practical)
    cut = _check_leg(an, grid, pgrs, practical, start, g, leg, exhaustive=True)
    assert len(cut) >= 3


def test_search_leg_none_when_disconnected(paper):
    kin, an, grid, practical, pgrs, start, via, goal = paper
    walled = pgrs.copy()
    j = grid.index_of([0.0, 2.0, 0.0])[1]
    walled[:, j, :] = False
    assert search_leg(grid, walled, an, start, goal, practical).points is None
    # No PGRS cell near the goal: nothing to attach to.
    assert search_leg(grid, np.zeros_like(pgrs), an, start, goal, practical).points is None


def test_search_leg_direct_within_one_cell(paper):
    kin, an, grid, practical, pgrs, start, via, goal = paper
    b = start + np.array([0.05, -0.05, 0.02])
    leg = search_leg(grid, pgrs, an, start, b, practical)
    assert len(leg.points) == 2 and leg.expanded == 0


def test_fewest_segments_on_a_synthetic_polyline(paper):
    """Points scattered about a straight inside line: one segment; an end that no point sees:
    None."""
    kin, an, grid, practical, pgrs, start, via, goal = paper
    rho = psi_scale(grid)
    line = start + np.linspace(0, 1, 12)[:, None] * (via - start)
    wiggle = line.copy()
    wiggle[1:-1, :2] += 0.05 * np.random.default_rng(0).standard_normal((10, 2))
    assert all(dense_ok(an, wiggle[i], wiggle[i + 1], practical) for i in range(11))
    assert fewest_segments(an, wiggle, practical, rho) == [0, 11]
    assert fewest_segments(an, wiggle[[0, 11]], practical, rho) == [0, 1]
    outside = np.array([7.0, 0.0, np.pi])
    assert pgrs_margin(an, outside, *practical) < 0
    assert fewest_segments(an, np.array([start, outside]), practical, rho) is None
    assert fewest_segments(an, np.array([start, via, outside]), practical, rho) is None
    # An outside point in the middle is simply skipped when its neighbours see each other.
    assert fewest_segments(an, np.array([start, outside, goal]), practical, rho) == [0, 2]
