"""The stages a task's planners compute alike, computed once and shared between them."""
from __future__ import annotations

import dataclasses


class SharedStages:
    """The stages every planner of one task computes alike (model, ranges, spaces, cross-checks,
    constraints and limits, the shortest PGRS path, its timing and integration), kept by the
    first :func:`plan` of the task and reused by the next ones (rsplan verify plans a task with
    each planner it has expectations for, in turn). Only tasks that differ in ``planner`` alone,
    field by field the same objects (``dataclasses.replace(task, planner=...)``), may share one:
    another task is refused (ValueError), so that a stage cannot leak from one task to another.

    ``reused`` names the stages the last plan took from here; its ``timings_s`` then hold only
    what it computed itself (the reused stages' laps are dropped, :func:`_own_times`)."""

    def __init__(self):
        self.task = None
        self.values: dict = {}
        self.reused: list[str] = []

    def bind(self, task) -> "SharedStages":
        if self.task is None:
            self.task = task
        elif any(getattr(task, f.name) is not getattr(self.task, f.name)
                 for f in dataclasses.fields(task) if f.name != "planner"):
            raise ValueError(f"SharedStages: {task.source} is not the task these stages were computed for "
                             f"({self.task.source}), or not the same objects but its planner")
        self.reused = []
        return self

    def get(self, name: str, compute):
        if name in self.values:
            self.reused.append(name)
            return self.values[name]
        value = compute()
        self.values[name] = value
        return value
