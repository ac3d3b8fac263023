"""``rsplan run [TASK.toml] [--out DIR] [--no-record]``: plan, simulate, verify, report.

1. Plan the task (the embedded paper example when none is given).
2. :func:`sim.physics.verdict.precheck`: an unrealizable task (exit 3) is reported without simulating;
   a plan whose predicted base attitude already leaves the limits is reported as such before
   the simulation (exit 1), and simulated all the same so that the report holds the measurement.
3. :func:`sim.physics.execute.simulate` with the task's ``[sim]`` settings, progress on stderr.
4. :func:`sim.physics.measure.measure` and :func:`sim.physics.verdict.judge`.
5. Recordings (``sim.recording.record.record_run``: ``DIR/<name>.mcap`` and ``.rrd``) unless
   ``--no-record``; their paths go into the report under ``logs``.
6. ``DIR/<name>.json`` last, atomically: the plan report (rsplan.reports.planar.plan_report) plus
   ``measured``, ``verdict``, ``failures`` and ``sim``. A run that stops on an error leaves nothing
   under that name.

With another planner than the task's own (``--planner paper`` on a task of the default
attitude-aware planner) every file is ``DIR/<name>.paper.*`` (:func:`run_name`). On the console
each stage says what it is doing on stderr (sim.cli.console), and the run ends with the verdict, the
files and the command that opens the Rerun recording.

Exit codes: 0 pass, 1 fail, 2 bad input (one line on stderr), 3 not realizable.
"""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from rsplan.core.jsonio import json_text
from rsplan.tasks.planar import PLANNERS

from sim.recording.files import RunFiles, run_name
from sim.recording.rrd_worker import RrdWorker
from sim.cli.summary import load_task_arg, plan_summary, planner_words, run_summary, view_command
from sim.physics.verdict import FAIL, UNREALIZABLE, judge, precheck

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_UNREALIZABLE = 0, 1, 2, 3


def build(subparsers):
    """Register ``run`` on the ``rsplan`` command's subparsers."""
    p = subparsers.add_parser("run", help="plan, simulate in MuJoCo, verify and write the run's report")
    p.add_argument("task", nargs="?", help="task file (TOML); default: the embedded paper example")
    p.add_argument("--out", default="logs", help="output folder (default logs/)")
    p.add_argument("--no-record", action="store_true", help="do not write the MCAP and Rerun recordings")
    p.add_argument("--planner", choices=PLANNERS,
                   help="override the task's planner: attitude-aware (default), the plain paper planner, or hold "
                        "(the base held along a joint path)")
    p.set_defaults(func=cmd_run, imports=("rsplan.planners.planar", "rsplan.reports.planar", "sim.physics.execute", "sim.physics.measure",
                                          "sim.recording.record"))


class SimProgress:
    """simulate's ``progress(fraction, t_sim_s)`` as status lines (sim.cli.console.Status). "wall"
    counts from the simulation's start, as the report's ``sim.wall_s`` does."""

    def __init__(self, status, duration_s: float):
        self.status, self.duration_s, self.t0 = status, float(duration_s), None

    def __call__(self, fraction: float, t_sim: float):
        now = time.perf_counter()
        if self.t0 is None:
            self.t0 = now
        self.status(f"simulating: {100.0 * fraction:5.1f}% ({t_sim:.2f} of {self.duration_s:.2f} s simulated, "
                    f"{now - self.t0:.2f} s wall)", fraction)


def sim_block(result) -> dict:
    """The report's ``sim`` block."""
    return {
        "integrator": result.integrator,
        "timestep_s": float(result.timestep_s),
        "steps": int(result.steps),
        "wall_s": float(result.wall_s),
        "real_time_factor": float(result.real_time_factor),
        "simulated_s": float(result.steps * result.timestep_s),
        "sample_interval_s": float(result.record_every * result.timestep_s),
        "samples": int(len(result.t)),
        "model": result.model_path,
        "controller": result.controller,
        "timings_s": {k: float(v) for k, v in result.timings_s.items()},
    }


def run_task(task, out_dir, *, planner: str | None = None, record: bool = True, progress=None,
             echo=None, shared=None) -> dict:
    """Plan, simulate, judge and (optionally) record ``task`` with its own planner or
    ``planner``; write ``out_dir/<run_name>.json`` (and ``.mcap``, ``.rrd``) and return its report.

    ``progress``, when given, hears every stage as ``progress(description, fraction=None)``
    (planning, simulating, the recordings: a sim.cli.console.Status). ``echo`` receives the plan summary before the simulation starts (e.g. ``print``).
    A plan whose predicted base attitude already leaves the limits is reported as such first
    (its failures lead the list) and then simulated all the same, so that the report also
    holds what physics measured. The output folder is checked before any work; the report and
    the recordings are committed as one set (sim.recording.files.RunFiles), and a run that stops for any
    reason leaves the previous set as it was. When recording, the Rerun writer process starts
    first so that its imports overlap planning and simulation. ``shared``: an
    rsplan.planners.planar.SharedStages of this task's runs with other planners (rsplan verify).
    """
    files = RunFiles(out_dir, run_name(task, planner))
    if planner is not None:
        task = dataclasses.replace(task, planner=planner)
    files.check()
    worker = _start_rrd_worker() if record else None
    try:
        report, p, result = _plan_and_simulate(task, progress=progress, echo=echo, shared=shared)
        if result is not None and record:
            from sim.recording.record import write_recordings

            t0 = time.perf_counter()
            write_recordings(p, result, report, files, worker=worker, progress=progress)
            report["sim"]["timings_s"]["record"] = time.perf_counter() - t0
        report["logs"] = {key: str(files.finals[key]) for key in files.temps}
        text = json_text(report)  # before any rename: a report that cannot be written changes nothing
        with open(files.temp("json"), "w", encoding="utf-8") as fh:
            fh.write(text)
        files.commit()
        return report
    except BaseException:
        if worker is not None:
            worker.stop()
            worker = None
        files.discard()
        raise
    finally:
        if worker is not None:
            worker.close()


def _run_spatial(args, task, planner) -> int:
    """``rsplan run`` of a spatial task (sim.spatial_runner): the report and the recordings."""
    from sim.spatial_runner import run_spatial, spatial_planner, summary

    spatial_planner(task, planner)  # a planner a spatial task does not have: one line, before any work
    args.status(f"planning: {task.name}, spatial, {planner_words(planner or task.planner)} planner")
    try:
        report = run_spatial(task, args.out, planner=planner, progress=args.status, record=not args.no_record)
    finally:
        args.status.close()
    print(summary(report))
    print(f"  verdict: {(report['verdict'] or '').upper()}")
    print(f"  report: {report['report']}")
    for key in ("mcap", "rrd"):
        if (report.get("logs") or {}).get(key):
            print(f"  {key}: {report['logs'][key]}")
    if (report.get("logs") or {}).get("rrd"):
        print(f"  view: {view_command(report['logs']['rrd'])}")
    if report["verdict"] == UNREALIZABLE:
        return EXIT_UNREALIZABLE
    return EXIT_FAIL if report["verdict"] == FAIL else EXIT_OK


def _start_rrd_worker():
    """Start the Rerun writer early (see sim.recording.rrd_worker.RrdWorker); None when it cannot start."""
    try:
        return RrdWorker()
    except Exception:  # recording still works in-process, only slower
        return None


def _plan_and_simulate(task, *, progress, echo, shared=None):
    """(report, plan, SimResult or None): the plan report with the measured blocks."""
    # The CLI has imported these already (sim.cli.main: in one piece, so that a Ctrl-C cannot cut
    # one in the middle); for a library caller they load here.
    from rsplan.planners.planar import plan
    from rsplan.reports.planar import plan_report

    from sim.physics.execute import simulate
    from sim.physics.measure import measure

    p = plan(task, progress=progress, shared=shared)
    report = plan_report(p)
    report.update(measured=None, verdict=None, failures=[], sim=None, simulated=False)
    if echo is not None:
        echo(plan_summary(report))
    pre = precheck(p)
    result = None
    if pre is not None:
        report["verdict"] = pre.status
        report["failures"] = list(pre.failures)
        report["predicted_leaves_limits"] = pre.status == FAIL
        if echo is not None and pre.status == FAIL:
            echo("  " + "\n  ".join(pre.failures))
    if p.trajectory is not None and p.realizable:
        result = simulate(p, progress=None if progress is None else SimProgress(progress, p.trajectory.duration_s))
        measured = measure(result)
        v = judge(p, measured)
        report["measured"] = measured.report()
        report["verdict"] = FAIL if (pre is not None or not v.passed) else v.status
        report["failures"] = list(pre.failures if pre is not None else ()) + list(v.failures)
        report["simulated"] = True
        report["sim"] = sim_block(result)
        report["checks"] = [{"figure": c.figure, "value": c.value, "limit": c.limit, "ok": c.ok}
                            for c in v.checks]
    return report, p, result


def cmd_run(args) -> int:
    task = load_task_arg(args.task)
    planner = getattr(args, "planner", None)
    status = args.status
    from sim.spatial_runner import is_spatial_task

    if is_spatial_task(task):
        return _run_spatial(args, task, planner)

    def echo(text):
        status.close()
        print(text, flush=True)

    status(f"planning: {task.name}, {planner_words(planner or task.planner)} planner")
    try:
        report = run_task(task, args.out, planner=planner, record=not args.no_record, progress=status, echo=echo)
    finally:
        status.close()
    print(run_summary(report, Path(args.out) / (run_name(task, planner) + ".json")))
    if report["verdict"] == UNREALIZABLE:
        return EXIT_UNREALIZABLE
    return EXIT_FAIL if report["verdict"] == FAIL else EXIT_OK
