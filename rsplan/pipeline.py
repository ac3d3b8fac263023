"""The one place where a task's pipeline is chosen: planar or spatial, and the Python entry points.

A task file says which kind of chain it plans for by its keys (a spatial goal is a 3-D position,
``[goal] position_m``; a planar one a pose in the plane, ``[goal] pose``: rsplan.tasks.load), and
the model stage of each pipeline checks that the model's chain is of that kind (a planar model
for a spatial task, or a spatial one for a planar task, is refused in one line). Everything
downstream asks the plan which pipeline made it (``plan.pipeline``), never the task's type:

- ``planar``: rsplan.planners.planar (the paper's method on (x_e, y_e, Psi_e), Eq. 1-55), its
  report rsplan.reports.planar;
- ``spatial``: rsplan.planners.spatial (the same method on a 3-D grid of end-effector positions
  and a base that turns about three axes), its report rsplan.reports.spatial.

Both planners' results satisfy :class:`Plan`.
"""
from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Protocol, runtime_checkable

from rsplan.core.errors import TaskError
from rsplan.planar.chain import Chain
from rsplan.planar.kinds import kind_of
from rsplan.planners.shared import SharedStages
from rsplan.tasks import load
from rsplan.tasks.planar import PLANNERS as PLANAR_PLANNERS
from rsplan.tasks.planar import Task
from rsplan.tasks.reader import PLANNERS as SPATIAL_PLANNERS  # rsplan.tasks.spatial.PLANNERS, without importing it

if TYPE_CHECKING:  # the spatial task module is imported by the spatial reader (rsplan.tasks.load), not here
    from rsplan.tasks.spatial import SpatialTask


@runtime_checkable
class Plan(Protocol):
    """What every planner returns (rsplan.planners.planar.Plan, rsplan.planners.spatial.SpatialPlan).

    Attributes:
      pipeline: "planar" or "spatial", the pipeline that made it.
      task: the task planned (its ``planner`` the one that planned it).
      realizable: Eq. 23's verdict; reason: why, one of the stable reason strings
        (rsplan.core.outcome); detail: the figures behind it, in words.
      reason_kind: "proof", "search" or "condition" for a refusal, None when realizable.
      trajectory: what the simulator executes: the joint trajectory theta(t) (rad, s) with the
        predicted base attitude, or None when there is no path.
    """

    pipeline: str
    task: Task | SpatialTask
    realizable: bool
    reason: str
    detail: str
    trajectory: object | None

    @property
    def reason_kind(self) -> str | None: ...

    def report(self) -> dict:
        """The plan's JSON report (degrees at this edge only, every key with its unit)."""


@dataclass(frozen=True)
class Pipeline:
    """One pipeline: its name, the planners its tasks may name, and its planner function."""

    name: str
    planners: tuple[str, ...]
    plan: Callable[..., Plan]


def _plan_planar(task, **kw):
    from rsplan.planners import planar

    return planar.plan(task, **kw)


def _plan_spatial(task, **kw):
    from rsplan.planners import spatial

    return spatial.plan_spatial(task, **kw)


# Each planner is imported when its first task is planned: a planar run does not load the spatial one.
PLANAR = Pipeline("planar", PLANAR_PLANNERS, _plan_planar)
SPATIAL = Pipeline("spatial", SPATIAL_PLANNERS, _plan_spatial)


def pipeline_of(task: Task | SpatialTask) -> Pipeline:
    """The pipeline of ``task``: the one choice (see the module docstring)."""
    spatial = sys.modules.get("rsplan.tasks.spatial")  # a spatial task exists only once its module is loaded
    if spatial is not None and isinstance(task, spatial.SpatialTask):
        return SPATIAL
    if isinstance(task, Task):
        return PLANAR
    raise TypeError(f"not a task: {type(task).__name__} (rsplan.load_task reads one)")


def with_planner(task: Task | SpatialTask, planner: str | None) -> Task | SpatialTask:
    """``task`` with its planner replaced by ``planner`` (None: the task's own); a planner its
    pipeline does not have is a TaskError."""
    if planner is None or planner == task.planner:
        return task
    pipe = pipeline_of(task)
    if planner not in pipe.planners:
        words = " or ".join(pipe.planners)
        raise TaskError(f"--planner {planner}: a {pipe.name} task is planned by {words}")
    aims = getattr(task, "goal_base_attitude", None) if pipe is PLANAR else getattr(task, "goal_base_quat", None)
    if planner == "paper" and aims is not None:
        raise TaskError(f"--planner paper: {task.source}: the task's goal has a base attitude, which the paper planner "
                        "cannot aim; use attitude or hold")
    return dataclasses.replace(task, planner=planner)


def load_task(path: str | Path) -> Task | SpatialTask:
    """Read and validate a task file, planar or spatial.

    Args:
      path: the TOML file; relative model paths in it resolve against its folder.
    Returns:
      rsplan.tasks.planar.Task or rsplan.tasks.spatial.SpatialTask (degrees in the file,
      radians and unit quaternions (w, x, y, z) in the result).
    Raises:
      rsplan.TaskError: one line naming the file, the key and what was expected.
    """
    return load.load_task(path)


def plan(task: Task | SpatialTask, *, planner: str | None = None, progress: Callable | None = None,
         shared: SharedStages | None = None) -> Plan:
    """Plan ``task`` with its own planner or ``planner`` ("attitude", "paper", "hold" for planar
    tasks; "attitude", "paper" for spatial ones).

    Args:
      task: from :func:`load_task`.
      planner: overrides the task's ``planner`` key.
      progress: called as ``progress(description)`` when a stage starts (and, by the planar
        attitude-aware search, ``progress(description, fraction)``).
      shared: the stages this task's plans with other planners computed (SharedStages), reused.
    Returns:
      a :class:`Plan`: ``realizable``, ``reason``, ``reason_kind``, ``trajectory``, ``report()``.
    Raises:
      rsplan.TaskError / rsplan.ModelError: bad input (a task the model does not fit, a model
      that is not a free-floating chain), one line each. An unrealizable task is not an error:
      it is a plan with ``realizable`` False.
    """
    task = with_planner(task, planner)
    return pipeline_of(task).plan(task, progress=progress, shared=shared)


def kind_of_chain(chain):
    """The kind of any chain (rsplan.core.kind.ChainKind): planar (rsplan.planar.chain.Chain,
    rsplan.planar.kinds.kind_of) or spatial (rsplan.spatial.chain.SpatialChain,
    rsplan.spatial.kinds.spatial_kind_of)."""
    if isinstance(chain, Chain):
        return kind_of(chain.n)
    from rsplan.spatial.kinds import spatial_kind_of

    return spatial_kind_of(chain)
