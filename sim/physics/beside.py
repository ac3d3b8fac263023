"""Work that a run does on a second thread while MuJoCo steps.

MuJoCo's rollout (sim.physics.execute) steps without holding Python's interpreter lock, so one core
is free while it runs. A :class:`Lane` hands that core, in order, work that the rollout does not
wait for at once: the control table's later pieces (sim.physics.control.control_table_in_parts,
waited for before the first chunk that needs their rows), the measuring of each chunk stepped, the
plan's reference at the kept times, a run's plan cross-checks (rsplan.planners.planar.plan_checks_later).
Between its chunks the rollout needs the lock back for a moment; while any lane is open the
interpreter switches threads every :data:`SWITCH_S` instead of every 5 ms, so that the rollout
never waits long for it.
"""
from __future__ import annotations

import sys
import threading
from collections import deque

SWITCH_S = 1e-4  # the interpreter's switch interval while a lane is open, s

# The switch interval is the process's: lowered by the first lane opened, restored by the last one
# closed (lanes of runs on several threads at once overlap).
_OPEN = {"lanes": 0, "switch": None}
_OPEN_LOCK = threading.Lock()


def _opened():
    with _OPEN_LOCK:
        if _OPEN["lanes"] == 0:
            _OPEN["switch"] = sys.getswitchinterval()
            sys.setswitchinterval(min(_OPEN["switch"], SWITCH_S))
        _OPEN["lanes"] += 1


def _closed():
    with _OPEN_LOCK:
        _OPEN["lanes"] -= 1
        if _OPEN["lanes"] == 0:
            sys.setswitchinterval(_OPEN["switch"])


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

    def wait(self):
        """Until the work is done, whatever it did (its error, if any, is left for :meth:`result`)."""
        self.done.wait()


class Lane:
    """A daemon thread that runs the functions given to :meth:`submit` one after another, in the
    order given. Used once, as a context manager: on leaving, the interpreter's own switch interval
    is back (once no other lane is open), and the thread ends when the work given to it is done.
    Work still queued then runs on; whoever gave it waits for it where its result matters (a run
    that stops waits for its plan's cross-checks, which write a task's shared stages), the rest
    ends with the process. A closed lane takes no more work."""

    def __init__(self):
        self._queue: deque[Ticket] = deque()
        self._wake = threading.Condition()
        self._thread = None
        self._state = "new"

    def __enter__(self) -> "Lane":
        if self._state != "new":
            raise RuntimeError("a Lane is opened once")
        self._state = "open"
        _opened()
        return self

    def __exit__(self, *exc):
        with self._wake:
            self._state = "closed"
            self._wake.notify()
        _closed()
        return False

    @property
    def thread(self) -> threading.Thread | None:
        """The lane's thread, once work was given to it."""
        return self._thread

    def submit(self, fn) -> Ticket:
        ticket = Ticket(fn)
        with self._wake:
            if self._state != "open":
                raise RuntimeError(f"work given to a lane that is {self._state}, not open")
            self._queue.append(ticket)
            self._wake.notify()
        if self._thread is None:
            self._thread = threading.Thread(target=self._work, name="rsplan-lane", daemon=True)
            self._thread.start()
        return ticket

    def _work(self):
        while True:
            with self._wake:
                while not self._queue and self._state == "open":
                    self._wake.wait()
                if not self._queue:  # closed, and nothing left to do
                    return
                ticket = self._queue.popleft()
            try:
                ticket.value = ticket.fn()
            except BaseException as exc:  # handed to whoever waits for it
                ticket.error = exc
            ticket.done.set()
