"""The embedded paper example: ``tasks/paper_3dof.toml`` and ``mjcf/ffsm_3dof.xml``."""
from __future__ import annotations

from pathlib import Path

from rsplan.core.errors import TaskError
from rsplan.tasks.planar import Task, parse_task

ROOT = Path(__file__).resolve().parent.parent.parent
MJCF_DIR = ROOT / "mjcf"
TASKS_DIR = ROOT / "tasks"
PAPER_TASK = TASKS_DIR / "paper_3dof.toml"
PAPER_MODEL = MJCF_DIR / "ffsm_3dof.xml"
EMBEDDED = "<embedded paper example>"


def paper_task() -> Task:
    """The paper's task (Section IV.D) with its via point."""
    if not PAPER_TASK.is_file():
        raise TaskError(f"{EMBEDDED}: {PAPER_TASK} is missing; install rsplan from its source "
                        "tree (pip install -e .)")
    return parse_task(PAPER_TASK.read_text(encoding="utf-8"), EMBEDDED, TASKS_DIR)
