"""sim: executes rsplan plans in MuJoCo and measures them: the physics, the recordings, the
campaigns and the ``rsplan`` command.

The Python entry points (sim.api): ``sim.run(task_or_plan, *, out=None, record=True) -> Run`` and
``sim.sweep(task, *, samples=None, seed=None, workers=None, backend="local") -> Sweep``. They load
on first use, so that the command's first status line comes before the heavy imports.
"""

__all__ = ["Run", "Sweep", "run", "sweep"]


def __dir__():
    return sorted(set(globals()) | set(__all__))


def __getattr__(name):
    if name in __all__:
        from sim import api

        return getattr(api, name)
    raise AttributeError(f"module 'sim' has no attribute {name!r}")
