"""A helper process that imports the Rerun SDK ahead of time and writes ``.rrd`` files.

``import rerun`` (with pyarrow) takes ~0.3 s, about as long as a whole paper simulation; a run
that will record starts :class:`RrdWorker` first, so the import happens on the other core while
the task is planned and simulated.
"""
from __future__ import annotations

from pathlib import Path

from . import rerun_log


class RrdWorker:
    """A helper process that imports the Rerun SDK ahead of time and writes ``.rrd`` files.

    ``import rerun`` (with pyarrow) takes ~0.3 s, about as long as a whole paper simulation; a
    run that will record starts this worker first, so the import happens on the other core while
    the task is planned and simulated. The worker is a fresh interpreter ("spawn"): it shares no
    state with MuJoCo. It receives the :class:`RunData` bundle by pipe, writes the file and
    answers "ok" or the error; closing the pipe ends it.
    """

    def __init__(self):
        import multiprocessing

        ctx = multiprocessing.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_rrd_worker_main, args=(child,), daemon=True,
                                 name="rsplan-rrd-writer")
        self._proc.start()
        child.close()

    def submit(self, data, path: Path):
        self._conn.send((data, str(path)))

    def wait(self):
        """Block until the submitted file is written; raise RuntimeError with the worker's error."""
        try:
            status, message = self._conn.recv()
        except EOFError:
            raise RuntimeError("the Rerun writer process ended unexpectedly") from None
        if status != "ok":
            raise RuntimeError(f"writing the .rrd failed: {message}")

    def close(self):
        try:
            self._conn.close()
        finally:
            self._proc.join(timeout=5)
            if self._proc.is_alive():
                self._proc.terminate()


def _rrd_worker_main(conn):
    import rerun  # noqa: F401  (the slow import this process exists for)

    while True:
        try:
            data, path = conn.recv()
        except (EOFError, KeyboardInterrupt):
            return
        try:
            rerun_log.write_rrd(data, Path(path))
            conn.send(("ok", ""))
        except BaseException as exc:  # report, do not die: the parent decides
            conn.send(("error", f"{type(exc).__name__}: {exc}"))
