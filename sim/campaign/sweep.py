"""``rsplan sweep [TASK] [--samples N] [--seed S] [--workers K] [--backend local|ray] [--address ADDR]
[--out DIR] [--resume]``: a Monte Carlo campaign.

1. The task's ``[sweep]`` table (rsplan.tasks.sweep; ``--samples`` and ``--seed`` override it),
   checked against the model before any work (unknown bodies, laws that can make a mass
   negative: one line, exit 2).
2. The plan, once, on the nominal model; the controller, once, on the nominal plant: what the
   robot knows (sim.campaign.batch; for a spatial task, rsplan.planners.spatial and
   sim.campaign.spatial).
3. The samples in batches, each batch one ``mujoco.rollout`` call over one perturbed MjModel per
   sample on ``--workers`` threads (default: every core); with ``--backend ray``, chunks of
   samples as Ray tasks on a local cluster of ``--workers`` CPUs or on the cluster at
   ``--address`` (sim.campaign.on_ray). Sample i's draws come from its own seed
   (rsplan.tasks.sweep.SweepSpec.rng), and nothing of a sample depends on another one, so the
   same seed gives the same figures, bit for bit, whatever the backend and the worker count.
4. Each batch's samples are appended to the JSON lines as it finishes; only the worst sample so
   far is kept in memory. Progress on stderr: ``  sweep: 40/200 samples, 3.1 samples/s, about
   52 s left``.
5. The files (sim.campaign.files), committed together; exit 0 when the pass rate reaches
   ``require_pass_rate``, 1 when not, 2 bad input, 3 when the nominal plan is not realizable.
"""
from __future__ import annotations

import dataclasses
import json
import os
import sys
import time

from rsplan.core.errors import RsplanError, TaskError
from rsplan.core.mjwarnings import captured_warnings
from rsplan.core.outcome import FAIL, PASS, UNREALIZABLE
from rsplan.tasks.sweep import MAX_SAMPLES, check_against_model

from sim.campaign.files import SweepFiles, stats, wilson, worst_task_text, worst_xml, write_table

WORKERS_PER_CPU = 4  # the --workers budget of a sweep or a verify on this machine: per core, at least 16


def max_workers() -> int:
    return max(16, WORKERS_PER_CPU * (os.cpu_count() or 1))


def _spec(task, samples, seed):
    from rsplan.tasks.sweep import SweepSpec

    spec = task.sweep or SweepSpec(samples=100, seed=0, require_pass_rate=1.0, perturb=(), origin=task.source)
    for key, v in (("samples", samples), ("seed", seed)):
        if v is not None and (isinstance(v, bool) or not isinstance(v, int)):
            raise TaskError(f"--{key}: expected a whole number, got {v!r}")
    if samples is not None and not 1 <= samples <= MAX_SAMPLES:
        raise TaskError(f"--samples: expected a whole number of samples in [1, {MAX_SAMPLES}], got {samples}")
    if seed is not None and seed < 0:
        raise TaskError(f"--seed: expected a whole number >= 0, got {seed}")
    return dataclasses.replace(spec, samples=spec.samples if samples is None else samples,
                               seed=spec.seed if seed is None else seed)


class Progress:
    """``  sweep: done/N samples, rate, time left`` through a sim.cli.console.Status (``start``: the
    samples a resumed sweep had done, which do not count in its rate)."""

    def __init__(self, status, n: int, start: int = 0):
        self.status, self.n, self.start, self.t0 = status, n, start, time.perf_counter()

    def __call__(self, done: int):
        dt = time.perf_counter() - self.t0
        rate = (done - self.start) / dt if dt > 0 else 0.0
        left = (self.n - done) / rate if rate > 0 else float("nan")
        self.status(f"sweep: {done}/{self.n} samples, {rate:.2f} samples/s, about {left:.0f} s left", done / self.n)


class Tally:
    """What the summary needs of the samples so far: counts, the worst, N floats per figure (the
    quantiles need them; nothing else of a sample stays in memory). ``campaign`` names the
    figures and the one that ranks the samples (sim.campaign.batch.Campaign, sim.campaign.spatial)."""

    def __init__(self, campaign):
        self.figures, self.peak, self.figures_of = campaign.figures, campaign.peak, campaign.figures_of
        self.passed = self.diverged = self.done = 0
        self.worst, self.columns = None, {k: [] for k in self.figures}

    def worse(self, a, b) -> bool:
        """Whether outcome ``a`` is worse than ``b``: diverged, then failed, then the larger peak."""
        def key(o):
            return (o.diverged, not o.passed, self.figures_of(o.figures)[self.peak] if o.figures else 0.0)
        return b is None or key(a) > key(b)

    def add(self, o, figs: dict) -> None:
        self.done += 1
        self.passed += o.passed
        self.diverged += o.diverged
        for k in self.figures:
            self.columns[k].append(figs[k])
        if self.worse(o, self.worst):
            self.worst = o


def _points(campaign, o, stride: int):
    """Sample ``o``'s overlay points, deg (NaN for a diverged sample)."""
    import numpy as np

    from sim.campaign.rrd import thin

    if o.base_attitude_rad is None:
        return np.full(len(thin(campaign.t_s, stride)), np.nan)
    return thin(np.degrees(o.base_attitude_rad), stride)


class LocalRunner:
    """The local backend: ``batches(indices)`` yields the outcomes of ``campaign.batch`` samples at
    a time, each batch one ``mujoco.rollout`` call on the campaign's threads (sim.campaign.on_ray's
    RayRunner yields Ray tasks' chunks the same way).

    The batches overlap: while one batch is measured and written here, the next is rolled out on
    a thread (mujoco.rollout runs without the GIL). Measured one after the other, the measuring
    (about a tenth of a sample's physics on one core) left the rollout's threads idle: on two
    workers a sample cost 1.4x its bare rollout. The outcomes are the same, in the same order."""

    def __init__(self, campaign):
        self.campaign = campaign

    def batches(self, indices):
        from rsplan.core.beside import Beside

        indices, size = list(indices), self.campaign.batch
        chunks = [indices[k:k + size] for k in range(0, len(indices), size)]
        ahead = Beside(self.campaign.simulate, chunks[0], name="rsplan-sweep-rollout") if chunks else None
        try:
            for k in range(len(chunks)):
                rolled = ahead.result()
                ahead = Beside(self.campaign.simulate, chunks[k + 1], name="rsplan-sweep-rollout") if k + 1 < len(chunks) else None
                yield self.campaign.outcomes(rolled)
        finally:  # stopped early (Ctrl-C, an error): the rollout beside ends first (left running, it crashed the exit)
            if ahead is not None:
                ahead.wait()


def _stream(runner, campaign, spec, partial, overlay, tally: Tally, progress) -> None:
    """Run the samples from ``tally.done`` on, appending each batch to ``partial`` as it ends."""
    import contextlib

    # closing: a Ray runner's pending tasks are cancelled however the loop ends (its finally)
    with contextlib.closing(runner.batches(range(tally.done, spec.samples))) as batches:
        _consume(batches, campaign, partial, overlay, tally, progress)


def _consume(batches, campaign, partial, overlay, tally: Tally, progress) -> None:
    """Each batch's outcomes into the JSON lines, the overlay and the tally; progress after each."""
    from sim.campaign.rrd import OVERLAY_SAMPLES

    for outcomes in batches:
        for o in outcomes:
            figs = campaign.figures_of(o.figures)
            row = _points(campaign, o, overlay.stride) if o.index < OVERLAY_SAMPLES else None
            partial.write(o, figs, row)
            if row is not None:
                overlay.add(o.index, o.passed, row)
            tally.add(o, figs)
        partial.flush()
        progress(tally.done)


def summary(task, spec, tally: Tally, workers, wall_s, resumed_from=0, backend="local", kind="planar") -> dict:
    """The ``.sweep.json`` report. ``workers``, ``wall_s``, ``samples_per_s`` (of this process's
    samples), ``resumed_from`` and ``files`` are of the run; the rest is of the samples alone."""
    lo, hi = wilson(tally.passed, spec.samples)
    rate = tally.passed / spec.samples
    worst, ran = tally.worst, spec.samples - resumed_from
    return {
        "task": task.name, "source": task.source, "samples": spec.samples, "seed": spec.seed,
        "backend": backend, "workers": workers, "passed": tally.passed, "diverged": tally.diverged, "pass_rate": rate,
        "pass_rate_wilson95": [lo, hi], "require_pass_rate": spec.require_pass_rate,
        "verdict": PASS if rate >= spec.require_pass_rate else FAIL,
        "perturb": [{"key": p.key, "body": p.body, "law": p.law.kind, "params": list(p.law.params)}
                    for p in spec.perturb],
        "kind": kind, "peak_figure": tally.peak,
        "figures": {k: {"unit": u, **stats(tally.columns[k])} for k, u in tally.figures.items()},
        "worst": {"sample": worst.index, "passed": worst.passed, "values": worst.values,
                  "failures": list(worst.failures)},
        "model": "plan and controller on the nominal model; physics on each sample's perturbed model",
        "wall_s": wall_s, "samples_per_s": ran / wall_s if wall_s > 0 else None, "resumed_from": resumed_from,
    }


RUN_KEYS = ("backend", "workers", "wall_s", "samples_per_s", "resumed_from", "files")  # of the run, not of the samples


def _open(task, campaign, files, spec, resume: bool):
    """The unfinished-sweep files (fresh, or resumed: its samples replayed into a Tally) and the
    overlay; (partial, overlay, tally)."""
    from sim.campaign.resume import Partial, fingerprint
    from sim.campaign.rrd import OVERLAY_SAMPLES, Overlay, stride_of, thin

    stride = stride_of(len(campaign.t_s))
    partial = Partial(files, fingerprint(task, spec), len(thin(campaign.t_s, stride)), OVERLAY_SAMPLES)
    done = partial.resume(spec.samples, str(files.out_dir)) if resume else partial.fresh() or ()
    files.adopt(".sweep.jsonl", partial.lines)
    overlay = Overlay(files.temp(".sweep.rrd"), task.name, campaign.t_s, campaign.limits_deg, campaign.predicted_deg,
                      samples=spec.samples, quantity=campaign.quantity)
    tally = Tally(campaign)
    for o, row in done:
        tally.add(o, campaign.figures_of(o.figures))
        if row is not None:
            overlay.add(o.index, o.passed, row)
    return partial, overlay, tally


def _backend(backend, address) -> str:
    if backend not in (None, "local", "ray"):
        raise TaskError(f"--backend: expected local or ray, got {backend!r}")
    if address is not None and backend == "local":
        raise TaskError("--address names a Ray cluster: it needs --backend ray (or no --backend)")
    return "ray" if address is not None else (backend or "local")


def run_sweep(task, out_dir, *, samples=None, seed=None, workers=None, progress=None, resume=False,
              backend=None, address=None, unperturbed: bool = False) -> dict:
    """Plan ``task`` once and execute its sweep (``resume``: continue the unfinished one in
    ``out_dir``, sim.campaign.resume) on ``backend`` ("local" threads, or "ray": a local Ray cluster,
    or the one at ``address``); write the files and return the summary (with ``files``) or, for a
    task that is not realizable, ``{"verdict": "unrealizable", ...}``. A sweep that perturbs
    nothing (every sample the same run) is a TaskError unless ``unperturbed``."""
    spec = _spec(task, samples, seed)
    if not spec.perturb and not unperturbed and spec.samples > 1:
        where = "has no [sweep] table" if task.sweep is None else "has no [sweep.perturb] keys"
        raise TaskError(f"sweep: {task.source} {where}: nothing is perturbed, so all {spec.samples} samples would be "
                        "the same run; add [sweep.perturb] keys (docs/campaigns.md), or give --unperturbed to repeat "
                        "the nominal run")
    backend = _backend(backend, address)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise TaskError(f"--workers: expected a positive number of {'threads' if backend == 'local' else 'CPUs'}, "
                        f"got {workers}")
    if workers is not None and address is None and workers > max_workers():
        raise TaskError(f"--workers: {workers} is over the budget of {max_workers()} here ({WORKERS_PER_CPU} per core, "
                        "at least 16): each worker holds its own MuJoCo data, and more than the cores only wait")
    if backend == "ray":
        from sim.campaign import on_ray as sweep_ray

        sweep_ray._require()  # before the plan: a missing Ray is bad input, said at once
        if address is not None:
            sweep_ray.probe(address)
    files = SweepFiles(out_dir, task.name)
    files.check()
    try:
        return _planned(task, spec, files, workers, progress, resume, backend, address)
    finally:
        files.release()  # however it ended: a folder it made and left empty goes, and the lock


def _planned(task, spec, files, workers, progress, resume, backend, address) -> dict:
    """run_sweep after its checks: the plan, then the campaign on its backend."""
    from rsplan.pipeline import plan

    if resume:  # before the plan: a wrong --resume is bad input, said at once
        from sim.campaign.resume import STATE, check_resumable, fingerprint

        check_resumable(files.out_dir, files.final(STATE).name, fingerprint(task, spec), str(files.out_dir))
    say = progress or (lambda *a, **k: None)
    say(f"planning: {task.name}, once, on the nominal model")
    p = plan(task, progress=progress)
    if not p.realizable or p.trajectory is None:
        return {"verdict": UNREALIZABLE, "reason": p.reason}
    if backend == "local":
        return _run(task, p, spec, files, int(workers) if workers else (os.cpu_count() or 1), say, resume,
                    lambda campaign: LocalRunner(campaign), "local")
    from sim.campaign.on_ray import RayRunner, cluster

    say("ray: connecting to " + address if address is not None else "ray: starting a local cluster")
    with cluster(address, workers) as cpus:
        return _run(task, p, spec, files, cpus, say, resume, lambda campaign: RayRunner(campaign, cpus), "ray")


def _run(task, p, spec, files, workers: int, say, resume: bool, runner_of, backend: str) -> dict:
    """The campaign of plan ``p`` on ``runner_of(campaign)``'s backend, its files and its summary."""
    from sim.pipelines import sim_pipeline

    t0 = time.perf_counter()
    pipe = sim_pipeline(p)
    campaign = pipe.campaign_class()(p, spec, workers if backend == "local" else 1)
    check_against_model(spec, campaign.plant.model, campaign.plant.n, campaign.centroid_axes)
    partial, overlay, tally = _open(task, campaign, files, spec, resume)
    start = tally.done
    try:
        with captured_warnings():  # a diverging sample's warnings (any thread's) are no MUJOCO_LOG.TXT
            _stream(runner_of(campaign), campaign, spec, partial, overlay, tally, Progress(say, spec.samples, start))
        partial.close()
        report = summary(task, spec, tally, workers, time.perf_counter() - t0, start, backend, pipe.name)
        _finish(files, dataclasses.replace(task, sweep=spec), campaign, tally, overlay, report)
        partial.remove_side_files()
        return report
    except BaseException as exc:
        overlay.close()
        partial.close()
        files.discard()
        if not isinstance(exc, RsplanError):  # a status line: the CLI's one line (interrupted, ...) follows
            print(f"  sweep: stopped after {tally.done}/{spec.samples} samples, kept in {partial.lines}; "
                  "the same command with --resume continues", file=sys.stderr)
        raise


def _finish(files: SweepFiles, task, campaign, tally: Tally, overlay, report: dict) -> None:
    """Every file but the JSON lines (already written), then the commit."""
    from sim.campaign import plot as sweep_plot

    worst = tally.worst
    if worst.base_attitude_rad is None and not worst.diverged:  # read back by --resume: run it again
        worst = campaign.run([worst.index])[0]
    report["table"] = write_table(files, files.temps[".sweep.jsonl"], [q.label for q in task.sweep.perturb])
    _write_worst(files, task, campaign, worst)
    if sweep_plot.available():
        sweep_plot.histogram_png(files.temp(".sweep.png"), tally.columns[campaign.peak], campaign.limits_deg,
                                 title=f"{task.name}: peak {campaign.quantity} of {task.sweep.samples} samples",
                                 symbol=campaign.symbol)
    names = list(files.temps) + [".sweep.json"]
    report["files"] = {s: str(files.final(s)) for s in names}
    overlay.finish(worst.index, None if worst.diverged else _points(campaign, worst, overlay.stride), report)
    files.temp(".sweep.json").write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    files.commit()


def _write_worst(files: SweepFiles, task, campaign, worst):
    plant, _ = campaign.sample_plant(worst.index)
    xml = worst_xml(task, plant.model)
    if xml is not None:
        files.temp(".worst.xml").write_text(xml, encoding="utf-8")
    name = files.final(".worst.xml").name if xml is not None else None
    files.temp(".worst.toml").write_text(worst_task_text(task, worst, name), encoding="utf-8")
