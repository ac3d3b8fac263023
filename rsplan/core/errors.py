"""The project's exception types: one base class, turned into one readable line at the CLI."""


class RsplanError(Exception):
    """Base class of every error rsplan raises on purpose."""


class ModelError(RsplanError):
    """The MJCF model is missing, does not compile, or is not a planar free-floating chain."""


class TaskError(RsplanError):
    """The task file is malformed: bad TOML, unknown or missing keys, bad values."""


class PlanningError(RsplanError):
    """Planning could not proceed for a reason that is not a realizability verdict."""
