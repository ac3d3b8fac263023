"""A task file of either kind: planar (rsplan.tasks.planar.Task) or spatial
(rsplan.tasks.spatial.SpatialTask, whose ``[goal]`` has ``position_m``)."""
from __future__ import annotations

import tomllib
from pathlib import Path

from typing import TYPE_CHECKING

from rsplan.tasks.planar import Task
from rsplan.tasks.planar import load_task as load_planar_task
from rsplan.tasks.reader import file_problem

if TYPE_CHECKING:  # the spatial reader is imported for a spatial file only (a planar run does not load it)
    from rsplan.tasks.spatial import SpatialTask


def is_spatial(data: dict) -> bool:
    """Whether parsed task TOML ``data`` is a spatial task (its [goal] has position_m)."""
    goal = data.get("goal")
    return isinstance(goal, dict) and "position_m" in goal


def load_task(path: str | Path) -> Task | SpatialTask:
    """Read and validate the task file ``path``, planar or spatial (the keys decide: a ``[goal]``
    with ``position_m`` is spatial). Raises rsplan.TaskError (one line naming the file and the
    key) for a file that is not a valid task, ModelError never: the model is read when planned."""
    path = Path(path)
    why = file_problem(path) if "\0" not in str(path) else "contains a NUL character"
    if why is None:
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8").removeprefix("\ufeff"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
            data = None  # the planar reader says what is wrong, in its words
        if isinstance(data, dict) and is_spatial(data):
            from rsplan.tasks.spatial import load_spatial_task

            return load_spatial_task(path)
    return load_planar_task(path)
