"""The Rerun writer process runs in a process group of its own, and starting it never leaves the
run ignoring SIGINT: a Ctrl-C at the terminal reaches the run alone (which stops the writer), and
one that arrives while the writer starts is the run's, not lost."""
from __future__ import annotations

import os
import signal
import subprocess

from sim.recording.rrd_worker import RrdWorker


def test_the_writer_has_a_process_group_of_its_own():
    worker = RrdWorker()
    try:
        assert os.getpgid(worker._proc.pid) != os.getpgid(0)
    finally:
        worker.stop()
    assert worker._proc.poll() is not None  # stopped: it does not outlive the run


def test_a_ctrl_c_while_the_writer_starts_reaches_the_run(monkeypatch):
    got, seen = [], []
    popen = subprocess.Popen.__init__

    def popen_with_a_ctrl_c(self, *args, **kwargs):
        seen.append(signal.getsignal(signal.SIGINT))
        os.kill(os.getpid(), signal.SIGINT)
        popen(self, *args, **kwargs)

    monkeypatch.setattr(subprocess.Popen, "__init__", popen_with_a_ctrl_c)
    old = signal.signal(signal.SIGINT, lambda signum, frame: got.append(signum))
    try:
        worker = RrdWorker()
        worker.stop()
    finally:
        signal.signal(signal.SIGINT, old)
    assert seen and seen[0] is not signal.SIG_IGN
    assert got == [signal.SIGINT]
