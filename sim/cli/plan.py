"""``rsplan plan [TASK.toml] [--json PATH] [--planner P]``: plan (rsplan.plan), print a summary and
write the plan report. Exit codes: 0 realizable, 3 not realizable, 2 bad input."""
from __future__ import annotations

import shlex
from pathlib import Path

from rsplan.core.errors import RsplanError
from rsplan.tasks.planar import PLANNERS
from rsplan.tasks.reader import shown_path

from sim.cli.codes import EXIT_OK, EXIT_UNREALIZABLE
from sim.recording.files import check_folder, run_name
from sim.summary import load_task_arg, planner_words


def build(subparsers):
    """Register ``plan`` on the ``rsplan`` command's subparsers."""
    p = subparsers.add_parser("plan", help="plan a task and write its JSON report")
    p.add_argument("task", nargs="?", help="task file (TOML); default: the embedded paper example")
    p.add_argument("--json", help="report path (default logs/<name>.plan.json)")
    p.add_argument("--planner", choices=PLANNERS,
                   help="override the task's planner: attitude-aware (default), the plain paper planner, or hold "
                        "(the base held along a joint path)")
    p.set_defaults(func=cmd_plan, imports=("mujoco", "rsplan.pipeline",))


def check_report_path(path: Path, what: str) -> None:
    """Before any work: the report's folder takes a file there, and its name is not a folder."""
    try:
        folder = path.is_dir()
    except OSError as exc:  # a name too long to look at
        raise RsplanError(f"{what}: {shown_path(path)}: {exc.strerror or exc}") from None
    if folder:
        raise RsplanError(f"{what}: {path} is a folder; name a file")
    check_folder(path.parent if str(path.parent) else Path("."), path.name, what)


def cmd_plan(args) -> int:
    from rsplan.core.jsonio import write_json_atomic
    from rsplan.pipeline import plan, with_planner

    from sim.pipelines import sim_pipeline

    if args.json is not None and not args.json.strip():
        raise RsplanError("--json: an empty path; name a file, or leave --json out for logs/<name>.plan.json")
    task = load_task_arg(args.task)
    out = Path(args.json) if args.json else Path("logs") / f"{run_name(task, args.planner)}.plan.json"
    task = with_planner(task, args.planner)
    pipe = sim_pipeline(task)
    check_report_path(out, "--json" if args.json else "logs/")
    args.status(f"planning: {task.name}, {pipe.status}{planner_words(task.planner)} planner")
    p = plan(task, progress=args.status)
    report = p.report()
    write_json_atomic(out, report)
    args.status.close()
    print(pipe.plan_summary(report))
    print(f"  verdict: {'REALIZABLE' if p.realizable else 'UNREALIZABLE'}")
    print(f"  report: {out}")
    if p.realizable:
        print("  next: rsplan run" + ("" if args.task is None else f" {shlex.quote(args.task)}")
              + (f" --planner {args.planner}" if args.planner else "") + "  (simulates it; writes the recordings)")
    return EXIT_OK if p.realizable else EXIT_UNREALIZABLE
