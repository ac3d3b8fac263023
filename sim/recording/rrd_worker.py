"""A helper process that imports the Rerun SDK ahead of time and writes ``.rrd`` files.

``import rerun`` (with pyarrow) takes ~0.3 s, about as long as a whole paper simulation; a run
that will record starts :class:`RrdWorker` first, so the import happens on the other core while
the task is planned and simulated.
"""
from __future__ import annotations

from pathlib import Path

from sim.recording import rrd as rerun_log


class RrdWorker:
    """A helper process that imports the Rerun SDK ahead of time and writes ``.rrd`` files.

    ``import rerun`` (with pyarrow) takes ~0.3 s, about as long as a whole paper simulation; a
    run that will record starts this worker first, so the import happens on the other core while
    the task is planned and simulated. The worker is a fresh interpreter in a process group of its
    own: it shares no state with MuJoCo, and a Ctrl-C at the terminal reaches the run alone, which
    stops it. It receives the :class:`RunData` bundle over a socket pair, writes the file and
    answers "ok" or the error; closing the pipe ends it (and the kernel ends it when the run
    dies).
    """

    def __init__(self):
        import multiprocessing
        import os
        import subprocess
        import sys

        # The child runs in a process group of its own, so a Ctrl-C at the terminal (sent to the
        # foreground group) reaches the run alone, which stops the child: no traceback from a
        # child cut while its interpreter starts, and no window in which the run itself ignores
        # SIGINT (ignoring it while a child started, so that the child inherited the ignore,
        # lost a Ctrl-C that came in those milliseconds). The pipe is a socket pair.
        self._conn, child = multiprocessing.Pipe()
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
        fd = child.fileno()
        self._proc = subprocess.Popen(
            [sys.executable, "-c", "import sys; from sim.recording.rrd_worker import child_main; "
                                   "child_main(int(sys.argv[1]))", str(fd)],
            pass_fds=(fd,), env=env, process_group=0, stdin=subprocess.DEVNULL)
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
        """End the worker when it is idle (it has answered every submission)."""
        import subprocess

        try:
            self._conn.close()
        finally:
            try:
                self._proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.stop()

    def stop(self):
        """End the worker now, whatever it is doing (a run that stops: its file is abandoned)."""
        import subprocess

        self._conn.close()
        if self._proc.poll() is None:
            self._proc.kill()
        try:
            self._proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            pass


def _die_with_parent():
    """Linux: have the kernel end this process when its parent dies, however it dies (an
    orphaned writer would finish a file nobody wants and write to a closed pipe)."""
    import ctypes
    import signal
    import sys

    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass


class _StderrLog:
    """This process's stderr (fd 2) sent to a file: the Rerun SDK reports a failed file sink
    ("Failed to write log stream ...") only as an ERROR line there, not as an exception, and
    the parent's terminal must not get it either."""

    def __init__(self):
        import os
        import tempfile

        self._f = tempfile.TemporaryFile(mode="w+b")
        os.dup2(self._f.fileno(), 2)

    def errors_since(self, pos: int) -> tuple[list[str], int]:
        import re

        self._f.seek(pos)
        text = self._f.read().decode("utf-8", "replace")
        end = self._f.tell()
        lines = [re.sub(r"\x1b\[[0-9;]*m", "", ln) for ln in text.splitlines()]
        return [ln for ln in lines if " ERROR " in f" {ln} "], end

    def tell(self) -> int:
        self._f.seek(0, 2)
        return self._f.tell()


def child_main(fd: int) -> None:
    """The worker process's entry (``python -c``): its end of the pipe is the socket ``fd``."""
    from multiprocessing.connection import Connection

    _rrd_worker_main(Connection(fd))


def _rrd_worker_main(conn):
    import os
    import signal

    # The parent owns the run: Ctrl-C and SIGTERM go to it, and it stops this process.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent()
    if os.getppid() == 1:  # the parent is already gone
        return
    log = _StderrLog()
    try:
        import rerun  # noqa: F401  (the slow import this process exists for)

        while True:
            data, path = conn.recv()
            pos = log.tell()
            try:
                rerun_log.write_rrd(data, Path(path))
                errors, _ = log.errors_since(pos)
                if errors:
                    raise OSError(errors[0].split(":", 1)[-1].strip())
                conn.send(("ok", ""))
            except Exception as exc:  # report, do not die: the parent decides
                conn.send(("error", f"{type(exc).__name__}: {exc}"))
    except (EOFError, BrokenPipeError, ConnectionError, OSError):
        pass  # the parent closed the pipe or is gone: nothing to report to
    # Every file this process wrote was flushed and closed before its "ok" (write_rrd flushes
    # and disconnects), so it ends without the interpreter's teardown: unloading the Rerun SDK
    # and pyarrow took 0.26-0.30 s, which the parent's close() waited for at the end of every
    # recorded run.
    os._exit(0)
