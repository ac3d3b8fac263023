"""A pytest plugin (entry point ``pytest11``): task files as test items.

``pytest tasks/`` collects every ``*.toml`` with an ``[expect]`` table and makes one item per
planner it has expectations for (``verdict`` for the attitude-aware planner, ``verdict_paper``
for the paper's, ``verdict_hold`` for the base-holding one: sim.campaign.verify.PLANNERS), named
``<file>::attitude``, ``<file>::paper`` and ``<file>::hold``. Each item plans, simulates
in MuJoCo and judges the run exactly as ``rsplan verify`` does (:func:`sim.campaign.verify.check_one`),
without recordings, in a temporary folder. A failing item's message is the verify problem
(the verdict, reason or failure that differs) followed by the run's failures, each naming its
figure, value and limit. So ``-k``, ``-x``, ``--junitxml`` and pytest-xdist work as for any
test. A file that does not load is one failing item with the one-line error.

``pytest -p no:rsplan`` turns the plugin off. Only task files are touched: a TOML without
``[expect]`` is not collected.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import pytest


def pytest_collect_file(file_path: Path, parent):
    if file_path.suffix == ".toml" and _has_expect(file_path):
        return TaskFile.from_parent(parent, path=file_path)
    return None


def _has_expect(path: Path) -> bool:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError):
        return False
    return any(line.strip().startswith("[expect]") for line in text.splitlines())


class TaskFile(pytest.File):
    """A task file: one item per planner with an expectation."""

    def collect(self):
        from rsplan.core.errors import RsplanError
        from rsplan.tasks.load import load_task

        from sim.campaign.verify import PLANNERS

        try:
            task = load_task(self.path)  # planar or spatial
        except RsplanError as exc:
            yield TaskItem.from_parent(self, name="load", task=None, planner="", suffix="", error=str(exc))
            return
        for planner, suffix in PLANNERS:
            if ("verdict" + suffix) in task.expect:
                yield TaskItem.from_parent(self, name=planner, task=task, planner=planner, suffix=suffix)


class TaskFailed(Exception):
    """What differs from the task's expectation (lines)."""


class TaskItem(pytest.Item):
    def __init__(self, *, task, planner: str, suffix: str, error: str = "", **kw):
        super().__init__(**kw)
        self.task, self.planner, self.suffix, self.error = task, planner, suffix, error

    def runtest(self):
        from rsplan.core.errors import RsplanError
        from sim.api import run
        from sim.campaign.verify import check_one

        if self.error:
            raise TaskFailed([self.error])
        with tempfile.TemporaryDirectory(prefix="rsplan-task-") as out:
            try:
                report = run(self.task, out=Path(out), planner=self.planner, record=False).report()
            except RsplanError as exc:
                raise TaskFailed([" ".join(str(exc).split())]) from None
        problems = check_one(report, self.task.expect, self.suffix)
        if problems:
            raise TaskFailed(problems + [f"run failure: {f}" for f in report.get("failures", [])
                                         if not any(f in p for p in problems)])

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, TaskFailed):
            return "\n".join(excinfo.value.args[0])
        return super().repr_failure(excinfo)

    def reportinfo(self):
        return self.path, 0, f"task {self.path.name} ({self.planner or 'load'})"
