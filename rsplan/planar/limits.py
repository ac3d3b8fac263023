"""Joint limits from the MJCF ``range`` of limited joints: membership, and the planning domain.

With limits the reachable set has no annulus form. A pose p and a base attitude Psi0 are
reachable within limits when some configuration theta with xi(theta, Psi0) = p (Eq. 27-28) has
every joint inside its range. A hinge angle is an angle: theta_k stands for theta_k + 2 pi m, so
joint k is inside [lo_k, hi_k] when some such representative is (:func:`representative`).

- **3 joints: exact.** The pose and Psi0 leave two configurations, the elbow branches of
  :mod:`rsplan.planar.ik`; the pose is a member when either branch is within limits. (The same
  construction as below, with no joint sampled.)
- **More joints: certified.** The first n - 3 joints are sampled on a grid over their ranges;
  for each sample the last two links of the inner chain are solved in closed form (both
  branches) and the last joint follows from Psi_e. A pose is marked only when one of these
  configurations is within limits, and that configuration is exact (it reproduces the pose to
  rounding), so a marked pose is always a member; a member can be missed when no sample lands
  in its feasible set. :func:`miss_rate` measures how often, against the same construction on a
  much denser sample grid.

Which rule the planner applies is the chain kind's choice (rsplan.planar.kinds). With 3 joints a PGRS
cell is kept when, on the start's elbow
branch (the branch a path inside PGRS keeps, see rsplan.planar.ik), the configuration at its centre is
within limits for every base-attitude sample of the practical range. With more joints the
configuration along a path is the integrated one (self-motion), so a configuration within
limits at a cell neither guarantees nor is needed for the plan; the limits are enforced on the
trajectory: integration stops before a joint leaves its range (rsplan.planar.trajectory).
"""
from __future__ import annotations


import numpy as np

from rsplan.core.grid import GridSpec
from rsplan.planar.ik import ik3, ik_with_prefix
from rsplan.planar.kinematics import Kinematics, forward
from rsplan.planar.spaces import crs, prune_free

TWO_PI = 2.0 * np.pi
CHUNK = 8192

def ranges_of(kin: Kinematics) -> np.ndarray:
    """(n, 2) joint ranges, rad; (-inf, inf) rows for joints without limits."""
    r = kin.chain.joint_ranges
    return np.tile([-np.inf, np.inf], (kin.n, 1)) if r is None else np.asarray(r, dtype=float)


def representative(theta, lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """(ok, angle): the smallest theta + 2 pi m that is >= lo, and whether it is <= hi.
    For an unlimited joint (lo = -inf) the angle is theta and ok is True."""
    theta = np.asarray(theta, dtype=float)
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    with np.errstate(invalid="ignore"):
        m = np.where(np.isfinite(lo), np.ceil((lo - theta) / TWO_PI - 1e-12), 0.0)
    rep = theta + TWO_PI * m
    ok = np.where(np.isfinite(lo), rep <= hi + 1e-12, True)
    return ok, rep


def within(ranges: np.ndarray, theta) -> tuple[np.ndarray, np.ndarray]:
    """(ok (...), theta_in (..., n)): every joint of theta (..., n) has a representative in its
    range, and those representatives."""
    ok, rep = representative(theta, ranges[:, 0], ranges[:, 1])
    return np.all(ok, axis=-1), rep


def margin_to_limits(ranges: np.ndarray, theta) -> np.ndarray:
    """(..., n) distance of each joint angle (as it is, no 2 pi shift) to the nearer end of its
    range, rad: negative outside; +inf for joints without limits."""
    theta = np.asarray(theta, dtype=float)
    return np.minimum(theta - ranges[:, 0], ranges[:, 1] - theta)


def sampled_joints(kin: Kinematics) -> int:
    """How many joints the certified membership samples: all but the last three (closed form)."""
    return max(kin.n - 3, 0)


def prefix_samples(kin: Kinematics, samples: int) -> np.ndarray:
    """(samples ** (n - 3), n - 3) grid of the first n - 3 joints, ``samples`` evenly spaced
    values per joint across its range (the whole circle for a joint without limits); one empty
    row when no joint is sampled."""
    r = ranges_of(kin)[: sampled_joints(kin)]
    if len(r) == 0:
        return np.zeros((1, 0))
    axes = []
    for lo, hi in r:
        if np.isfinite(lo):
            hi_ = min(hi, lo + TWO_PI)
            axes.append(lo + (np.arange(samples) + 0.5) * (hi_ - lo) / samples)
        else:
            axes.append(-np.pi + (np.arange(samples) + 0.5) * TWO_PI / samples)
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=-1)


SAMPLES = {4: 24, 5: 12, 6: 8, 7: 6, 8: 5}  # per sampled joint, by number of joints
DENSE_SAMPLES = {4: 192, 5: 48, 6: 24, 7: 12, 8: 8}  # the miss-rate reference
MISS_RATE_BUDGET = 3_000_000  # closed-form solves of the miss-rate reference


def default_samples(n: int, dense: bool = False) -> int:
    """Samples per sampled joint of the certified membership (or of its dense reference), by the
    number of joints n: the table's, its smallest beyond it, 1 below it (no joint is sampled)."""
    table = DENSE_SAMPLES if dense else SAMPLES
    return table.get(n, min(table.values()) if n > max(table) else 1)


def reachable_within_limits(kin: Kinematics, poses, psi0, *, samples: int | None = None,
                            elbow: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(member (m,), theta (m, n)): poses (m, 3) at base attitude(s) psi0 reached within the
    joint limits, and a configuration that does it (NaN where none was found).

    Exact for 3 joints (both branches, or only ``elbow``); certified for more (``samples``
    per sampled joint, see the module docstring)."""
    samples = default_samples(kin.n) if samples is None else samples
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    m = len(poses)
    psi0 = np.broadcast_to(np.asarray(psi0, dtype=float), (m,))
    ranges = ranges_of(kin)
    pre = prefix_samples(kin, samples)
    branches = (1.0, -1.0) if elbow is None else (float(elbow),)
    member = np.zeros(m, dtype=bool)
    theta = np.full((m, kin.n), np.nan)
    step = max(1, CHUNK // len(pre))
    for a in range(0, m, step):
        b = min(m, a + step)
        P = poses[a:b, None, :]
        ps = psi0[a:b, None]
        for e in branches:
            todo = ~member[a:b]
            if not todo.any():
                break
            th, ok = ik_with_prefix(kin, P, ps, pre[None, :, :], e)  # (k, K, n)
            good, rep = within(ranges, th)
            good &= ok
            hit = good.any(axis=1) & todo
            if hit.any():
                first = np.argmax(good, axis=1)
                rows = np.flatnonzero(hit)
                theta[a + rows] = rep[rows, first[rows]]
                member[a + rows] = True
    return member, theta


def prune_to_branch(kin: Kinematics, grid: GridSpec, free: np.ndarray, attitudes, elbow: float) -> tuple[np.ndarray, int]:
    """The cells of ``free`` (PGRS) whose configuration on elbow branch ``elbow`` is within the
    joint limits at every base-attitude sample (3 joints: the rule of the module docstring),
    and how many were removed."""
    ranges = ranges_of(kin)

    def keeps(centres, psi0):
        th, ok = ik3(kin, centres, np.full(len(centres), psi0), elbow)
        return within(ranges, th)[0] & ok

    return prune_free(grid, free, attitudes, keeps)


def pose_within_limits(kin: Kinematics, pose, attitudes, elbow: float) -> bool:
    """3 joints: the pose's configuration on branch ``elbow`` is within limits at every attitude."""
    att = np.atleast_1d(np.asarray(attitudes, dtype=float))
    th, ok = ik3(kin, np.broadcast_to(np.asarray(pose, float), (len(att), 3)), att, elbow)
    good, _ = within(ranges_of(kin), th)
    return bool(np.all(good & ok))


def crs_within_limits(grid: GridSpec, kin: Kinematics, an, psi0: float, *, samples: int | None = None,
                      cells: np.ndarray | None = None) -> np.ndarray:
    """CRS(Psi0) with joint limits at cell centres (exact for 3 joints, certified for more), as
    a boolean grid; ``cells`` (flat indices) restricts the evaluation to those cells."""
    base = crs(grid, an, psi0)
    flat = np.flatnonzero(base) if cells is None else np.intersect1d(np.flatnonzero(base), cells)
    centres = grid.centre_of(np.stack(np.unravel_index(flat, grid.shape), axis=-1))
    member, _ = reachable_within_limits(kin, centres, psi0, samples=samples)
    out = np.zeros(grid.total, dtype=bool)
    out[flat[member]] = True
    return out.reshape(grid.shape)


def miss_rate(grid: GridSpec, kin: Kinematics, an, psi0: float, *, samples: int | None = None,
              dense_samples: int | None = None, cells: int | None = None, seed: int = 0) -> dict:
    """How often the certified membership misses a member, at ``cells`` random cells of CRS(Psi0)
    (without limits), against the same construction with ``dense_samples`` per sampled joint
    (defaults: SAMPLES, DENSE_SAMPLES, and as many cells, up to 1500, as MISS_RATE_BUDGET
    allows). For 3 joints both are exact and the miss rate is 0 by construction."""
    n = kin.n
    sampled = sampled_joints(kin) > 0
    samples = default_samples(n) if samples is None else samples
    dense_samples = default_samples(n, dense=True) if dense_samples is None else dense_samples
    if cells is None:
        cells = int(max(40, min(1500, MISS_RATE_BUDGET // (2 * dense_samples ** sampled_joints(kin)))))
    base = np.flatnonzero(crs(grid, an, psi0))
    rng = np.random.default_rng(seed)
    pick = base if len(base) <= cells else rng.choice(base, cells, replace=False)
    centres = grid.centre_of(np.stack(np.unravel_index(pick, grid.shape), axis=-1))
    got, th = reachable_within_limits(kin, centres, psi0, samples=samples)
    ref, _ = reachable_within_limits(kin, centres, psi0, samples=dense_samples if sampled else samples)
    ref |= got
    # Every marked pose's configuration reproduces it (certified, not estimated).
    if got.any():
        P = forward(kin, th[got], np.full(int(got.sum()), psi0))
        err = float(np.max(np.hypot(*(P[:, :2] - centres[got, :2]).T)))
    else:
        err = 0.0
    missed = int((ref & ~got).sum())
    return {"base_attitude_deg": float(np.degrees(psi0)), "cells_tested": int(len(pick)),
            "samples_per_joint": int(samples) if sampled else 0,
            "dense_samples_per_joint": int(dense_samples) if sampled else 0,
            "members_found": int(got.sum()), "members_dense": int(ref.sum()), "missed": missed,
            "miss_rate": float(missed / ref.sum()) if ref.sum() else 0.0,
            "certificate_position_error_m_max": err}
