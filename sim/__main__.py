"""``python -m sim`` and the ``rsplan`` command: the CLI, interruptible from the first moment.

The imports behind the CLI (numpy, scipy) take a noticeable fraction of a second; a Ctrl-C or a
SIGTERM while they run would otherwise end the process with a traceback from whatever module was
being imported. Until :func:`sim.cli.main.main` takes over (and turns both into one line and its own
clean-up), they end the process at once with one line: nothing has been written yet.

The command's first line (sim.cli.console.announce: what it is about to do) is printed before those
imports, so that it comes within a fraction of a second of the start.
"""
import os
import signal
import sys


def _quit(signum, frame):  # pragma: no cover - timing-dependent
    os.write(2, b"rsplan: interrupted\n" if signum == signal.SIGINT else b"rsplan: terminated\n")
    os._exit(130 if signum == signal.SIGINT else 143)  # sim.cli.codes' EXIT_INTERRUPTED, EXIT_TERMINATED


def main():
    # _quit stays until sim.cli.main.main installs the command's own handlers, just before the
    # command runs (restoring the old ones here left argparse's set-up unguarded).
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, _quit)
    # No command renders with MuJoCo (the viewers are Rerun's and Foxglove's): without an OpenGL
    # backend `import mujoco` does not load GLFW, 50 ms of a paper run. A MUJOCO_GL the user set stays.
    os.environ.setdefault("MUJOCO_GL", "disable")
    from sim.cli.console import announce

    announce()
    from rsplan.core.interrupts import hold_during_imports
    from sim.cli.main import main as cli_main

    hold_during_imports()  # the command's own imports, mid-run, are not cut by an interrupt
    code = cli_main(status=True)
    if len(sys.argv) > 1 and sys.argv[1] in ENDS_AT_ONCE:
        _end(code)
    sys.exit(code)


# Commands that end without the interpreter's teardown once they are done: every file they
# write is closed and renamed into place by then, their lock is a descriptor the kernel releases,
# their Rerun writer has ended, and no atexit handler of theirs is left (a sweep's Ray is, so
# sweeps end as usual). The teardown (unloading MuJoCo, numpy, SciPy and the plan's arrays) took
# 76 ms of a paper run, against 35 ms for those three modules alone.
ENDS_AT_ONCE = ("run", "plan")


def _end(code) -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a reader that went away, a closed stream: nothing to flush to
            pass
    os._exit(code if isinstance(code, int) else (0 if code is None else 1))


if __name__ == "__main__":
    main()
