"""``rsplan sweep [TASK] [--samples N] [--seed S] [--workers K] [--backend local|ray] [--address ADDR]
[--out DIR] [--resume] [--unperturbed]``: a Monte Carlo campaign (sim.campaign.sweep), and its summary on the console.

Exit codes: 0 pass rate met, 1 not met, 2 bad input, 3 the nominal plan is not realizable.
"""
from __future__ import annotations

from rsplan.core.outcome import UNREALIZABLE

from sim.cli.codes import EXIT_UNREALIZABLE, exit_code
from sim.recording.files import refuse_empty
from sim.summary import load_task_arg


def build(subparsers):
    """Register ``sweep`` on the ``rsplan`` command's subparsers."""
    p = subparsers.add_parser("sweep", help="Monte Carlo campaign: one plan, many perturbed executions ([sweep])")
    p.add_argument("task", nargs="?", help="task file (TOML) with a [sweep] table; default: the embedded paper "
                                           "example, which perturbs nothing (so it needs --unperturbed)")
    p.add_argument("--samples", type=int, help="number of samples (overrides [sweep] samples)")
    p.add_argument("--seed", type=int, help="seed of the draws (overrides [sweep] seed)")
    p.add_argument("--workers", type=int, default=None, help="threads of mujoco.rollout, or Ray CPUs with --backend "
                                                            "ray (default: every core; a cluster's CPUs with --address)")
    p.add_argument("--backend", choices=("local", "ray"), default=None,
                   help="local: threads of this process (default); ray: Ray tasks (needs rsplan[ray])")
    p.add_argument("--address", help="an existing Ray cluster (HOST:PORT, ray://HOST:PORT or auto); implies "
                                     "--backend ray; without it --backend ray starts a local cluster")
    p.add_argument("--out", default="logs", help="output folder (default logs/)")
    p.add_argument("--unperturbed", action="store_true", help="run a sweep that perturbs nothing (every sample the "
                                                              "nominal run) instead of refusing it")
    p.add_argument("--resume", action="store_true", help="continue the unfinished sweep of this task in --out "
                                                         "(interrupted or crashed): same figures as one run")
    p.set_defaults(func=cmd_sweep, imports=("mujoco", "rsplan.pipeline", "sim.api", "sim.campaign.batch", "sim.campaign.resume",
                                            "sim.campaign.rrd", "sim.campaign.plot"))


def cmd_sweep(args) -> int:
    from sim.campaign.sweep import run_sweep
    from sim.pipelines import SIM_PIPELINES

    refuse_empty(args.out)
    task = load_task_arg(args.task)
    status = args.status
    try:
        report = run_sweep(task, args.out, samples=args.samples, seed=args.seed, workers=args.workers,
                           progress=status, resume=args.resume, backend=args.backend, address=args.address,
                           unperturbed=args.unperturbed)
    finally:
        status.close()
    if report["verdict"] == UNREALIZABLE:
        print(f"  verdict: UNREALIZABLE ({report['reason']}); nothing to sweep")
        return EXIT_UNREALIZABLE
    lo, hi = report["pass_rate_wilson95"]
    peak = report["figures"][report["peak_figure"]]
    words = SIM_PIPELINES[report["kind"]].peak_words
    print(f"{task.name}: {report['passed']}/{report['samples']} samples pass ({100 * report['pass_rate']:.1f} %, "
          f"95 % interval {100 * lo:.1f}-{100 * hi:.1f} %; required {100 * report['require_pass_rate']:.1f} %)")
    if peak["max"] is not None:
        print(f"  {words}: p50 {peak['p50']:.4f}, p99 {peak['p99']:.4f}, max {peak['max']:.4f} deg")
    worst = report.get("worst") or {}
    if report["verdict"] != "pass" and worst.get("failures"):
        failed = report["samples"] - report["passed"]
        print(f"  failed: {failed} sample{'s' if failed != 1 else ''}; the worst, sample {worst['sample']}: "
              + "; ".join(worst["failures"]))
    print(f"  verdict: {report['verdict'].upper()}")
    for suffix, path in report["files"].items():
        print(f"  {suffix.lstrip('.')}: {path}")
    if report["verdict"] != "pass" and ".worst.toml" in report["files"]:
        print(f"  replay the worst: rsplan run {report['files']['.worst.toml']}")
    return exit_code(report["verdict"])
