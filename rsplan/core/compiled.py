"""What the compiled kernels share (rsplan.planar.edge_kernel, rsplan.spatial.kernel,
rsplan.spatial.reach_kernel): numba's decorator, whether the kernels run, and the joint-limit
push of one state (rsplan.core.joint_limits.limit_push, operation for operation).

numba is a dependency; without it every caller runs its numpy code. RSPLAN_KERNEL=0 runs the
numpy code too (to time it, or to check the kernels against it).

The kernels are compiled lazily: ``@jit`` makes a :class:`Kernel`, and numba is imported, and
every kernel handed to numba (compiled from its cache on its first call), only when a kernel is
first called. A plan that calls none (the paper task: its shortest path is integrated by the
numpy joint rates) never imports numba: 0.2 s to import and 0.3 s to load the cached kernels, a
third of such a run. A first compile says so on the status line, through :func:`compile_notes`.
"""
from __future__ import annotations

import contextlib
import importlib.util
import os

import numpy as np

_NUMBA = importlib.util.find_spec("numba") is not None
_KERNELS: list["Kernel"] = []
_NOTES: list[tuple[str, object]] = []  # (pipeline, say) of the plans running (compile_notes)
_NOTED: set[str] = set()


class Kernel:
    """A function numba compiles (``cache=True``, ``error_model="numpy"``) on its first call.

    Calling it calls numba's dispatcher (the plain function without numba). ``py_func`` is the
    function itself. The first call of any kernel hands every kernel to numba at once and puts
    the dispatchers in place of the Kernel objects in the kernels' modules, so that a kernel
    calling another compiles against the other's dispatcher."""

    def __init__(self, f):
        self.py_func, self.__name__, self.__doc__ = f, f.__name__, f.__doc__
        self.__module__ = f.__module__
        self._dispatcher = None
        self._called = False

    @property
    def dispatcher(self):
        if self._dispatcher is None:
            _materialize()
        return self._dispatcher

    def __call__(self, *args):
        if not self._called:
            self._called = True
            _note_first_compile(self)
        return self.dispatcher(*args)


def jit(f) -> Kernel:
    """The kernels' decorator (see :class:`Kernel`)."""
    k = Kernel(f)
    _KERNELS.append(k)
    return k


def _materialize() -> None:
    if _NUMBA:
        from rsplan.core.interrupts import heavy_import

        njit = heavy_import("numba").njit
        dec = njit(cache=True, error_model="numpy")
    else:  # pragma: no cover - exercised only where numba is missing
        dec = lambda f: f  # noqa: E731
    for k in _KERNELS:
        if k._dispatcher is None:
            k._dispatcher = dec(k.py_func)
    for k in _KERNELS:
        g = k.py_func.__globals__
        for name, v in list(g.items()):
            if isinstance(v, Kernel) and v._dispatcher is not None:
                g[name] = v._dispatcher


def loaded() -> bool:
    """numba's dispatchers exist in this process (some kernel was called)."""
    return any(k._dispatcher is not None for k in _KERNELS)


def uncached(*kernels) -> list[str]:
    """The names of the compiled ``kernels`` (Kernel objects or numba dispatchers) that numba's
    cache holds nothing for (the source changed, or this is the first run): numba compiles those
    on their first call, for seconds. Read from numba's own cache index (a private interface, so
    any surprise there reads as "cached"); [] without numba."""
    if not available():
        return []
    out = []
    for f in kernels:
        d = f.dispatcher if isinstance(f, Kernel) else f
        try:
            if not d._cache._cache_file._load_index():
                out.append(f"{d.py_func.__module__}.{d.py_func.__name__}")
        except Exception:  # numba's internals moved: assume cached
            continue
    return out


FIRST_COMPILE_S = {"planar": 12, "spatial": 32}  # numba's first compile of each pipeline's kernels, CPU s,
# measured on the 2-core machine (NUMBA_CACHE_DIR empty: the paper task, then tasks/spatial/spatial_6dof_reach.toml)


def compile_note(pipeline: str, *kernels) -> str:
    """The status line for a first compile of ``kernels`` (those a plan calls), or "" when numba
    has them cached."""
    if not uncached(*kernels):
        return ""
    return (f"planning: compiling the {pipeline} kernels with numba (the first run after an install or a change; "
            f"about {FIRST_COMPILE_S[pipeline]} s, cached after)")


@contextlib.contextmanager
def compile_notes(pipeline: str, say):
    """While the block runs (a plan of ``pipeline``), the first call of a kernel that numba's
    cache lacks says so through ``say`` (:func:`compile_note`), once a process."""
    _NOTES.append((pipeline, say))
    try:
        yield
    finally:
        _NOTES.pop()


def _note_first_compile(kernel: Kernel) -> None:
    if not _NOTES or not available():
        return
    pipeline, say = _NOTES[-1]
    if pipeline in _NOTED:
        return
    note = compile_note(pipeline, kernel)
    if note:
        _NOTED.add(pipeline)
        say(note)


def available() -> bool:
    """numba is installed and RSPLAN_KERNEL is not "0"."""
    return _NUMBA and os.environ.get("RSPLAN_KERNEL", "1") != "0"


@jit
def limit_push_one(theta, ranges, zone):
    """(g (n,), w): rsplan.core.joint_limits.limit_push at one state, ``zone`` its LIMIT_ZONE."""
    n = len(theta)
    g = np.zeros(n)
    w = 0.0
    for k in range(n):
        lo, hi = ranges[k, 0], ranges[k, 1]
        if np.isfinite(lo) and np.isfinite(hi):
            d = (theta[k] - (lo + hi) / 2) / ((hi - lo) / 2)
            a = min(max((abs(d) - zone) / (1.0 - zone), 0.0), 1.0)
            g[k] = -np.sign(d) * a * a
            w = max(w, a)
    return g, w
