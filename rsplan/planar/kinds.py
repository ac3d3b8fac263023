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

Every kind answers, planar or spatial: its name, whether it has joints to spare (``redundant``),
and the rules by which the singular-value margin and the joint limits enter the plan
(``margin_rule``, ``limits_rule``, the report's words). The kinds of planar chains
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

A spatial chain (rsplan.spatial.chain, issue 14) is one more subclass, :class:`SpatialKind`, chosen
by :func:`spatial_kind_of`; it answers the same two rule questions and the spatial pipeline's
own (rsplan.planners.spatial asks them, never the joint count): how many task rows the Jacobian
has (6 with the end-effector's attitude held, 3 with it free) and so how many joints are spare,
whether the reaction null space can be used, and which membership test (exact or certified)
gives the representation spaces:

- :class:`SpatialShell`: a 6R arm with a spherical wrist: with a held attitude J_g is square
  (J_g^-1, no null space) and CRS/PGRS membership is exact (the wrist-centre shell,
  rsplan.spatial.reach); with a free attitude, three joints to spare and certified membership.
- :class:`SpatialSampled`: any other spatial chain (the 7-DOF's offset wrist): J_g^+ with a
  null space where joints are spare, membership certified by sampling (rsplan.spatial.spaces).

:func:`kind_of_chain` answers for any chain, planar or spatial.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from rsplan.planar import constraints
from rsplan.planar import limits
from rsplan.planar import edge_kernel as kernels
from rsplan.planar.ik import elbow_of
from rsplan.planar.kinematics import Kinematics, kinematics_of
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


class ChainKind(ABC):
    """The questions every kind answers, planar or spatial (see the module docstring).
    Stateless: one instance each."""

    name: str = ""
    redundant: bool = False  # J_g has a null space; the report names its resolution

    @abstractmethod
    def margin_rule(self, n: int) -> str:
        """Which cells the singular-value margin removes, in words (the report's ``rule``)."""

    @abstractmethod
    def limits_rule(self, n: int) -> str:
        """Which cells the joint limits remove, in words."""


class PlanarKind(ChainKind):
    """The questions a planar kind answers besides (see the module docstring)."""

    edge_kernel: int | None = None  # how rsplan.planar.edge_kernel inverts J_g for this kind (None: no kernel)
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


SPATIAL_MARGIN_RULE = ("spatial: no cell is removed; the integration along the path stops where sigma_min of "
                       "the Jacobian's used rows (6 with the attitude held, 3 with it free) falls below {sigma:g}")
SPATIAL_LIMITS_RULE = ("spatial: no cell is removed; theta along the path is the integrated one, checked against "
                       "the MJCF joint ranges at every sample")


class SpatialKind(ChainKind):
    """A spatial chain (issue 14): the questions rsplan.planners.spatial asks of it."""

    @staticmethod
    def task_rows(held: bool) -> int:
        """The rows of the generalized Jacobian a path uses: position and attitude (6) when the
        end-effector's attitude is held, position only (3) when it is free."""
        return 6 if held else 3

    def spare_joints(self, n: int, held: bool) -> int:
        """The dimension of J_g's null space at a regular configuration: n joints less the task rows."""
        return n - self.task_rows(held)

    def null_space_problem(self, n: int, held: bool, mode: str) -> str | None:
        """Why ``mode`` cannot resolve this chain's rates (min_base_rotation with no joint to
        spare), in words; None when it can."""
        if mode == "min_base_rotation" and self.spare_joints(n, held) <= 0:
            return (f"min_base_rotation needs joints to spare; this {n}-joint arm has none with the end-effector's "
                    f"attitude {'held' if held else 'free'}" + (" (orientation = \"free\" leaves three)" if held else ""))
        return None

    def attitude_modes(self, n: int, held: bool, mode: str) -> tuple:
        """The redundancy resolutions the attitude-aware planner tries after ``mode`` when the
        path turns the base past its limit: the reaction null space where joints are spare."""
        return ("min_base_rotation",) if self.spare_joints(n, held) > 0 and mode != "min_base_rotation" else ()

    @abstractmethod
    def reach(self, chain, orientation, samples: int = 200_000):
        """The membership test of rsplan.spatial.spaces for ``orientation`` (a 3x3 attitude held,
        or "free"), ``samples`` configurations where it is sampled."""

    def margin_rule(self, n):
        from rsplan.spatial.path import SINGULAR_SIGMA

        return SPATIAL_MARGIN_RULE.format(sigma=SINGULAR_SIGMA)

    def limits_rule(self, n):
        return SPATIAL_LIMITS_RULE


class SpatialShell(SpatialKind):
    """A 6R arm with a spherical wrist: exact membership with a held attitude."""

    name = "spatial, spherical wrist: exact with a held attitude"

    def reach(self, chain, orientation, samples=200_000):
        from rsplan.spatial import spaces as ss
        from rsplan.spatial.reach import shell_of

        R_ee = ss.orientation_matrix(orientation)
        if R_ee is None:
            return ss.sampled_reach(chain, orientation, samples)
        return ss.ShellReach(chain=chain, shell=shell_of(chain), R_ee=R_ee)


class SpatialSampled(SpatialKind):
    """Any other spatial chain: membership certified by sampled configurations."""

    name = "spatial: certified"

    def reach(self, chain, orientation, samples=200_000):
        from rsplan.spatial import spaces as ss

        return ss.sampled_reach(chain, orientation, samples)


SPATIAL_SHELL, SPATIAL_SAMPLED = SpatialShell(), SpatialSampled()


def kind_of(n: int) -> PlanarKind:
    """The kind of a planar chain of ``n`` hinge joints: the one joint-count test."""
    if n == 3:
        return CLOSED_FORM_3
    return REDUNDANT if n > 3 else DEFICIENT


def spatial_kind_of(chain) -> SpatialKind:
    """The kind of a spatial chain (rsplan.spatial.chain.SpatialChain), chosen once from its geometry:
    :class:`SpatialShell` when the closed form applies (rsplan.spatial.reach.shell_of: six joints,
    the last three meeting in a point), :class:`SpatialSampled` otherwise."""
    from rsplan.core.errors import ModelError
    from rsplan.spatial.reach import shell_of

    try:
        shell_of(chain)
    except ModelError:
        return SPATIAL_SAMPLED
    return SPATIAL_SHELL


def kind_of_chain(chain) -> ChainKind:
    """The kind of any chain: planar (rsplan.planar.chain.Chain, :func:`kind_of`) or spatial
    (rsplan.spatial.chain.SpatialChain, :func:`spatial_kind_of`)."""
    if isinstance(chain, Chain):
        return kind_of(chain.n)
    return spatial_kind_of(chain)


def make_kinematics(chain: Chain, redundancy: str = "pinv", avoid_limits: bool = False) -> Kinematics:
    """The kinematics of ``chain`` with its kind, joint rates resolved by ``redundancy`` ("auto":
    the base held steadiest where there is a null space) and, where there is a null space and
    a limited joint, ``avoid_limits`` (rsplan.planar.redundancy)."""
    kind = kind_of(chain.n)
    if redundancy == "auto":
        redundancy = "min_base_rotation" if kind.redundant else "pinv"
    avoid = bool(avoid_limits and kind.redundant and chain.joint_ranges is not None)
    return kinematics_of(chain, kind, redundancy, avoid)
