"""rsplan: representation-space path planning for free-floating space manipulators, planar and
spatial.

Jia, Yuan & Chen, "Representation Space Analytical Method for Path Planning of Free-Floating
Space Manipulators", IEEE Access 7, 2019. Pure planning: numpy/scipy functions and frozen
dataclasses; mujoco is used only to read models. rsplan never imports sim (which executes the
plans in MuJoCo).

The Python entry points (rsplan.pipeline)::

    task = rsplan.load_task("tasks/paper_3dof.toml")   # planar or spatial
    p = rsplan.plan(task)                              # or plan(task, planner="paper")
    p.realizable, p.reason, p.reason_kind, p.report()

The names below load on first use, so that ``import rsplan.core.errors`` stays light.
"""
from rsplan.core.errors import ModelError, PlanningError, RsplanError, TaskError

__version__ = "0.1.0"
__all__ = ["ModelError", "PlanningError", "RsplanError", "TaskError", "Plan", "SpatialTask", "Task", "load_task",
           "parse_task", "plan", "pipeline_of"]

_LAZY = {"load_task": "rsplan.pipeline", "plan": "rsplan.pipeline", "Plan": "rsplan.pipeline",
         "pipeline_of": "rsplan.pipeline", "Task": "rsplan.tasks.planar", "parse_task": "rsplan.tasks.planar",
         "SpatialTask": "rsplan.tasks.spatial"}


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'rsplan' has no attribute {name!r}")
