"""Work that a run does on a thread beside its simulation.

MuJoCo's rollout (sim.physics.execute) steps without holding Python's interpreter lock, so one core
is free while it runs: a run hands that core what nothing before the simulation needs (the plan's
cross-checks, rsplan.planners.planar.plan_checks_later). Between its chunks the rollout needs the
lock back for a moment; while the thread runs, the interpreter is asked to switch every
:data:`SWITCH_S` instead of every 5 ms, so that the rollout never waits long for it.
"""
from __future__ import annotations

import sys
import threading

SWITCH_S = 1e-4  # the interpreter's switch interval while work runs beside the simulation, s


class Beside:
    """``fn()`` on a daemon thread, started at once; :meth:`result` waits for it and returns its
    value or raises what it raised. The thread holds no resource: a run that stops before
    :meth:`result` leaves it to end with the process."""

    def __init__(self, fn):
        self._fn, self._value, self._error = fn, None, None
        self._switch = sys.getswitchinterval()
        sys.setswitchinterval(min(self._switch, SWITCH_S))
        self._thread = threading.Thread(target=self._work, name="rsplan-beside", daemon=True)
        self._thread.start()

    def _work(self):
        try:
            self._value = self._fn()
        except BaseException as exc:  # handed to the caller in result()
            self._error = exc

    def result(self):
        self._thread.join()
        self.close()
        if self._error is not None:
            raise self._error
        return self._value

    def close(self):
        """The interpreter's own switch interval back (the thread, if still running, runs on)."""
        sys.setswitchinterval(self._switch)
