"""``rsplan sweep [TASK] [--samples N] [--seed S] [--workers K] [--out DIR]``: a Monte Carlo campaign.

1. The task's ``[sweep]`` table (rsplan.sweep_spec; ``--samples`` and ``--seed`` override it),
   checked against the model before any work (unknown bodies, laws that can make a mass
   negative: one line, exit 2).
2. The plan, once, on the nominal model; the controller, once, on the nominal plant: what the
   robot knows (sim.sweep_batch).
3. The samples in batches, each batch one ``mujoco.rollout`` call over one perturbed MjModel per
   sample on ``--workers`` threads (default: every core). Sample i's draws come from its own
   seed (rsplan.sweep_spec.SweepSpec.rng), and nothing of a sample depends on another one, so the
   same seed gives the same figures, bit for bit, whatever the worker count.
4. Each batch's samples are appended to the JSON lines as it finishes; only the worst sample so
   far is kept in memory. Progress on stderr: ``  sweep: 40/200 samples, 3.1 samples/s, about
   52 s left``.
5. The files (sim.sweep_files), committed together; exit 0 when the pass rate reaches
   ``require_pass_rate``, 1 when not, 2 bad input, 3 when the nominal plan is not realizable.
"""
from __future__ import annotations

import dataclasses
import json
import os
import time
from pathlib import Path

from rsplan.errors import TaskError
from rsplan.sweep_spec import MAX_SAMPLES, check_against_model

from .summary import load_task_arg
from .sweep_files import FIGURES, SweepFiles, figures_of, stats, wilson, worst_task_text, worst_xml, write_table

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_UNREALIZABLE = 0, 1, 2, 3


def build(subparsers):
    """Register ``sweep`` on the ``rsplan`` command's subparsers."""
    p = subparsers.add_parser("sweep", help="Monte Carlo campaign: one plan, many perturbed executions ([sweep])")
    p.add_argument("task", nargs="?", help="task file (TOML) with a [sweep] table; default: the embedded paper "
                                           "example with an empty [sweep]")
    p.add_argument("--samples", type=int, help="number of samples (overrides [sweep] samples)")
    p.add_argument("--seed", type=int, help="seed of the draws (overrides [sweep] seed)")
    p.add_argument("--workers", type=int, default=None, help="threads of mujoco.rollout (default: every core)")
    p.add_argument("--out", default="logs", help="output folder (default logs/)")
    p.set_defaults(func=cmd_sweep, imports=("rsplan.planner", "sim.sweep_batch"))


def _spec(task, samples, seed):
    from rsplan.sweep_spec import SweepSpec

    spec = task.sweep or SweepSpec(samples=100, seed=0, require_pass_rate=1.0, perturb=(), origin=task.source)
    if samples is not None and not 1 <= samples <= MAX_SAMPLES:
        raise TaskError(f"--samples: expected a whole number of samples in [1, {MAX_SAMPLES}], got {samples}")
    if seed is not None and seed < 0:
        raise TaskError(f"--seed: expected a whole number >= 0, got {seed}")
    return dataclasses.replace(spec, samples=spec.samples if samples is None else samples,
                               seed=spec.seed if seed is None else seed)


class Progress:
    """``  sweep: done/N samples, rate, time left`` through a sim.console.Status."""

    def __init__(self, status, n: int):
        self.status, self.n, self.t0 = status, n, time.perf_counter()

    def __call__(self, done: int):
        dt = time.perf_counter() - self.t0
        rate = done / dt if dt > 0 else 0.0
        left = (self.n - done) / rate if rate > 0 else float("nan")
        self.status(f"sweep: {done}/{self.n} samples, {rate:.2f} samples/s, about {left:.0f} s left", done / self.n)


def _worse(a, b) -> bool:
    """Whether outcome ``a`` is worse than ``b``: diverged, then failed, then the larger peak |Psi0|."""
    def key(o):
        return (o.diverged, not o.passed, figures_of(o.figures)["peak_base_attitude_deg"] if o.figures else 0.0)
    return b is None or key(a) > key(b)


def _stream(campaign, spec, jsonl: Path, progress) -> tuple[int, int, object, dict]:
    """Run every sample, appending its line to ``jsonl``; (passed, diverged, worst, figure columns)."""
    passed = diverged = 0
    worst, columns = None, {k: [] for k in FIGURES}
    with open(jsonl, "w", encoding="utf-8") as fh:
        for start in range(0, spec.samples, campaign.batch):
            for o in campaign.run(list(range(start, min(spec.samples, start + campaign.batch)))):
                figs = figures_of(o.figures)
                fh.write(json.dumps({"sample": o.index, "passed": o.passed, "diverged": o.diverged,
                                     "values": o.values, "figures": figs, "measured": o.figures,
                                     "failures": list(o.failures)}) + "\n")
                passed += o.passed
                diverged += o.diverged
                for k in FIGURES:  # N floats per figure: the quantiles need them
                    columns[k].append(figs[k])
                if _worse(o, worst):
                    worst = o
            fh.flush()
            progress(min(spec.samples, start + campaign.batch))
    return passed, diverged, worst, columns


def summary(task, spec, passed, diverged, worst, columns, workers, wall_s) -> dict:
    """The ``.sweep.json`` report."""
    lo, hi = wilson(passed, spec.samples)
    rate = passed / spec.samples
    return {
        "task": task.name, "source": task.source, "samples": spec.samples, "seed": spec.seed,
        "workers": workers, "passed": passed, "diverged": diverged, "pass_rate": rate,
        "pass_rate_wilson95": [lo, hi], "require_pass_rate": spec.require_pass_rate,
        "verdict": "pass" if rate >= spec.require_pass_rate else "fail",
        "perturb": [{"key": p.key, "body": p.body, "law": p.law.kind, "params": list(p.law.params)}
                    for p in spec.perturb],
        "figures": {k: {"unit": u, **stats(columns[k])} for k, u in FIGURES.items()},
        "worst": {"sample": worst.index, "passed": worst.passed, "values": worst.values,
                  "failures": list(worst.failures)},
        "model": "plan and controller on the nominal model; physics on each sample's perturbed model",
        "wall_s": wall_s, "samples_per_s": spec.samples / wall_s if wall_s > 0 else None,
    }


def run_sweep(task, out_dir, *, samples=None, seed=None, workers=None, progress=None) -> dict:
    """Plan ``task`` once and execute its sweep; write the files and return the summary (with
    ``files``) or, for a task that is not realizable, ``{"verdict": "unrealizable", ...}``."""
    from rsplan.planner import plan

    from .sweep_batch import Campaign

    spec = _spec(task, samples, seed)
    workers = int(workers) if workers else (os.cpu_count() or 1)
    if workers < 1:
        raise TaskError(f"--workers: expected a positive number of threads, got {workers}")
    files = SweepFiles(out_dir, task.name)
    files.check()
    say = progress or (lambda *a, **k: None)
    say(f"planning: {task.name}, once, on the nominal model")
    p = plan(task, progress=progress)
    if not p.realizable or p.trajectory is None:
        return {"verdict": "unrealizable", "reason": p.reason}
    t0 = time.perf_counter()
    campaign = Campaign(p, spec, workers)
    check_against_model(spec, campaign.plant.model, campaign.plant.n)
    try:
        jsonl = files.temp(".sweep.jsonl")
        got = _stream(campaign, spec, jsonl, Progress(say, spec.samples))
        report = summary(task, spec, *got, workers, time.perf_counter() - t0)
        table = write_table(files, jsonl, [q.label for q in spec.perturb])
        _write_worst(files, dataclasses.replace(task, sweep=spec), campaign, got[2])
        report["files"] = {s: str(files.final(s)) for s in list(files.temps) + [".sweep.json"]}
        report["table"] = table
        files.temp(".sweep.json").write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
        files.commit()
        return report
    except BaseException:
        files.discard()
        raise


def _write_worst(files: SweepFiles, task, campaign, worst):
    plant, _ = campaign.sample_plant(worst.index)
    xml = worst_xml(task, plant.model)
    if xml is not None:
        files.temp(".worst.xml").write_text(xml, encoding="utf-8")
    name = files.final(".worst.xml").name if xml is not None else None
    files.temp(".worst.toml").write_text(worst_task_text(task, worst, name), encoding="utf-8")


def cmd_sweep(args) -> int:
    task = load_task_arg(args.task)
    status = args.status
    try:
        report = run_sweep(task, args.out, samples=args.samples, seed=args.seed, workers=args.workers,
                           progress=status)
    finally:
        status.close()
    if report["verdict"] == "unrealizable":
        print(f"  verdict: NOT REALIZABLE ({report['reason']}); nothing to sweep")
        return EXIT_UNREALIZABLE
    lo, hi = report["pass_rate_wilson95"]
    peak = report["figures"]["peak_base_attitude_deg"]
    print(f"{task.name}: {report['passed']}/{report['samples']} samples pass ({100 * report['pass_rate']:.1f} %, "
          f"95 % interval {100 * lo:.1f}-{100 * hi:.1f} %; required {100 * report['require_pass_rate']:.1f} %)")
    if peak["max"] is not None:
        print(f"  peak |Psi0|: p50 {peak['p50']:.4f}, p99 {peak['p99']:.4f}, max {peak['max']:.4f} deg")
    print(f"  verdict: {report['verdict'].upper()}")
    for suffix, path in report["files"].items():
        print(f"  {suffix.lstrip('.')}: {path}")
    return EXIT_OK if report["verdict"] == "pass" else EXIT_FAIL
