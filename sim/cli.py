"""The ``rsplan`` command: plan | run | view | verify.

Exit codes: 0 realizable / pass, 1 fail, 2 bad input, 3 not realizable.
Errors of rsplan's own types become one line on stderr; no traceback.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


from rsplan.errors import RsplanError

from . import run, verify, view
from .summary import load_task_arg, plan_summary

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_UNREALIZABLE = 0, 1, 2, 3


def cmd_plan(args) -> int:
    from rsplan.planner import plan
    from rsplan.report import plan_report, write_json_atomic

    task = load_task_arg(args.task)
    p = plan(task)
    report = plan_report(p)
    out = Path(args.json) if args.json else Path("logs") / f"{task.name}.plan.json"
    write_json_atomic(out, report)
    print(plan_summary(report))
    print(f"  report: {out}")
    return EXIT_OK if p.realizable else EXIT_UNREALIZABLE


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rsplan", description="Representation-space planning for "
                                 "free-floating space manipulators, verified in MuJoCo.")
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a task and write its JSON report")
    p.add_argument("task", nargs="?", help="task file (TOML); default: the embedded paper example")
    p.add_argument("--json", help="report path (default logs/<name>.plan.json)")
    p.set_defaults(func=cmd_plan)
    for command in (run, view, verify):  # subcommands that live in their own modules
        command.build(sub)
    return ap


def main(argv=None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except RsplanError as exc:
        print(f"rsplan: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # an output path that cannot be written, a full disk, ...
        print(f"rsplan: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("rsplan: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
