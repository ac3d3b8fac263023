"""Work on a thread beside the caller's: started at once, waited for when its result is needed.

For work that releases the GIL while it runs (numpy's large array operations, mujoco.rollout),
so that on two cores it overlaps the caller's own: a sweep's next rollout beside the measuring of
the last. (Not the planar planner's cross-checks beside its search: their Python loops hold the
GIL against the integrator's, and the plan took longer.)
"""
from __future__ import annotations

import threading
import time


class Beside:
    """``fn(*args)`` on a daemon thread (so that an interrupted command ends without waiting for
    it). ``result()`` waits and returns its value, or raises its exception; ``seconds`` is the
    wall time it took."""

    def __init__(self, fn, *args, name: str = "rsplan-beside"):
        self._out, self._exc, self.seconds = None, None, 0.0
        self._thread = threading.Thread(target=self._run, args=(fn, args), name=name, daemon=True)
        self._thread.start()

    def _run(self, fn, args):
        t0 = time.perf_counter()
        try:
            self._out = fn(*args)
        except BaseException as exc:  # handed to the caller's thread by result()
            self._exc = exc
        self.seconds = time.perf_counter() - t0

    def result(self):
        self._thread.join()
        if self._exc is not None:
            raise self._exc
        return self._out

    def wait(self) -> None:
        """Until the work is done, whatever its outcome (a caller that stops early: C code such as
        mujoco.rollout must not be left running on the caller's data while the process ends)."""
        self._thread.join()
