"""Recordings of a run: ``DIR/<name>.mcap`` (Foxglove) and ``DIR/<name>.rrd`` (Rerun), as one
transaction.

``record_run(plan, result, report, out_dir)`` is the one entry point: it builds the bundle both
files hold (sim.rundata.prepare), has each format written by its own module (sim.mcap_log,
sim.rerun_log; the ``.rrd`` by a sim.rrd_worker.RrdWorker when one is given), each to a
temporary name beside its final one, and renames both only when both are complete. On any
failure (or KeyboardInterrupt) the temporaries are removed and no file appears under a final
name; a failure between the two renames takes the first one back.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from . import mcap_log, rerun_log
from .errors import SimError
from .rrd_worker import RrdWorker
from .rundata import DEFAULT_MAX_PGRS_POINTS, DEFAULT_RATE_HZ, prepare


def _temp_beside(final: Path) -> Path:
    """An empty file beside ``final``, with the permissions a plain ``open`` would give it."""
    fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    return Path(tmp)


def record_run(plan, result, report: dict, out_dir, *, rate_hz: float = DEFAULT_RATE_HZ,
               max_pgrs_points: int = DEFAULT_MAX_PGRS_POINTS, mcap: bool = True,
               rrd: bool = True, worker: RrdWorker | None = None) -> dict[str, Path]:
    """Write ``out_dir/<name>.mcap`` and ``out_dir/<name>.rrd`` for one run; return their paths.

    Both are written to temporary names beside the final ones and renamed only when both are
    complete; if anything fails (or the run is interrupted) the temporaries are removed and no
    file appears under a final name. With a :class:`RrdWorker` the ``.rrd`` is written by it,
    while this process writes the ``.mcap``.
    """
    if worker is not None:
        def write_rrd(data, tmp):
            worker.submit(data, tmp)
    else:
        write_rrd = rerun_log.write_rrd

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    data = prepare(plan, result, report, rate_hz=rate_hz, max_pgrs_points=max_pgrs_points)
    jobs = []
    if rrd:  # first, so that a worker writes it while the MCAP is written here
        jobs.append(("rrd", out_dir / f"{data.name}.rrd", write_rrd))
    if mcap:
        jobs.append(("mcap", out_dir / f"{data.name}.mcap", mcap_log.write_mcap))
    temps: list[Path] = []
    renamed: list[Path] = []
    submitted = False
    try:
        done = []
        for key, final, writer in jobs:
            tmp = _temp_beside(final)
            temps.append(tmp)
            writer(data, tmp)
            submitted |= key == "rrd" and worker is not None
            done.append((key, tmp, final))
        if submitted:
            submitted = False
            worker.wait()
        paths = {}
        for key, tmp, final in done:
            os.replace(tmp, final)
            renamed.append(final)
            paths[key] = final
        renamed = []
        return paths
    except OSError as exc:
        raise SimError(f"{out_dir}: cannot write the recordings: {exc}") from None
    except RuntimeError as exc:
        raise SimError(f"{out_dir}: {exc}") from None
    finally:
        if submitted:  # let the worker finish before its temporary is removed
            try:
                worker.wait()
            except RuntimeError:
                pass
        for path in temps + renamed:  # a failure after a rename takes that file back too
            try:
                path.unlink()
            except (FileNotFoundError, IsADirectoryError, PermissionError):
                pass
