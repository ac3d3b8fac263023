"""Chain kinds: what differs between chains, chosen once per model.

The planning stages (rsplan.planners.planar, rsplan.planar.domain) and the integrators (rsplan.planar.trajectory,
rsplan.planar.attitude_search) never ask how many joints a chain has; they ask its kind,
``kin.kind``, which :func:`make_kinematics` chooses with :func:`kind_of`, the one place where the
joint count decides anything. Each kind answers the same questions (the pattern of mink's
limits: one interface, the caller never asks which kind it holds):

- how J_g is inverted for joint rates (Eq. 55), how a pose error is corrected at a fixed base
  attitude, and whether det J_g has a sign that a search must keep;
- which rule turns the singular-value margin and the joint limits into PGRS cells removed, and
  how membership with joint limits is checked.

Every kind answers what rsplan.core.kind.ChainKind asks. The kinds of planar chains
(:class:`PlanarKind`):

- :class:`ClosedForm3` (3 joints): J_g is square (Eq. 55's inverse, a det sign); a pose and a
  base attitude leave two configurations (the elbow branches, rsplan.planar.ik), so the margin and the
  limits prune PGRS cells on the start's branch, and membership with limits is exact.
- :class:`Redundant` (more than 3): J_g is 3 x n with a null space, resolved by the task's
  ``redundancy`` (rsplan.planar.redundancy); the configuration at a pose depends on the path
  (self-motion), so the margin and the limits are held on the path, not on cells; membership
  with limits is certified, with a measured miss rate.
- :class:`Deficient` (2 joints): J_g is 3 x 2, rates by least squares; the reachable poses form a
  surface, so PGRS holds no cell centre; rules as for :class:`Redundant`.

The kinds of spatial chains are in rsplan.spatial.kinds.
"""
from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass

import numpy as np

from rsplan.planar import constraints
from rsplan.planar import limits
from rsplan.planar import edge_kernel as kernels
from rsplan.planar.ik import elbow_of
from rsplan.planar.kinematics import Kinematics, kinematics_of
from rsplan.core.kind import ChainKind
from rsplan.planar.chain import Chain
from rsplan.planar.redundancy import inverse_rates, pinv_rates
from rsplan.planar.spaces import crs

MARGIN_GRID_RULE = ("3 joints: a PGRS cell is kept when sigma_min(J_g) >= the margin at its centre on the "
                    "start's elbow branch for every base-attitude sample of the practical range")
MARGIN_PATH_RULE = ("{n} joints: theta at a pose depends on the path (self-motion), so no cell is removed; "
                    "the search and the trajectory are held to the margin")
LIMITS_GRID_RULE = ("3 joints: a PGRS cell is kept when its configuration on the start's elbow branch is "
                    "within the joint ranges at every base-attitude sample of the practical range; the "
                    "trajectory is checked too")
LIMITS_PATH_RULE = ("{n} joints: theta along a path is the integrated one (self-motion), so no cell is "
                    "removed; integration stops where a joint reaches the end of its range")


@dataclass(frozen=True)
class DomainCut:
    """What a kind's rule did to the free space (PGRS) for one constraint.

    Attributes:
      applied_to_grid: whether the rule removes cells at all.
      free: (nx, ny, npsi) the free space left.
      removed: cells removed; None when a checked pose broke the constraint first.
      elbow: the start's elbow branch the rule holds to, or None for a path rule.
      pose_values: (what, value) of each pose checked before the cells (goal, then via poses):
        the smallest singular value there, or whether it is within the joint limits.
      failed: the pose that breaks the constraint ("goal", "via pose 1", ...), or None.
    """

    applied_to_grid: bool
    free: np.ndarray
    removed: int | None
    elbow: float | None = None
    pose_values: tuple = ()
    failed: str | None = None


class PlanarKind(ChainKind):
    """The questions a planar kind answers besides (see the module docstring)."""

    edge_kernel: int | None = None  # how rsplan.planar.edge_kernel inverts J_g for this kind (None: no kernel)
    cell_ik = False  # a cell's configuration in closed form (rsplan.planar.ik.ik3): the collision pruning's
    contact: bool = False  # ker J_bm is 2 fields in 3 joints: not bracket-generating exactly where a . curl a = 0

    @abstractmethod
    def rates(self, Jg, Jbm_psi, xi_dot, mode: str, push=None) -> np.ndarray:
        """(..., n) joint rates for task rates xi_dot (..., 3), given J_g (..., 3, n) and J_bm_psi;
        ``push`` the joint-limit term of a null space (rsplan.planar.redundancy.pinv_rates)."""

    @abstractmethod
    def correct(self, J_theta, err) -> np.ndarray:
        """(..., n) the joint step of one Newton correction of a pose error err (..., 3) at a
        fixed base attitude, given d xi / d theta (..., 3, n)."""

    def det_sign(self, Jg) -> np.ndarray:
        """(...) the sign of det J_g where it has one, 0 where J_g is not square."""
        return np.zeros(np.shape(Jg)[:-2])

    @abstractmethod
    def singular_margin(self, kin: Kinematics, grid, free, attitudes, sigma_min: float, theta_start,
                        poses) -> DomainCut:
        """Apply sigma_min(J_g) >= sigma_min to ``free``; ``poses`` is [(what, pose), ...] to check
        first (goal, then via poses), ``attitudes`` the practical range's samples."""

    @abstractmethod
    def joint_limits(self, kin: Kinematics, grid, free, attitudes, theta_start, poses) -> DomainCut:
        """Apply the joint ranges to ``free`` (as :meth:`singular_margin`)."""

    @abstractmethod
    def limits_membership(self, grid, kin: Kinematics, an, psi0: float) -> dict:
        """The report's ``joint_limits.membership``: how membership with limits was checked, at
        the start's base attitude."""


class ClosedForm3(PlanarKind):
    """3 joints: square J_g, two elbow branches, cell rules on the start's branch."""

    name = "planar, 3 joints: closed form"
    edge_kernel = kernels.SQUARE
    cell_ik = True
    contact = True

    def rates(self, Jg, Jbm_psi, xi_dot, mode, push=None):
        return inverse_rates(Jg, xi_dot)

    def correct(self, J_theta, err):
        return np.linalg.solve(J_theta, np.asarray(err, dtype=float)[..., None])[..., 0]

    def det_sign(self, Jg):
        return np.sign(np.linalg.det(Jg))

    def margin_rule(self, n):
        return MARGIN_GRID_RULE

    def limits_rule(self, n):
        return LIMITS_GRID_RULE

    def singular_margin(self, kin, grid, free, attitudes, sigma_min, theta_start, poses):
        elbow = float(elbow_of(kin, theta_start))
        values = []
        for what, pose in poses:
            sg = float(constraints.pose_sigma_min(kin, pose, attitudes, elbow)[0])
            values.append((what, sg))
            if sg < sigma_min:
                return DomainCut(True, free, None, elbow, tuple(values), what)
        kept, removed = constraints.prune_to_branch(kin, grid, free, attitudes, sigma_min, elbow)
        return DomainCut(True, kept, removed, elbow, tuple(values))

    def joint_limits(self, kin, grid, free, attitudes, theta_start, poses):
        elbow = float(elbow_of(kin, theta_start))
        values = []
        for what, pose in poses:
            ok = limits.pose_within_limits(kin, pose, attitudes, elbow)
            values.append((what, ok))
            if not ok:
                return DomainCut(True, free, None, elbow, tuple(values), what)
        kept, removed = limits.prune_to_branch(kin, grid, free, attitudes, elbow)
        return DomainCut(True, kept, removed, elbow, tuple(values))

    def limits_membership(self, grid, kin, an, psi0):
        out = limits.miss_rate(grid, kin, an, psi0)
        out["crs_cells"] = int(crs(grid, an, psi0).sum())
        out["crs_cells_within_limits"] = int(limits.crs_within_limits(grid, kin, an, psi0).sum())
        return out


class Redundant(PlanarKind):
    """More than 3 joints: J_g with a null space, rules held on the path."""

    name = "planar, redundant: certified"
    redundant = True
    edge_kernel = kernels.RIGHT_INVERSE

    def rates(self, Jg, Jbm_psi, xi_dot, mode, push=None):
        return pinv_rates(Jg, Jbm_psi, xi_dot, mode, push)

    def correct(self, J_theta, err):
        return (np.linalg.pinv(J_theta) @ np.asarray(err, dtype=float)[..., None])[..., 0]

    def margin_rule(self, n):
        return MARGIN_PATH_RULE.format(n=n)

    def limits_rule(self, n):
        return LIMITS_PATH_RULE.format(n=n)

    def singular_margin(self, kin, grid, free, attitudes, sigma_min, theta_start, poses):
        return DomainCut(False, free, 0)

    def joint_limits(self, kin, grid, free, attitudes, theta_start, poses):
        return DomainCut(False, free, 0)

    def limits_membership(self, grid, kin, an, psi0):
        return limits.miss_rate(grid, kin, an, psi0)


class Deficient(Redundant):
    """2 joints: J_g is 3 x 2 (least-squares rates; no null space), no closed-form pair to
    certify membership with limits."""

    name = "planar, 2 joints"
    redundant = False
    edge_kernel = None

    def limits_membership(self, grid, kin, an, psi0):
        return {"base_attitude_deg": float(np.degrees(psi0)), "cells_tested": 0,
                "note": "not checked: with 2 joints the reachable poses form a surface and PGRS holds no cell"}


CLOSED_FORM_3, REDUNDANT, DEFICIENT = ClosedForm3(), Redundant(), Deficient()


def kind_of(n: int) -> PlanarKind:
    """The kind of a planar chain of ``n`` hinge joints: the one joint-count test."""
    if n == 3:
        return CLOSED_FORM_3
    return REDUNDANT if n > 3 else DEFICIENT


def make_kinematics(chain: Chain, redundancy: str = "pinv", avoid_limits: bool = False) -> Kinematics:
    """The kinematics of ``chain`` with its kind, joint rates resolved by ``redundancy`` ("auto":
    the base held steadiest where there is a null space) and, where there is a null space and
    a limited joint, ``avoid_limits`` (rsplan.planar.redundancy)."""
    kind = kind_of(chain.n)
    if redundancy == "auto":
        redundancy = "min_base_rotation" if kind.redundant else "pinv"
    avoid = bool(avoid_limits and kind.redundant and chain.joint_ranges is not None)
    return kinematics_of(chain, kind, redundancy, avoid)
