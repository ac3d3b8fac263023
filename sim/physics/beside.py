"""Work that a run does on a second thread while MuJoCo steps.

MuJoCo's rollout (sim.physics.execute) steps without holding Python's interpreter lock, so one core
is free while it runs. A :class:`Lane` hands that core, in order, what the next rollout chunk does
not wait for: the control table's later pieces (sim.physics.control.control_table_in_parts), the
measuring of each chunk stepped, and a run's plan cross-checks (rsplan.planners.planar.plan_checks_later).
Between its chunks the rollout needs the lock back for a moment; while a lane is open the
interpreter switches threads every :data:`SWITCH_S` instead of every 5 ms, so that the rollout
never waits long for it.
"""
from __future__ import annotations

import sys
import threading
from collections import deque

SWITCH_S = 1e-4  # the interpreter's switch interval while a lane is open, s


class Ticket:
    """One piece of work given to a :class:`Lane`: :meth:`result` waits for it."""

    def __init__(self, fn):
        self.fn, self.value, self.error, self.done = fn, None, None, threading.Event()

    def result(self):
        """The work's value, once done; what it raised, raised here."""
        self.done.wait()
        if self.error is not None:
            raise self.error
        return self.value


class Lane:
    """A daemon thread that runs the functions given to :meth:`submit` one after another, in the
    order given. Used as a context manager: on leaving, the interpreter's own switch interval is
    back, and the thread ends once the work given to it is done (work still queued then runs on,
    or ends with the process: it holds nothing that must be released), so that a process running
    many runs (rsplan verify) keeps no thread of theirs."""

    def __init__(self):
        self._queue: deque[Ticket] = deque()
        self._wake = threading.Condition()
        self._thread = None
        self._switch = None
        self._closing = False

    def __enter__(self) -> "Lane":
        self._switch = sys.getswitchinterval()
        sys.setswitchinterval(min(self._switch, SWITCH_S))
        return self

    def __exit__(self, *exc):
        sys.setswitchinterval(self._switch)
        with self._wake:
            self._closing = True
            self._wake.notify()
        return False

    @property
    def thread(self) -> threading.Thread | None:
        """The lane's thread, once work was given to it."""
        return self._thread

    def submit(self, fn) -> Ticket:
        ticket = Ticket(fn)
        with self._wake:
            self._queue.append(ticket)
            self._wake.notify()
        if self._thread is None:
            self._thread = threading.Thread(target=self._work, name="rsplan-lane", daemon=True)
            self._thread.start()
        return ticket

    def _work(self):
        while True:
            with self._wake:
                while not self._queue and not self._closing:
                    self._wake.wait()
                if not self._queue:  # closed, and nothing left to do
                    return
                ticket = self._queue.popleft()
            try:
                ticket.value = ticket.fn()
            except BaseException as exc:  # handed to whoever waits for it
                ticket.error = exc
            ticket.done.set()
