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


def hold_during_imports() -> None:
    """From now on, every import that runs a module's code on the main thread runs it with
    SIGINT and SIGTERM held back (:func:`deferred_interrupts`), as :func:`heavy_import` does for
    one module. A command imports most of its modules mid-run, where they are first needed (the
    planners, SciPy, mujoco.rollout), and an interrupt inside one of them leaves a C extension that
    cannot be imported again ("ImportError: initialization failed"), becomes a RuntimeError (one
    raised while a class is made), or, raised out of the ``exec`` a dataclass runs, makes CPython
    end the process by SIGINT after its clean exit. An import of a module already there costs a
    dictionary look-up more. For the ``rsplan`` command (sim.__main__); idempotent."""
    import builtins

    plain = builtins.__import__
    if getattr(plain, "rsplan_held", False):
        return
    main = threading.main_thread()

    def held(name, globals=None, locals=None, fromlist=(), level=0):
        if threading.current_thread() is not main:
            return plain(name, globals, locals, fromlist, level)
        mod = sys.modules.get(name) if level == 0 else None
        if mod is not None and all(x == "*" or hasattr(mod, x) for x in fromlist or ()):
            return plain(name, globals, locals, fromlist, level)
        with deferred_interrupts():
            return plain(name, globals, locals, fromlist, level)

    held.rsplan_held = True
    builtins.__import__ = held
