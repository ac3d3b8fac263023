"""rsplan: representation-space path planning for planar free-floating space manipulators.

Jia, Yuan & Chen, "Representation Space Analytical Method for Path Planning of Free-Floating
Space Manipulators", IEEE Access 7, 2019. Pure planning: numpy/scipy functions and frozen
dataclasses; mujoco is used only to read models. rsplan never imports sim.
"""
from rsplan.core.errors import ModelError, PlanningError, RsplanError, TaskError
from rsplan.tasks.planar import Task, load_task, parse_task

__version__ = "0.1.0"
__all__ = ["ModelError", "PlanningError", "RsplanError", "TaskError", "Task", "load_task", "parse_task"]
