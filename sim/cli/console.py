"""The console's status lines: what a command is doing, on stderr, from its first moment.

Standard library only, on purpose: :func:`announce` prints a command's first line before the
heavy imports (numpy and MuJoCo; numba, SciPy's optimiser and toppra where a plan needs them), and the ``rsplan`` entry point
(sim.__main__) calls it before it imports anything else of rsplan or sim.

Status lines go to stderr and start with two spaces; results (summaries, the verdict, the files,
the command to view them) go to stdout. A bad input ends with one line that does not start with
a space (``rsplan: error: ...``): the status lines before it are not messages (tests/hostile.py
counts the lines that are). On a terminal a stage's updates rewrite one line; elsewhere (a pipe,
a CI log) each stage is one line, and its updates at most one a second and one per quarter.
"""
from __future__ import annotations

import sys
import time

COMMANDS = ("plan", "run", "verify", "view", "sweep")
LOADING = {"plan": "numpy, MuJoCo", "run": "numpy, MuJoCo, the Rerun writer", "verify": "numpy, MuJoCo",
           "sweep": "numpy, MuJoCo, the Rerun writer"}  # numba, SciPy's optimiser and rotations load where a plan needs them
UPDATE_EVERY_S = 1.0  # off a terminal: the least time between two updates of one stage


def _command(argv) -> tuple[str | None, list[str]]:
    """(the command, its positional arguments) as argparse will read them; None for --help,
    --version or no known command (argparse answers those at once, with no first line)."""
    if any(a in ("-h", "--help", "--version") for a in argv):
        return None, []
    words = [a for a in argv if not a.startswith("-")]
    if not words or words[0] not in COMMANDS:
        return None, []
    # Drop option values: every option of plan/run/verify/view/sweep that takes a value is a --word.
    pos, skip = [], False
    for a in argv[argv.index(words[0]) + 1:]:
        if skip:
            skip = False
        elif a.startswith("--") and "=" not in a and a not in ("--no-record", "--allow-no-expect", "--web", "--resume"):
            skip = True
        elif not a.startswith("-"):
            pos.append(a)
    return words[0], pos


def first_line(argv) -> str | None:
    """What the command named by ``argv`` is about to do, in one status line (None: no command)."""
    command, pos = _command(list(argv))
    if command is None:
        return None
    if command == "view":
        return f"  rsplan view: opening {pos[0] if pos else 'the recording'}"
    if command == "verify":
        folder = pos[0] if pos else "tasks"
        what = f"the suite in {folder}{'' if folder.endswith('/') else '/'}"
    else:
        what = pos[0] if pos else "the embedded paper example"
    loading = LOADING[command]
    if command == "run" and "--no-record" in argv:
        loading = loading.replace(", the Rerun writer", "")
    return f"  rsplan {command}: {what}; loading {loading} ..."


def announce(argv=None, stream=None) -> None:
    """Print :func:`first_line` of ``argv`` (default ``sys.argv[1:]``) to ``stream`` (stderr)."""
    line = first_line(sys.argv[1:] if argv is None else argv)
    if line is not None:
        stream = stream or sys.stderr
        stream.write(line + "\n")
        stream.flush()


class Status:
    """Stage lines on stderr: ``status("planning: spaces")`` starts a stage, and
    ``status("simulating: 25.0% ...", 0.25)`` updates the current one (a stage is the text before
    the first colon). Usable as ``rsplan.planners.planar.plan(progress=...)``.
    """

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.stage = None
        self.last_t = 0.0
        self.last_quarter = -1
        self.open = False  # a terminal line that the next write replaces

    def __call__(self, description: str, fraction: float | None = None) -> None:
        stage = description.split(":", 1)[0]
        now = time.perf_counter()
        new = stage != self.stage or fraction is None
        if new:
            self.stage, self.last_quarter = stage, -1
        quarter = -1 if fraction is None else int(fraction * 4 + 1e-9)
        if self.tty:
            if not new and fraction is not None and fraction < 1.0 and now - self.last_t < 0.1:
                return
            self.stream.write(("\r\x1b[K" if self.open else "") + "  " + description)
            self.open = True
        else:
            if not (new or quarter > self.last_quarter or now - self.last_t >= UPDATE_EVERY_S):
                return
            self.stream.write("  " + description + "\n")
        self.last_t, self.last_quarter = now, max(quarter, self.last_quarter)
        self.stream.flush()

    def close(self) -> None:
        """End the terminal line left open (before results, or when a command stops early)."""
        if self.open:
            self.stream.write("\n")
            self.stream.flush()
            self.open = False
        self.stage = None


class Quiet:
    """A :class:`Status` that prints nothing (sim.cli.main.main called from Python, not the console)."""

    def __call__(self, description: str, fraction: float | None = None) -> None:
        pass

    def close(self) -> None:
        pass
