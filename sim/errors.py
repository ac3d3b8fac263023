"""The sim package's error type: one readable line at the CLI (exit code 2), like rsplan's."""
from __future__ import annotations

from rsplan.core.errors import RsplanError


class SimError(RsplanError):
    """The plan cannot be executed soundly: bad settings, a model that does not match the plan,
    a model with external forces on the base, or a simulation that diverged."""


class DivergenceError(SimError):
    """The simulation blew up (NaN, Inf or a MuJoCo warning); ``t`` is where, ``why`` is why."""

    def __init__(self, message: str, t: float, why: str):
        super().__init__(message)
        self.t = t
        self.why = why
