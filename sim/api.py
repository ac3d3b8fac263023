"""The Python entry points of sim: run a plan in MuJoCo (:func:`run`) and sweep it over perturbed
models (:func:`sweep`), in the spirit of ``mujoco.rollout``: options keyword-only, results typed,
errors of the project's own types (rsplan.RsplanError: one line each, as the CLI prints them).

::

    import rsplan, sim

    task = rsplan.load_task("tasks/paper_3dof.toml")
    r = sim.run(task, out="logs", record=False)    # plan, simulate, judge; logs/paper-3dof.json
    r.verdict, r.passed, r.report()["measured"]["base_attitude_deg"]

The ``rsplan`` command is a thin layer over these (sim.cli).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from rsplan.core.errors import TaskError
from rsplan.core.outcome import PASS, UNREALIZABLE

from sim.pipelines import sim_pipeline
from sim.recording.files import refuse_empty, run_name

DEFAULT_OUT = "logs"


@dataclass(frozen=True)
class Run:
    """A run of one task: the plan, what MuJoCo measured, the verdict and the files.

    Attributes:
      verdict: "pass", "fail" or "unrealizable" (rsplan.core.outcome).
      files: the files written, key -> path ("json", "mcap", "rrd").
    """

    verdict: str
    files: dict
    _report: dict = field(repr=False)

    @property
    def passed(self) -> bool:
        """Whether the run passed: every measured figure within its limit."""
        return self.verdict == PASS

    @property
    def realizable(self) -> bool:
        return self.verdict != UNREALIZABLE

    @property
    def failures(self) -> tuple[str, ...]:
        """Each failed figure with its value and limit, in words."""
        return tuple(self._report.get("failures") or ())

    def report(self) -> dict:
        """The run's JSON report (the file ``files["json"]`` holds): the plan's keys with
        ``measured``, ``verdict``, ``failures`` and ``sim``; degrees at this edge, each key with its unit."""
        return self._report


@dataclass(frozen=True)
class Sweep:
    """A Monte Carlo campaign of one plan over perturbed models (``[sweep]``).

    Attributes:
      verdict: "pass" when the pass rate reaches ``[sweep] require_pass_rate``, "fail" when it
        does not, "unrealizable" when the nominal plan is not realizable.
      pass_rate: samples passed / samples (None when unrealizable).
      files: the files written, suffix -> path (".sweep.json", ".sweep.jsonl", ...).
    """

    verdict: str
    pass_rate: float | None
    files: dict
    _report: dict = field(repr=False)

    @property
    def passed(self) -> bool:
        return self.verdict == PASS

    def report(self) -> dict:
        """The ``.sweep.json`` summary: the pass rate with its Wilson 95 % interval, each figure's
        mean and quantiles, the worst sample (or ``{verdict, reason}`` when unrealizable)."""
        return self._report


def run(task_or_plan, *, out: str | Path | None = None, record: bool = True, planner: str | None = None,
        progress: Callable | None = None, on_plan: Callable[[dict], None] | None = None, shared=None) -> Run:
    """Plan (unless given a plan), simulate in MuJoCo with the base floating freely, judge the
    measured run against the task's limits, and write the report (and the recordings).

    Args:
      task_or_plan: a task (rsplan.load_task) or a plan of one (rsplan.plan), planar or spatial.
      out: the output folder (default ``logs/``); the report is ``out/<name>.json``, or
        ``out/<name>.<planner>.json`` with a ``planner`` other than the task's own. A plan's
        files are always ``out/<name>.json`` (its task carries the planner it was made with):
        give plans of two planners two folders.
      record: also write the recordings ``<name>.mcap`` (Foxglove) and ``<name>.rrd`` (Rerun).
      planner: overrides the task's planner (not with a plan).
      progress: hears each stage as ``progress(description, fraction=None)``.
      on_plan: called with the plan's report before the simulation starts (a dict of its own;
        for a planar plan its ``cross_check`` and ``joint_limits.membership`` are null there: the
        cross-checks run beside the simulation, and the returned report has them).
      shared: rsplan.planners.shared.SharedStages of this task's runs with other planners.
    Returns:
      a :class:`Run`.
    Raises:
      rsplan.RsplanError: bad input (task, model, output folder), one line. A task that is not
      realizable is not an error: its verdict is "unrealizable", and nothing is simulated.
    """
    plan = task_or_plan if hasattr(task_or_plan, "realizable") else None
    task = plan.task if plan is not None else task_or_plan
    if plan is not None and planner is not None:
        raise TaskError("sim.run: planner= goes with a task; a plan has its planner already")
    pipe = sim_pipeline(plan if plan is not None else task)
    refuse_empty(out)
    out = Path(DEFAULT_OUT if out is None else out)
    report = pipe.run(task, out, planner=planner, plan=plan, record=record, progress=progress, on_plan=on_plan,
                      shared=shared)
    files = {"json": str(out / f"{run_name(task, planner)}.json"), **(report.get("logs") or {})}
    return Run(verdict=report["verdict"], files=files, _report=report)


def sweep(task, *, samples: int | None = None, seed: int | None = None, workers: int | None = None,
          backend: str = "local", address: str | None = None, out: str | Path | None = None, resume: bool = False,
          progress: Callable | None = None) -> Sweep:
    """Plan ``task`` once on its nominal model and execute its ``[sweep]``: every sample's physics
    on its own perturbed model, the plan and the controller those of the nominal one.

    Args:
      task: a task with a ``[sweep]`` table (rsplan.load_task), planar or spatial.
      samples, seed: override the table's.
      workers: threads of ``mujoco.rollout`` (local) or Ray CPUs (default: every core).
      backend: "local" or "ray" (a local Ray cluster, or the one at ``address``).
      out: the output folder (default ``logs/``).
      resume: continue the unfinished sweep of this task in ``out``.
      progress: hears ``progress(description, fraction=None)``.
    Returns:
      a :class:`Sweep`.
    Raises:
      rsplan.RsplanError: bad input, one line (nothing new is left in ``out``).
    """
    from sim.campaign.sweep import run_sweep

    report = run_sweep(task, Path(DEFAULT_OUT if out is None else out), samples=samples, seed=seed, workers=workers,
                       progress=progress, resume=resume, backend=backend, address=address)
    return Sweep(verdict=report["verdict"], pass_rate=report.get("pass_rate"), files=dict(report.get("files") or {}),
                 _report=report)
