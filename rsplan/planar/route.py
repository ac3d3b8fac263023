"""§III: a route through the exact stops (start, via poses, goal), leg by leg.

Each leg is an A* search on the free cells (rsplan.planar.search.search_leg) cut into the fewest straight
segments that stay in the continuous PGRS (rsplan.planar.search.fewest_segments). Two repairs keep the
cut honest:

- a diagonal step between two cell centres can leave the continuous PGRS: the cells of the first
  such step are dropped and the leg searched again (up to :data:`MAX_TRIES` times);
- when a constraint removed cells (``cell_checked``), the cut, which sees only the continuous
  PGRS, is split until every segment stays in free cells (rsplan.planar.constraints.segment_in_free).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.planar.attitude import Annulus, segment_in_pgrs
from rsplan.planar.constraints import segment_in_free
from rsplan.core.grid import GridSpec
from rsplan.planar.search import fewest_segments, psi_scale, search_leg

MAX_TRIES = 20  # searches of one leg, each after dropping the cells of an unseen step


@dataclass(frozen=True)
class Route:
    """Corners of a path through the stops ((k, 3) poses, None when there is none) and the cells
    (or states) expanded finding it."""

    waypoints: np.ndarray | None
    expanded: int


def refine_cut(grid: GridSpec, free: np.ndarray, points, cut) -> list[int]:
    """Split the segments of a cut that leave the ``free`` cells at the middle of their run of
    path points, until every one stays in."""
    out = [cut[0]]

    def add(i, j):
        if j == i + 1 or segment_in_free(grid, free, points[i], points[j]):
            out.append(j)
            return
        k = (i + j) // 2
        add(i, k)
        add(k, j)

    for i, j in zip(cut[:-1], cut[1:]):
        add(i, j)
    return out


def _drop_unseen_step(grid: GridSpec, blocked: np.ndarray, an: Annulus, points, practical, a, b):
    """Remove from ``blocked`` the cells of the first step of ``points`` that leaves the
    continuous PGRS (not the cells of the leg's own ends)."""
    lo, hi = practical
    for i in range(len(points) - 1):
        if not segment_in_pgrs(an, points[i], points[i + 1], lo, hi):
            for p in (points[i], points[i + 1]):
                idx = grid.index_of(p)
                if idx is not None and not np.allclose(p, a) and not np.allclose(p, b):
                    blocked[idx] = False
            return


def _leg(grid, free, an, a, b, practical, clock, cell_checked):
    """(corner points after a, cells expanded) of one leg, or (None, expanded)."""
    rho = psi_scale(grid)
    blocked = free.copy()
    expanded = 0
    for _ in range(MAX_TRIES):
        leg = search_leg(grid, blocked, an, a, b, practical)
        expanded += leg.expanded
        if leg.points is None:
            break
        clock.lap("search")
        cut = fewest_segments(an, leg.points, practical, rho)
        if cut is not None and cell_checked:
            cut = refine_cut(grid, blocked, leg.points, cut)
        clock.lap("segments")
        if cut is not None:
            clock.lap("search")
            return leg.points[cut[1:]], expanded
        _drop_unseen_step(grid, blocked, an, leg.points, practical, a, b)
    clock.lap("search")
    return None, expanded


def paper_route(grid: GridSpec, free: np.ndarray, an: Annulus, stops, practical, clock, *,
                cell_checked: bool = False) -> Route:
    """A* legs through ``stops``, each cut into the fewest straight segments (see the module
    docstring); ``clock.lap`` times "search" and "segments"."""
    corners = [stops[0]]
    expanded = 0
    for a, b in zip(stops[:-1], stops[1:]):
        points, n = _leg(grid, free, an, a, b, practical, clock, cell_checked)
        expanded += n
        if points is None:
            return Route(None, expanded)
        corners.extend(points)
    return Route(np.array(corners), expanded)
