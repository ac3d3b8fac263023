"""A run of a planar task: plan, simulate, verify, report (``rsplan run`` and ``sim.run``).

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
   under that name. Where the plan declares geom pairs (``plan.collision``), ``measured`` also
   holds ``min_clearance_m``, ``clearance_m_by_pair`` and ``contacts``, and ``sim.collision`` the
   pairs checked and the margin (sim.physics.clearance).

With another planner than the task's own (``--planner paper`` on a task of the default
attitude-aware planner) every file is ``DIR/<name>.paper.*`` (:func:`run_name`). On the console
each stage says what it is doing on stderr (sim.cli.console), and the run ends with the verdict, the
files and the command that opens the Rerun recording.

Exit codes: 0 pass, 1 fail, 2 bad input (one line on stderr), 3 not realizable.
"""
from __future__ import annotations

import time

from rsplan.core.jsonio import json_text
from rsplan.pipeline import with_planner

from sim.recording.files import RunFiles, run_name
from sim.physics.beside import Lane
from sim.physics.verdict import FAIL, judge, precheck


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
    """The report's ``sim`` block; where the plan declares geom pairs, with their ``collision``
    block (the pairs checked, the margin: sim.physics.clearance.ClearanceRun.block)."""
    out = {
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
    if getattr(result, "clearance", None) is not None:
        out["collision"] = result.clearance.block()
    return out


def run(task, out_dir, *, planner: str | None = None, plan=None, record: bool = True, progress=None,
        on_plan=None, shared=None) -> dict:
    """Plan, simulate, judge and (optionally) record ``task`` with its own planner or
    ``planner`` (or execute ``plan``, a rsplan.planners.planar.Plan of it, without planning
    again); write ``out_dir/<run_name>.json`` (and ``.mcap``, ``.rrd``) and return its report.

    ``progress``, when given, hears every stage as ``progress(description, fraction=None)``
    (planning, simulating, the recordings: a sim.cli.console.Status). ``on_plan`` is called with
    the plan's report before the simulation starts (the console prints its summary then; its
    cross-check blocks are null there, the cross-checks running beside the simulation).
    A plan whose predicted base attitude already leaves the limits is reported as such first
    (its failures lead the list) and then simulated all the same, so that the report also
    holds what physics measured. The output folder is checked before any work; the report and
    the recordings are committed as one set (sim.recording.files.RunFiles), and a run that stops for any
    reason leaves the previous set as it was. When recording, the Rerun writer process starts
    first so that its imports overlap planning and simulation. ``shared``: an
    rsplan.planners.shared.SharedStages of this task's runs with other planners (rsplan verify).
    """
    files = RunFiles(out_dir, run_name(task, planner))
    task = with_planner(task, planner)  # a planner the task's pipeline does not have: one line, before any work
    files.check()
    worker = _start_rrd_worker() if record else None
    try:
        report, p, result = _plan_and_simulate(task, plan, progress=progress, on_plan=on_plan, shared=shared,
                                               beside=_recording_imports if record else None)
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


def _start_rrd_worker():
    """Start the Rerun writer early (see sim.recording.rrd_worker.RrdWorker); None when it cannot start."""
    from sim.recording.rrd_worker import RrdWorker  # a run that records only

    try:
        return RrdWorker()
    except Exception:  # recording still works in-process, only slower
        return None


def _recording_imports():
    from sim.recording import mcapfile

    mcapfile.preload()


def _plan_and_simulate(task, p=None, *, progress, on_plan, shared=None, beside=None):
    """(report, plan, SimResult or None): the plan report with the measured blocks. ``beside``:
    work of the caller's to run beside the rollout, after the plan's cross-checks."""
    # The CLI has imported these already (sim.cli.main: in one piece, so that a Ctrl-C cannot cut
    # one in the middle); for a library caller they load here.
    from rsplan.planners.planar import plan_checks_later

    from sim.physics.execute import simulate
    from sim.physics.measure import measure

    checks = None
    if p is None:  # the cross-checks decide nothing: computed beside the simulation
        p, checks = plan_checks_later(task, progress=progress, shared=shared)
    pre = precheck(p)
    if on_plan is not None:
        on_plan(_plan_report(p, pre))  # its cross_check block null until the checks are done
    result = None
    if p.trajectory is not None and p.realizable:
        later = []  # on the lane with the rollout: before it, this work would slow the control table's

        def stepping():
            later.extend(lane.submit(fn) for fn in (checks, beside) if fn is not None)

        with Lane() as lane:
            try:
                result = simulate(p, progress=None if progress is None else SimProgress(progress, p.trajectory.duration_s),
                                  lane=lane, on_stepping=stepping)
            except Exception:  # a run that stops (a divergence rsplan verify reports, then goes on) leaves
                for ticket in later:  # no work of its own behind it: the checks write the task's shared stages
                    ticket.wait()
                raise
            if checks is not None:  # the caller's own work is not waited for: it fails, if at all, where it is used
                p = later[0].result()
    elif checks is not None:
        p = checks()
    report = _plan_report(p, pre)
    if result is not None:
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


def _plan_report(p, pre) -> dict:
    """The plan's report with the measured blocks empty and the precheck's verdict, if any."""
    report = p.report()
    report.update(measured=None, verdict=None, failures=[], sim=None, simulated=False)
    if pre is not None:
        report["verdict"] = pre.status
        report["failures"] = list(pre.failures)
        report["predicted_leaves_limits"] = pre.status == FAIL
    return report


