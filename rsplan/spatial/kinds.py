"""Spatial chain kinds: what differs between spatial chains, chosen once per model.

A spatial chain (rsplan.spatial.chain) is one more kind of rsplan.core.kind.ChainKind,
:class:`SpatialKind`, chosen by :func:`spatial_kind_of`; it answers the same two rule questions
and the spatial pipeline's own (rsplan.planners.spatial asks them, never the joint count): how
many task rows the Jacobian has (6 with the end-effector's attitude held, 3 with it free) and so
how many joints are spare, whether the reaction null space can be used, and which membership
test (exact or certified) gives the representation spaces:

- :class:`SpatialShell`: a 6R arm with a spherical wrist: with a held attitude J_g is square
  (J_g^-1, no null space) and CRS/PGRS membership is exact (the wrist-centre shell,
  rsplan.spatial.reach); with a free attitude, three joints to spare and certified membership.
- :class:`SpatialSampled`: any other spatial chain (the 7-DOF's offset wrist): J_g^+ with a
  null space where joints are spare, membership certified by sampling (rsplan.spatial.spaces).
"""
from __future__ import annotations

from abc import abstractmethod

from rsplan.core.errors import ModelError
from rsplan.core.kind import ChainKind
from rsplan.spatial import spaces as ss
from rsplan.spatial.path import SINGULAR_SIGMA
from rsplan.spatial.reach import shell_of


SPATIAL_MARGIN_RULE = ("spatial: no cell is removed; the integration along the path stops where sigma_min of "
                       "the Jacobian's used rows (6 with the attitude held, 3 with it free) falls below {sigma:g}")
SPATIAL_LIMITS_RULE = ("spatial: no cell is removed; theta along the path is the integrated one, checked against "
                       "the MJCF joint ranges at every sample")


class SpatialKind(ChainKind):
    """A spatial chain: the questions rsplan.planners.spatial asks of it."""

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

    def resolve(self, n: int, held: bool, mode: str) -> str:
        """The task's ``redundancy`` made concrete: "auto" is "min_base_rotation" where joints are
        spare (the base held steadiest), "pinv" where none are."""
        if mode != "auto":
            return mode
        return "min_base_rotation" if self.spare_joints(n, held) > 0 else "pinv"

    def attitude_modes(self, n: int, held: bool, mode: str) -> tuple:
        """The redundancy resolutions the attitude-aware planner tries after ``mode`` when the
        path turns the base past its limit: the reaction null space where joints are spare."""
        return ("min_base_rotation",) if self.spare_joints(n, held) > 0 and mode != "min_base_rotation" else ()

    @abstractmethod
    def reach(self, chain, orientation, samples: int = 200_000):
        """The membership test of rsplan.spatial.spaces for ``orientation`` (a 3x3 attitude held,
        or "free"), ``samples`` configurations where it is sampled."""

    def margin_rule(self, n):
        return SPATIAL_MARGIN_RULE.format(sigma=SINGULAR_SIGMA)

    def limits_rule(self, n):
        return SPATIAL_LIMITS_RULE


class SpatialShell(SpatialKind):
    """A 6R arm with a spherical wrist: exact membership with a held attitude."""

    name = "spatial, spherical wrist: exact with a held attitude"

    def reach(self, chain, orientation, samples=200_000):
        R_ee = ss.orientation_matrix(orientation)
        if R_ee is None:
            return ss.sampled_reach(chain, orientation, samples)
        return ss.ShellReach(chain=chain, shell=shell_of(chain), R_ee=R_ee)


class SpatialSampled(SpatialKind):
    """Any other spatial chain: membership certified by sampled configurations."""

    name = "spatial: certified"

    def reach(self, chain, orientation, samples=200_000):
        return ss.sampled_reach(chain, orientation, samples)


SPATIAL_SHELL, SPATIAL_SAMPLED = SpatialShell(), SpatialSampled()


def spatial_kind_of(chain) -> SpatialKind:
    """The kind of a spatial chain (rsplan.spatial.chain.SpatialChain), chosen once from its geometry:
    :class:`SpatialShell` when the closed form applies (rsplan.spatial.reach.shell_of: six joints,
    the last three meeting in a point), :class:`SpatialSampled` otherwise."""
    try:
        shell_of(chain)
    except ModelError:
        return SPATIAL_SAMPLED
    return SPATIAL_SHELL
