"""Constraints that remove regions of the representation spaces (Eq. 3): the dynamic-singularity
margin, sigma_min(J_g) >= sigma_min.

J_g (Eq. 54) depends on the configuration theta, not on the pose alone, so "the cells where the
smallest singular value of J_g is below sigma_min" needs a rule that says which configuration a
cell stands for. The rule is the chain kind's (rsplan.planar.kinds):

- **3 joints.** A pose and a base attitude Psi0 fix theta up to the elbow branch
  (:mod:`rsplan.planar.ik`), and a path inside PGRS keeps the branch it starts on. A PGRS cell is kept
  when, on the start's branch, sigma_min(J_g) >= sigma_min at its centre for *every* base
  attitude sample of the practical range (the samples PGRS itself is built from): whatever
  attitude the base has drifted to when the path reaches the cell, the configuration there keeps
  the margin. The goal pose is checked in the same way, and the start configuration exactly.
- **More than 3 joints.** theta at a pose depends on the path that led there (the self-motion
  of the redundant arm), so no configuration belongs to a cell and no cell is removed. The
  constraint is enforced on configurations instead: the attitude-aware search enters no state
  below sigma_min, and every planned trajectory is checked along its samples.

Either way the planner then checks the integrated trajectory (between cell centres and between
the attitude samples the margin is not certified) and the report gives the smallest sigma_min
along the path against the constraint.
"""
from __future__ import annotations

import numpy as np

from rsplan.core.grid import GridSpec
from rsplan.planar.ik import ik3
from rsplan.planar.kinematics import Kinematics, generalized_jacobian, smallest_singular_value
from rsplan.planar.spaces import prune_free

CHUNK = 16384  # configurations per batch (large temporaries are slow to allocate)

def sigma_min_of(kin: Kinematics, theta, psi0) -> np.ndarray:
    """Smallest singular value of J_g at configurations (theta (..., n), psi0 (...)); for a
    2-joint chain (J_g is 3 x 2) the smaller of its two."""
    return smallest_singular_value(generalized_jacobian(kin, theta, psi0)[0])


def pose_sigma_min(kin: Kinematics, poses, attitudes, elbow: float) -> np.ndarray:
    """min over ``attitudes`` of sigma_min(J_g) at poses (m, 3) on elbow branch ``elbow``
    (3 joints); +inf never: a pose unreachable at some attitude counts as 0 there."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    out = np.full(len(poses), np.inf)
    for psi0 in np.atleast_1d(attitudes):
        for i in range(0, len(poses), CHUNK):
            p = poses[i:i + CHUNK]
            th, ok = ik3(kin, p, np.full(len(p), float(psi0)), elbow)
            s = np.where(ok, sigma_min_of(kin, th, np.full(len(p), float(psi0))), 0.0)
            out[i:i + CHUNK] = np.minimum(out[i:i + CHUNK], s)
    return out


def prune_to_branch(kin: Kinematics, grid: GridSpec, free: np.ndarray, attitudes, sigma_min: float,
                    elbow: float) -> tuple[np.ndarray, int]:
    """The cells of ``free`` (PGRS) that keep sigma_min(J_g) >= sigma_min on elbow branch
    ``elbow`` at every attitude sample (3 joints: the rule of the module docstring), and how
    many were removed. A cell found below the margin at one attitude is not evaluated at the
    others."""
    return prune_free(grid, free, attitudes, lambda c, psi0: pose_sigma_min(kin, c, [psi0], elbow) >= sigma_min)


def segment_in_free(grid: GridSpec, free: np.ndarray, a, b) -> bool:
    """Every point of the straight segment a -> b (poses) lies in a ``free`` cell, sampled at a
    quarter of the smallest cell side (in cells); the cells of the two end points themselves
    are not asked for (the exact start and goal may sit in a removed cell next to free ones)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    span = np.abs((b - a) / grid.cell_size).max()
    k = max(2, int(np.ceil(span * 4)))
    s = np.linspace(0.0, 1.0, k + 1)[1:-1]
    ends = {grid.index_of(a), grid.index_of(b)}
    for p in a + s[:, None] * (b - a):
        idx = grid.index_of(p)
        if idx is None:
            return False
        if idx not in ends and not free[idx]:
            return False
    return True
