"""The ``rsplan`` command: plan | run | view | verify.

Exit codes: 0 realizable / pass, 1 fail, 2 bad input, 3 not realizable.
Errors of rsplan's own types become one line on stderr; no traceback.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


from rsplan.errors import RsplanError

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_UNREALIZABLE = 0, 1, 2, 3


def _load(task_path):
    from rsplan.examples import paper_task
    from rsplan.task import load_task

    return paper_task() if task_path is None else load_task(task_path)


def _fmt_ranges(rs) -> str:
    return ", ".join(f"[{lo:.4f}, {hi:.4f}]" for lo, hi in rs) or "none"


def plan_summary(report: dict) -> str:
    lines = [f"task {report['name']}: {'REALIZABLE' if report['realizable'] else 'NOT REALIZABLE'}"
             f" ({report['reason']}{': ' + report['detail'] if report.get('detail') else ''})"]
    vm = report["vm"]
    lines.append(f"  VM: b0 = {vm['b0_m']:.6f} m, links = " + ", ".join(f"{x:.6f}" for x in vm["links_m"]) + " m")
    for key in ("start", "goal"):
        p = report[key]["pose"]
        lines.append(f"  {key}: ({p[0]:.6f} m, {p[1]:.6f} m, {p[2]:.4f} deg), base attitude range "
                     f"{_fmt_ranges(report[key]['base_attitude_ranges_deg'])} deg")
    pr = report["practical_range_deg"]
    lines.append(f"  practical range: {'none' if pr is None else f'[{pr[0]:.4f}, {pr[1]:.4f}] deg'}")
    c = report["cells"]
    if "mrs" in c:
        lines.append(f"  cells: total {c['total']}, MRS {c['mrs']}, GRS {c['grs']}, PGRS {c['pgrs']}")
    if report.get("path"):
        segs = report["path"]["segments"]
        lines.append(f"  path: {len(report['path']['waypoints'])} waypoints, {len(segs)} segments, "
                     f"{sum(s['d_linear_m'] for s in segs):.4f} m")
    if report.get("predicted"):
        pb = report["predicted"]["base_attitude_deg"]
        lines.append(f"  predicted base attitude: [{pb['min']:.4f}, {pb['max']:.4f}] deg, "
                     f"min singular value {report['predicted']['min_singular_value']:.4f}")
    lines.append("  timings: " + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in report["timings_s"].items()))
    return "\n".join(lines)


def cmd_plan(args) -> int:
    from rsplan.planner import plan
    from rsplan.report import plan_report, write_json_atomic

    task = _load(args.task)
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
    import importlib

    for name in ("run", "view", "verify"):
        importlib.import_module(_COMMANDS[name]).build(sub)
    return ap


# Subcommands that live in their own modules: each module has build(subparsers).
_COMMANDS = {"run": "sim.run", "view": "sim.view", "verify": "sim.verify"}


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
