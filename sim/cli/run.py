"""``rsplan run [TASK.toml] [--out DIR] [--no-record] [--planner P]``: plan, simulate, verify,
report (sim.api.run), and print what happened.

On the console each stage says what it is doing on stderr (sim.cli.console), and the run ends
with the verdict, the files and the command that opens the Rerun recording. Exit codes: 0 pass,
1 fail, 2 bad input (one line on stderr), 3 not realizable.
"""
from __future__ import annotations

from pathlib import Path

from rsplan.core.interrupts import heavy_import
from rsplan.tasks.planar import PLANNERS

from sim.cli.codes import exit_code
from sim.summary import load_task_arg, planner_words


def build(subparsers):
    """Register ``run`` on the ``rsplan`` command's subparsers."""
    p = subparsers.add_parser("run", help="plan, simulate in MuJoCo, verify and write the run's report")
    p.add_argument("task", nargs="?", help="task file (TOML); default: the embedded paper example")
    p.add_argument("--out", default="logs", help="output folder (default logs/)")
    p.add_argument("--no-record", action="store_true", help="do not write the MCAP and Rerun recordings")
    p.add_argument("--planner", choices=PLANNERS,
                   help="override the task's planner: attitude-aware (default), the plain paper planner, or hold "
                        "(the base held along a joint path)")
    p.set_defaults(func=cmd_run, imports=("mujoco", "rsplan.pipeline", "sim.api", "sim.physics.execute", "sim.physics.measure"))


def cmd_run(args) -> int:
    from rsplan.pipeline import with_planner
    from sim.api import run
    from sim.pipelines import sim_pipeline
    from sim.recording.files import run_name

    task = load_task_arg(args.task)
    if not args.no_record:
        heavy_import("sim.recording.record")  # the recordings' writers (MCAP, Rerun), only when they are written
    planner = args.planner
    with_planner(task, planner)  # a planner the task's pipeline does not have: one line, before any work
    pipe = sim_pipeline(task)
    status = args.status

    def on_plan(report):
        status.close()
        print(pipe.on_plan(report), flush=True)

    status(f"planning: {task.name}, {pipe.status}{planner_words(planner or task.planner)} planner")
    try:
        r = run(task, out=args.out, planner=planner, record=not args.no_record, progress=status,
                on_plan=on_plan if pipe.on_plan is not None else None)
    finally:
        status.close()
    print(pipe.run_summary(r.report(), Path(args.out) / (run_name(task, planner) + ".json")))
    return exit_code(r.verdict)
