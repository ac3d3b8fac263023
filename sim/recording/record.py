"""Recordings of a run: ``DIR/<name>.mcap`` (Foxglove) and ``DIR/<name>.rrd`` (Rerun).

:func:`write_recordings` builds the bundle both files hold (sim.recording.rundata.prepare) and has each
format written by its own module (sim.recording.mcapfile, sim.recording.rrd; the ``.rrd`` by a
sim.recording.rrd_worker.RrdWorker when one is given, while this process writes the ``.mcap``), each to a
temporary of a sim.recording.files.RunFiles. The run (sim.runs.planar) commits them with its report as one set;
:func:`record_run` writes and commits the two recordings alone.
"""
from __future__ import annotations

from pathlib import Path

from sim.recording import mcapfile as mcap_log
from sim.recording import rrd as rerun_log
from sim.errors import SimError
from sim.recording.files import RunFiles
from sim.recording.rrd_worker import RrdWorker
from sim.recording.rundata import DEFAULT_MAX_PGRS_POINTS, DEFAULT_RATE_HZ, prepare


def write_recordings(plan, result, report: dict, files: RunFiles, *, worker: RrdWorker | None = None,
                     rate_hz: float = DEFAULT_RATE_HZ, max_pgrs_points: int = DEFAULT_MAX_PGRS_POINTS,
                     mcap: bool = True, rrd: bool = True, progress=None) -> None:
    """Write the recordings to temporaries of ``files`` (its "mcap" and "rrd"). On any failure
    or interrupt the worker is stopped before this returns, so no process writes a temporary
    the caller is about to remove. ``progress(description)`` hears each step (sim.cli.console)."""
    say = progress or (lambda description, fraction=None: None)
    rrd_name, mcap_name = files.finals.get("rrd", Path(".rrd")).name, files.finals.get("mcap", Path(".mcap")).name
    say("recordings: preparing the samples, frames and PGRS points")
    data = prepare(plan, result, report, rate_hz=rate_hz, max_pgrs_points=max_pgrs_points)
    try:
        if rrd and worker is not None:  # first, so that the worker writes it while the MCAP is written here
            worker.submit(data, files.temp("rrd"))
        elif rrd:
            say(f"recordings: writing {rrd_name} (Rerun)")
            rerun_log.write_rrd(data, files.temp("rrd"))
        if mcap:
            say(f"recordings: writing {mcap_name} (MCAP)" + (f"; {rrd_name} in the Rerun writer process"
                                                              if rrd and worker is not None else ""))
            mcap_log.write_mcap(data, files.temp("mcap"))
        if rrd and worker is not None:
            say(f"recordings: waiting for the Rerun writer to finish {rrd_name}")
            worker.wait()
    except OSError as exc:
        if worker is not None:
            worker.stop()
        raise SimError(f"{files.out_dir}: cannot write the recordings: {exc.strerror or exc}") from None
    except RuntimeError as exc:
        if worker is not None:
            worker.stop()
        raise SimError(f"{files.out_dir}: {exc}") from None
    except BaseException:
        if worker is not None:
            worker.stop()
        raise


def record_run(plan, result, report: dict, out_dir, *, rate_hz: float = DEFAULT_RATE_HZ,
               max_pgrs_points: int = DEFAULT_MAX_PGRS_POINTS, mcap: bool = True,
               rrd: bool = True, worker: RrdWorker | None = None) -> dict[str, Path]:
    """Write ``out_dir/<name>.mcap`` and ``out_dir/<name>.rrd`` for one run; return their paths.

    Both are written to temporary names beside the final ones and renamed only when both are
    complete; if anything fails (or the run is interrupted) the temporaries are removed and the
    files under the final names are those of before.
    """
    keys = tuple(k for k, on in (("mcap", mcap), ("rrd", rrd)) if on)
    files = RunFiles(out_dir, plan.task.name, keys)
    files.check()
    try:
        write_recordings(plan, result, report, files, worker=worker, rate_hz=rate_hz,
                         max_pgrs_points=max_pgrs_points, mcap=mcap, rrd=rrd)
        return files.commit()
    finally:
        files.discard()
