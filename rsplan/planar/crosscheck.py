"""CRS at the start's base attitude three ways: exact, the paper's any-pose rule, its Step 3.

The planner's membership is exact at cell centres (rsplan.planar.attitude). The paper rasterizes
differently, and the report says by how much: :func:`cross_check` counts the cells of CRS(Psi0)
by the exact rule, by "a cell belongs when it contains a reachable pose" (spaces.crs_any_pose),
and by sampling joint space and binning the poses (Step 3, spaces.crs_sampled), and the cells
where they disagree. Nothing here decides the plan.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from rsplan.planar.attitude import Annulus
from rsplan.core.grid import GridSpec
from rsplan.planar.kinematics import Kinematics
from rsplan.planar.spaces import crs, crs_any_pose, crs_sampled

SAMPLES_PER_JOINT = 40
SAMPLE_BUDGET = 40 ** 3  # joint-space samples of the Step 3 cross-check


def samples_per_joint(n: int) -> int:
    """Samples per joint of the Step 3 cross-check: 40 (the paper's 3 joints: 64000 poses), fewer
    for longer chains so that samples_per_joint ** n stays within SAMPLE_BUDGET (4 joints: 15,
    6 joints: 6); the report says how many were used."""
    k = SAMPLES_PER_JOINT
    while k > 2 and k ** n > SAMPLE_BUDGET:
        k -= 1
    return k


@dataclass(frozen=True)
class CrossCheck:
    """Cell counts of CRS(base_attitude_deg) by the three rules, and their disagreements."""

    base_attitude_deg: float
    samples_per_joint: int
    exact_cells: int
    any_pose_cells: int
    sampled_cells: int
    sampled_missing_exact: int
    sampled_outside_exact: int
    exact_outside_any_pose: int
    sampled_outside_any_pose: int

    def report(self) -> dict:
        """The report's ``cross_check`` block."""
        return asdict(self)


def cross_check(grid: GridSpec, kin: Kinematics, an: Annulus, psi0: float,
                samples: int | None = None) -> CrossCheck:
    """CRS(psi0) three ways (see the module docstring); ``samples`` per joint for Step 3
    (default :func:`samples_per_joint`)."""
    samples = samples_per_joint(kin.n) if samples is None else samples
    exact = crs(grid, an, psi0)
    any_pose = crs_any_pose(grid, an, psi0)
    sampled = crs_sampled(grid, kin, psi0, samples)
    return CrossCheck(
        base_attitude_deg=float(np.degrees(psi0)), samples_per_joint=int(samples),
        exact_cells=int(exact.sum()), any_pose_cells=int(any_pose.sum()), sampled_cells=int(sampled.sum()),
        sampled_missing_exact=int((exact & ~sampled).sum()), sampled_outside_exact=int((sampled & ~exact).sum()),
        exact_outside_any_pose=int((exact & ~any_pose).sum()),
        sampled_outside_any_pose=int((sampled & ~any_pose).sum()))
