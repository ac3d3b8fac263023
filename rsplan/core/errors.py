"""The project's exception types: one base class, turned into one readable line at the CLI."""
import math


class RsplanError(Exception):
    """Base class of every error rsplan raises on purpose."""


class ModelError(RsplanError):
    """The MJCF model is missing, does not compile, or is not a planar free-floating chain."""


class TaskError(RsplanError):
    """The task file is malformed: bad TOML, unknown or missing keys, bad values."""


class PlanningError(RsplanError):
    """Planning could not proceed for a reason that is not a realizability verdict."""


class SingularityError(PlanningError):
    """J_g lost rank on the path: a dynamic singularity (Appendix, after Eq. 55); planar and spatial
    integrations stop with it."""

    def __init__(self, t: float, sigma: float):
        super().__init__(f"dynamic singularity at t = {t:.3f} s (smallest singular value {sigma:.3g})")
        self.t = t
        self.sigma = sigma


class JointLimitError(PlanningError):
    """A joint would leave its range (the MJCF ``range`` of a limited joint) on the path; the
    integration stopped where it reached the end of the range."""

    def __init__(self, t: float, joint: int, name: str, bound: float, side: str, where: str | None = None):
        super().__init__(f"joint {joint + 1} ('{name}') would leave its range at its {side} end "
                         f"{math.degrees(bound):.4f} deg " + (where or f"at t = {t:.3f} s"))
        self.t = t
        self.joint = joint
        self.name = name
        self.bound = bound
        self.side = side
