"""The ``rsplan`` command: plan | run | view | verify.

Exit codes: 0 realizable / pass, 1 fail, 2 bad input, 3 not realizable.
Errors of rsplan's own types become one line on stderr; no traceback.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import signal
import sys
import threading
from pathlib import Path

from rsplan.core.errors import RsplanError
from rsplan.tasks.planar import PLANNERS

from sim import runner as run
from sim.campaign import sweep
from sim.campaign import verify
from sim.cli import view
from sim.cli.console import Quiet, Status, announce
from sim.recording.files import check_folder
from sim.cli.summary import load_task_arg, plan_summary, planner_words

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_UNREALIZABLE = 0, 1, 2, 3


def check_report_path(path: Path, what: str) -> None:
    """Before any work: the report's folder takes a file there, and its name is not a folder."""
    if path.is_dir():
        raise RsplanError(f"{what}: {path} is a folder; name a file")
    check_folder(path.parent if str(path.parent) else Path("."), path.name, what)


def cmd_plan(args) -> int:
    from rsplan.core.jsonio import write_json_atomic

    from sim.spatial_runner import is_spatial_task

    if args.json is not None and not args.json.strip():
        raise RsplanError("--json: an empty path; name a file, or leave --json out for logs/<name>.plan.json")
    task = load_task_arg(args.task)
    out = Path(args.json) if args.json else Path("logs") / f"{run.run_name(task, args.planner)}.plan.json"
    if is_spatial_task(task):  # rsplan.planners.spatial, sim.spatial_runner
        from rsplan.planners.spatial import plan_spatial as plan

        from sim.spatial_runner import plan_report, spatial_planner
        from sim.spatial_runner import summary as summary_of

        task, kind = spatial_planner(task, args.planner), "spatial, "
    else:
        import dataclasses

        from rsplan.planners.planar import plan
        from rsplan.reports.planar import plan_report

        summary_of, kind = plan_summary, ""
        task = dataclasses.replace(task, planner=args.planner) if args.planner else task
    check_report_path(out, "--json" if args.json else "logs/")
    args.status(f"planning: {task.name}, {kind}{planner_words(task.planner)} planner")
    p = plan(task, progress=args.status)
    report = plan_report(p)
    write_json_atomic(out, report)
    args.status.close()
    print(summary_of(report))
    print(f"  verdict: {'REALIZABLE' if p.realizable else 'NOT REALIZABLE'}")
    print(f"  report: {out}")
    if p.realizable:
        import shlex

        print("  next: rsplan run" + ("" if args.task is None else f" {shlex.quote(args.task)}")
              + (f" --planner {args.planner}" if args.planner else "") + "  (simulates it; writes the recordings)")
    return EXIT_OK if p.realizable else EXIT_UNREALIZABLE


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rsplan")
    except PackageNotFoundError:
        return "(not installed)"


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="rsplan", description="Representation-space planning for free-floating space manipulators, verified "
        "in MuJoCo.", formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="exit codes: 0 realizable / pass, 1 fail, 2 bad input, 3 not realizable\n"
               "tasks: the suite is tasks/ in the source tree (rsplan verify runs it; pytest tasks/ too)")
    ap.add_argument("--version", action="version", version=f"rsplan {_version()}")
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a task and write its JSON report")
    p.add_argument("task", nargs="?", help="task file (TOML); default: the embedded paper example")
    p.add_argument("--json", help="report path (default logs/<name>.plan.json)")
    p.add_argument("--planner", choices=PLANNERS,
                   help="override the task's planner: attitude-aware (default), the plain paper planner, or hold "
                        "(the base held along a joint path)")
    p.set_defaults(func=cmd_plan, imports=("rsplan.planners.planar", "rsplan.reports.planar"))
    for command in (run, view, verify, sweep):  # subcommands that live in their own modules
        command.build(sub)
    return ap


class Terminated(BaseException):
    """SIGTERM, raised where the process is so that every cleanup on the way out runs."""


def _on_sigterm(signum, frame):
    raise Terminated()


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


@contextlib.contextmanager
def deferred_interrupts():
    """SIGINT and SIGTERM wait until the block is done, then act (as KeyboardInterrupt and
    Terminated). For imports: a C extension interrupted while it initializes cannot be imported
    again in that process ("initialization failed")."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got: list[int] = []
    old = {s: signal.signal(s, lambda signum, frame: got.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
    if got:
        raise KeyboardInterrupt() if got[0] == signal.SIGINT else Terminated()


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
        return 130
    except Terminated:
        print("rsplan: terminated", file=sys.stderr)
        return 143
    except (Exception, RecursionError) as exc:  # a bug, or an input nothing above foresaw
        if os.environ.get("RSPLAN_TRACEBACK"):
            raise
        print(f"rsplan: internal error: {type(exc).__name__}: {_one_line(exc)} "
              "(set RSPLAN_TRACEBACK=1 for the traceback; please report it)", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    announce()
    sys.exit(main(status=True))
