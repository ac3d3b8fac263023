"""Ctrl-C and SIGTERM held back while a heavy module is imported.

A C extension interrupted while it initialises cannot be imported again in that process
("initialization failed"), and the interrupt then surfaces as that error instead of as itself.
The imports a plan makes only when it needs them (numba for the compiled kernels, SciPy's
rotations and optimiser) go through :func:`heavy_import`: a signal that comes during one waits
until it is done, then is delivered to the handler that was in place (the ``rsplan`` command's:
one line and its own clean-up).
"""
from __future__ import annotations

import contextlib
import importlib
import signal
import sys
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def deferred_interrupts():
    """SIGINT and SIGTERM wait until the block is done, then are raised again for the handlers
    in place before it (off the main thread, where Python runs no signal handler: nothing)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got: list[int] = []
    old = {s: signal.signal(s, lambda signum, frame: got.append(signum)) for s in SIGNALS}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler if handler is not None else signal.SIG_DFL)
    if got:
        signal.raise_signal(got[0])


def heavy_import(name: str):
    """``importlib.import_module(name)`` with interrupts deferred (:func:`deferred_interrupts`);
    a module already imported is returned at once."""
    if name in sys.modules:
        return sys.modules[name]
    with deferred_interrupts():
        return importlib.import_module(name)
