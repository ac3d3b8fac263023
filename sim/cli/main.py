"""The ``rsplan`` command: plan | run | view | verify | sweep, each a thin layer over rsplan.plan,
sim.run and sim.sweep (the subcommands' modules beside this one).

Exit codes: 0 realizable / pass, 1 fail, 2 bad input, 3 not realizable.
Errors of rsplan's own types become one line on stderr; no traceback.
"""
from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading

from rsplan.core.errors import RsplanError
from rsplan.core.interrupts import deferred_interrupts

from sim.cli import plan, run, sweep, verify, view
from sim.cli.codes import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_TERMINATED
from sim.cli.console import Quiet, Status, announce


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rsplan")
    except PackageNotFoundError:
        return "(not installed)"


class _VersionAction(argparse.Action):
    """``--version``: the installed distribution's version, looked up only when asked for
    (importlib.metadata and the lookup cost every other command 30 ms)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0,
                         help=help or "show program's version number and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        import sys

        sys.stdout.write(f"rsplan {_version()}\n")
        parser.exit()


class OneLineParser(argparse.ArgumentParser):
    """argparse with its errors on one line (the command, the message, where the options are),
    exit 2, without the usage block: as every other bad input."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"rsplan: error: {self.prog}: {_cut(' '.join(message.split()))} "
                                  f"(see {self.prog} -h)\n")


def build_parser() -> argparse.ArgumentParser:
    ap = OneLineParser(
        prog="rsplan", description="Representation-space planning for free-floating space manipulators, verified "
        "in MuJoCo.", formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="exit codes: 0 realizable / pass, 1 fail, 2 bad input, 3 not realizable\n"
               "tasks: the suite is tasks/ in the source tree (rsplan verify runs it; pytest tasks/ too)")
    ap.add_argument("--version", action=_VersionAction)
    sub = ap.add_subparsers(dest="command", required=True)
    for command in (plan, run, view, verify, sweep):  # each subcommand lives in its own module
        command.build(sub)
    return ap


class Terminated(BaseException):
    """SIGTERM, raised where the process is so that every cleanup on the way out runs."""


def _on_sigterm(signum, frame):
    raise Terminated()


MAX_LINE = 600  # characters of an error line; a longer one (a 100 kB name echoed) is cut, and says so


def _cut(text: str) -> str:
    """``text`` whole up to MAX_LINE characters, else its start and how much was left out."""
    return text if len(text) <= MAX_LINE else f"{text[:MAX_LINE]} ... ({len(text) - MAX_LINE} more characters)"


def _one_line(exc: BaseException) -> str:
    return _cut(" ".join(str(exc).split()) or type(exc).__name__)


def _import(modules) -> None:
    """The command's heavy modules (numpy, scipy, MuJoCo behind them), imported in one piece."""
    with deferred_interrupts():
        for name in modules:
            importlib.import_module(name)


def main(argv=None, *, status: bool = False) -> int:
    """Run one command. Every error is one line on stderr and exit 2 (unrealizable is 3), with no
    traceback: rsplan's own errors as they are, anything else as an internal error (set
    RSPLAN_TRACEBACK=1 to see where it came from). MuJoCo's warnings are captured where MuJoCo
    runs (rsplan.core.mjwarnings.captured_warnings), so MuJoCo neither prints them nor writes
    MUJOCO_LOG.TXT into the working folder.

    ``status``: print what each stage is doing on stderr (sim.cli.console.Status), as the ``rsplan``
    command does (sim.__main__, which prints the first line before this module's imports).
    Called from Python without it, a command prints only its results and errors."""
    ap = build_parser()
    args = ap.parse_args(argv)
    args.status = Status() if status else Quiet()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)
        # Ctrl-C (and kill -INT) stop a command cleanly even where SIGINT came in ignored: a job
        # started with & from a script inherits SIG_IGN, and `rsplan view --web` then never ended.
        signal.signal(signal.SIGINT, signal.default_int_handler)
    return _run_guarded(args)


def _run(args) -> int:
    try:
        _import(getattr(args, "imports", ()))
        return args.func(args)
    finally:
        args.status.close()  # a terminal line left open ends before an error's line


def _run_guarded(args) -> int:
    """The command with every error turned into one line (see :func:`main`)."""
    try:
        return _run(args)
    except RsplanError as exc:
        print(f"rsplan: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # an output path that cannot be written, a full disk, ...
        print(f"rsplan: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("rsplan: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated:
        print("rsplan: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except (Exception, RecursionError) as exc:  # a bug, or an input nothing above foresaw
        if os.environ.get("RSPLAN_TRACEBACK"):
            raise
        print(f"rsplan: internal error: {type(exc).__name__}: {_one_line(exc)} "
              "(set RSPLAN_TRACEBACK=1 for the traceback; please report it)", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    announce()
    sys.exit(main(status=True))
