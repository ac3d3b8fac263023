"""``rsplan verify [DIR]``: run every task of a suite in MuJoCo and check its expected outcome.

Each task file carries its expectation in ``[expect]``:

- ``verdict``: "pass", "fail" or "unrealizable" for the task's own planner (attitude-aware by
  default); ``reason``: the planner's reason, when it matters.
- ``verdict_paper`` / ``reason_paper``: the same for the plain paper planner (``--planner paper``);
  ``verdict_hold`` / ``reason_hold`` for the base-holding planner (rsplan.hold.stage).
- ``failures`` / ``failures_paper``: for an expected "fail", the figures allowed to fail (each
  failure line must name one of them, e.g. "base attitude"); any other failed figure, such as
  momentum or end-effector error, crosses its limit unexpectedly and fails the suite.

The command prints a table (verdict, predicted and measured peak |Psi0|, path length, planning
time, whether the row is as expected, the reason; for each planner), writes ``OUT/verify.json``
(the suite, ``ok`` and one row per run: :func:`_row`'s keys) and each run's report,
``OUT/<name>.json`` for the task's own planner (attitude-aware unless the task says otherwise)
and ``OUT/<name>.<planner>.json`` for the other (the names ``rsplan run --planner`` gives them:
sim.recording.files.run_name), and exits 1 when anything differs from
what was expected, 0 otherwise.
"""
from __future__ import annotations

import os
from pathlib import Path

PLANNERS = (("attitude", ""), ("paper", "_paper"), ("hold", "_hold"))  # (planner, its [expect] keys' suffix)


EXPECT_KEYS = {k + s for k in ("verdict", "reason", "failures") for _, s in PLANNERS}


def check_one(report: dict, expect: dict, suffix: str) -> list[str]:
    """Differences between a run report and the expectation for one planner (empty when ok).

    An unknown ``[expect]`` key (a misspelling would check nothing) is a problem too."""
    problems = [f"unknown [expect] key {k!r} (expected one of: {', '.join(sorted(EXPECT_KEYS))})"
                for k in sorted(set(expect) - EXPECT_KEYS)]
    want = expect.get("verdict" + suffix)
    if want is not None and report["verdict"] != want:
        problems.append(f"verdict {report['verdict']!r}, expected {want!r}"
                        + (f" ({'; '.join(report['failures'])})" if report.get("failures") else ""))
    reason = expect.get("reason" + suffix)
    if reason is not None and report["reason"] != reason:
        problems.append(f"reason {report['reason']!r}, expected {reason!r}")
    allowed = expect.get("failures" + suffix)
    if isinstance(allowed, str):
        allowed = [allowed]  # one figure; iterating its characters would let any failure through
    if report["verdict"] == "fail" and allowed is not None:
        for f in report.get("failures", []):
            if not any(a in f for a in allowed):
                problems.append(f"unexpected failure: {f}")
    return problems


def _load_suite(files) -> tuple[dict, list[dict]]:
    """(path -> Task for the files that load, error rows for those that do not); refuses two
    tasks with one name (their reports would overwrite each other) before anything runs."""
    from rsplan.core.errors import RsplanError
    from rsplan.tasks.load import load_task

    tasks, errors, names = {}, [], {}
    for path in files:
        try:
            task = load_task(path)  # planar, or spatial (rsplan.tasks.spatial)
        except RsplanError as exc:
            errors.append(_error_row(path.name, "-", " ".join(str(exc).split())))
            continue
        if task.name in names:
            raise RsplanError(f"{path}: name: {task.name!r} is also the name of {names[task.name]}; "
                              "each task of a suite needs its own (it names the reports)")
        names[task.name] = path.name
        tasks[path] = task
    return tasks, errors


def _error_row(task: str, planner: str, message: str) -> dict:
    return {"task": task, "planner": planner, "expected": "-", "verdict": "error", "reason": message, "failures": [],
            "predicted_peak_deg": None, "measured_peak_deg": None, "path_length_m": None, "segments": 0,
            "planning_s": 0.0, "problems": [message], "path": None, "report": None}


def _row(path: Path, task, planner: str, suffix: str, out_dir, shared=None) -> dict:
    """Run one task with one planner, without recordings; its row (an error row when the run
    cannot be made). Keys: task (file name), planner, expected, verdict, reason,
    predicted_peak_deg, measured_peak_deg (peak |Psi0| of a planar run, the base's rotation angle
    of a spatial one, deg: sim.pipelines), path_length_m (the end-effector's segments), segments,
    planning_s (the planner's wall time, s, without the stages it took from the task's earlier
    run), problems (what differs from [expect]), path (planner_choice's: "shortest PGRS path",
    "rerouted by the attitude-aware search", ..., "spatial" for a spatial run) and report (the run
    report's file)."""
    from rsplan.core.errors import RsplanError

    from sim.pipelines import sim_pipeline
    from sim.recording.files import run_name

    pipe = sim_pipeline(task)
    try:
        report = pipe.run(task, out_dir, planner=planner, record=False, shared=shared)
    except RsplanError as exc:
        return _error_row(path.name, planner, " ".join(str(exc).split()))
    segs = (report.get("path") or {}).get("segments") or []
    return {
        "task": path.name, "planner": planner, "expected": task.expect.get("verdict" + suffix, "-"),
        "verdict": report["verdict"], "reason": report["reason"], "failures": list(report.get("failures") or []),
        "predicted_peak_deg": pipe.peak(report.get("predicted")), "measured_peak_deg": pipe.peak(report.get("measured")),
        "path_length_m": sum(s["d_linear_m"] for s in segs) if segs else None,
        "segments": len(segs), "planning_s": sum(v for k, v in report["timings_s"].items()),
        "problems": check_one(report, task.expect, suffix),
        "path": pipe.path_of(report),
        "report": str(Path(out_dir) / f"{run_name(task, planner)}.json"),
    }


def _jobs(tasks: dict, allow_no_expect: bool) -> list:
    """(path, task, planner, suffix) to run, or (path, task, planner, error row) for a task that
    checks nothing, in the suite's order."""
    jobs = []
    for path, task in tasks.items():
        planners = [(pl, sx) for pl, sx in PLANNERS if ("verdict" + sx) in task.expect]
        if not planners and not allow_no_expect:
            jobs.append((path, task, task.planner, _error_row(
                path.name, task.planner, "no [expect] verdict: the task checks nothing "
                "(add one, or run verify with --allow-no-expect)")))
            continue
        for planner, suffix in planners or [(task.planner, dict(PLANNERS)[task.planner])]:
            jobs.append((path, task, planner, suffix))
    return jobs


def _worker_start():
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent owns Ctrl-C and stops the pool


def _task_rows(path: Path, task, runs, out_dir) -> list[dict]:
    """The rows of one task's runs (``runs``: (planner, suffix) pairs), one after another in one
    process, sharing the stages every planner computes alike (rsplan.planners.shared.SharedStages)."""
    from rsplan.planners.shared import SharedStages

    shared = SharedStages()
    rows = []
    for planner, suffix in runs:
        try:
            rows.append(_row(path, task, planner, suffix, out_dir, shared))
        except Exception as exc:  # a bug in one run: its row says so, the task's other runs still run
            stop = interrupt_in(exc)
            if stop is not None:
                raise stop from None
            rows.append(_error_row(path.name, planner, f"the run failed: {type(exc).__name__}: {exc}"))
    return rows


def interrupt_in(exc: BaseException) -> BaseException | None:
    """The Ctrl-C or SIGTERM an error wraps, if any: Python turns one raised while a class is made
    (a dataclass imported lazily, mid-run) into "RuntimeError: Error calling __set_name__"."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if not isinstance(exc, Exception):
            return exc
        exc = exc.__cause__ or exc.__context__
    return None


def _groups(jobs) -> list:
    """The jobs by task, in the suite's order: (path, task, [(planner, suffix), ...]) for runs, or
    (path, task, error row) for a task that checks nothing."""
    groups, at = [], {}
    for path, task, planner, suffix in jobs:
        if isinstance(suffix, dict):
            groups.append((path, task, suffix))
        elif path in at:
            groups[at[path]][2].append((planner, suffix))
        else:
            at[path] = len(groups)
            groups.append((path, task, [(planner, suffix)]))
    return groups


def _rows(jobs, out_dir, workers: int):
    """Each job's row, in the jobs' order, as soon as it and those before it are done. A task's
    runs go together (one after another, sharing their common stages); tasks run here with one
    worker, in a pool of processes with more (each task is independent: its own files, its own
    MuJoCo models). The largest tasks (most runs) start first, so that the pool's last minutes
    are not one long task alone."""
    groups = _groups(jobs)
    if workers <= 1:
        for path, task, runs in groups:
            yield from [runs] if isinstance(runs, dict) else _task_rows(path, task, runs, out_dir)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # Made here, once: the pool's runs would otherwise each make it and remove it again, racing.
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                             initializer=_worker_start) as pool:
        order = sorted(range(len(groups)), key=lambda k: -len(groups[k][2]) if not isinstance(groups[k][2], dict)
                       else 0)
        futures = [None] * len(groups)
        for k in order:
            path, task, runs = groups[k]
            if not isinstance(runs, dict):
                futures[k] = pool.submit(_task_rows, path, task, runs, out_dir)
        try:
            for (path, _, runs), fut in zip(groups, futures):
                if fut is None:
                    yield runs
                    continue
                try:
                    yield from fut.result()
                except Exception as exc:  # a worker that died: its rows say so
                    for planner, _ in runs:
                        yield _error_row(path.name, planner, f"the run's process failed: {type(exc).__name__}: {exc}")
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise


def _shipped_rows(path: Path, task, runs) -> tuple[list[dict], dict]:
    """One Ray task: :func:`_task_rows` into a folder of its own node, and the reports' texts, which
    the driver writes into the suite's output folder (the node may be another machine)."""
    import shutil
    import tempfile

    tmp = tempfile.mkdtemp(prefix="rsplan-verify-")
    try:
        rows = _task_rows(path, task, runs, tmp)
        texts = {}
        for r in rows:
            if r.get("report") and Path(r["report"]).is_file():
                texts[Path(r["report"]).name] = Path(r["report"]).read_text(encoding="utf-8")
        return rows, texts
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _ray_rows(jobs, out_dir, cpus: int):
    """:func:`_rows` on Ray (sim.campaign.on_ray's cluster): each task's runs one Ray task of one CPU,
    the largest first; rows in the suite's order, the reports written here as they come."""
    import ray

    groups = _groups(jobs)
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    remote = ray.remote(num_cpus=1, max_retries=0)(_shipped_rows)
    order = iter(sorted((k for k in range(len(groups)) if not isinstance(groups[k][2], dict)),
                        key=lambda k: -len(groups[k][2])))
    pending: dict = {}  # group index -> its Ray task, submitted and not yet read

    def submit_next() -> bool:
        k = next(order, None)
        if k is not None:
            pending[k] = remote.remote(*groups[k])
        return k is not None

    try:
        for k, (path, _, runs) in enumerate(groups):
            if isinstance(runs, dict):
                yield runs
                continue
            while len(pending) < 2 * cpus and submit_next():  # the sweep's bound: 2 x cpus in flight
                pass
            while k not in pending:  # further down the largest-first order: submit up to it
                submit_next()
            try:
                rows, texts = ray.get(pending.pop(k))
            except Exception as exc:  # a task that died: its rows say so
                for planner, _ in runs:
                    yield _error_row(path.name, planner, f"the run's Ray task failed: {type(exc).__name__}: "
                                                         f"{' '.join(str(exc).split())[:300]}")
                continue
            for name, text in texts.items():
                _commit_report(Path(out_dir), name, text)
            for r in rows:
                if r.get("report"):
                    r["report"] = str(Path(out_dir) / Path(r["report"]).name)
                yield r
    finally:  # stopped early (Ctrl-C, an error): the tasks not read are cancelled
        for ref in pending.values():
            try:
                ray.cancel(ref, force=True)
            except Exception:
                pass


def _commit_report(out_dir: Path, name: str, text: str) -> None:
    """A run's report written into ``out_dir`` as ``rsplan run --no-record`` commits it: with the
    run's set (sim.recording.files.RunFiles), so that an older run's recordings of that name do not stay."""
    from sim.recording.files import RunFiles

    files = RunFiles(out_dir, name.removesuffix(".json"))
    files.temp("json").write_text(text, encoding="utf-8")
    files.commit()


def verify(folder, out_dir, *, echo=print, allow_no_expect: bool = False,
           workers: int | None = 1, progress=None, backend: str = "local",
           address: str | None = None) -> tuple[list[dict], bool]:
    """Run every task of ``folder`` with each planner it has expectations for, on ``workers``
    processes (``backend`` "ray": Ray tasks on a local cluster of ``workers`` CPUs or on the one at
    ``address``, sim.campaign.on_ray); the rows, in the suite's order, and whether all are as expected. A task that
    cannot be run is a row with its error; a task with no expectation at all is a failure
    unless ``allow_no_expect`` (then it runs with its own planner and only has to run).
    ``progress(description)`` hears how many runs there are before they start."""
    from rsplan.core.errors import RsplanError

    folder = Path(folder)
    files = sorted(folder.glob("*.toml"))
    if not files:
        raise RsplanError(f"{folder}: no task files (*.toml)")
    tasks, rows = _load_suite(files)
    jobs = _jobs(tasks, allow_no_expect)
    width = max([len("task")] + [len(p.name) for p in files])
    runs = sum(not isinstance(j[3], dict) for j in jobs)

    def start(cpus: int, where: str = ""):
        if progress is not None:
            n = min(cpus, max(runs, 1))
            progress(f"verify: {runs} runs of {len(tasks)} tasks on {n} worker{'s' if n > 1 else ''}{where}; "
                     "a row comes when its task's runs are done")
            getattr(progress, "close", lambda: None)()  # the rows follow on stdout
        echo(header(width))
        for row in rows[:]:
            echo(format_row(row, width))

    def collect(found):
        for row in found:
            rows.append(row)
            echo(format_row(row, width))

    if backend == "ray":
        from sim.campaign.on_ray import cluster

        import contextlib

        with cluster(address, workers) as cpus, contextlib.closing(_ray_rows(jobs, out_dir, cpus)) as found:
            start(cpus, " (Ray)")
            collect(found)
    else:
        workers = int(workers) if workers else (os.cpu_count() or 1)
        start(workers)
        collect(_rows(jobs, out_dir, workers))
    return rows, not any(r["problems"] for r in rows)


def _f(x, fmt):
    """``x`` in ``fmt`` ("11.4f"), or a dash as wide."""
    return format(x, fmt) if x is not None else "-".rjust(int(fmt.split(".")[0]))


PATH_WORDS = {"shortest PGRS path": "shortest", "rerouted by the attitude-aware search": "rerouted",
              "joint path holding the base (hold planner)": "held", "spatial": "spatial"}


def header(width: int = 28) -> str:
    """The table's header for task names up to ``width`` characters."""
    return (f"{'task':{width}s} {'planner':8s} {'expected':12s} {'verdict':12s} {'path':8s} {'pred |Psi0|':>11s} "
            f"{'meas |Psi0|':>11s} {'length m':>9s} {'segs':>4s} {'plan s':>7s} {'ok':3s} reason")


def format_row(r, width: int = 28) -> str:
    """One row; a row that differs from its expectation has one more line per problem."""
    path = PATH_WORDS.get(r.get("path"), "-")
    line = (f"{r['task']:{width}s} {r['planner']:8s} {r['expected']:12s} {r['verdict']:12s} {path:8s} "
            f"{_f(r['predicted_peak_deg'], '11.4f')} {_f(r['measured_peak_deg'], '11.4f')} "
            f"{_f(r['path_length_m'], '9.4f')} {r['segments']:4d} {r['planning_s']:7.2f} "
            f"{'yes' if not r['problems'] else 'NO':3s} {_why(r)}")
    return "\n".join([line] + [f"    differs: {problem}" for problem in r["problems"] if problem != r["reason"]])


def _why(r) -> str:
    """A row's last column: the reason of a refusal, the first figure that failed (of how many), or
    the plan's reason."""
    fails = r.get("failures") or []
    if r["verdict"] == "fail" and fails:
        return f"failed: {fails[0]}" + (f" (and {len(fails) - 1} more)" if len(fails) > 1 else "")
    return r["reason"]


def markdown_table(rows) -> str:
    """The suite table in Markdown, one row per task and planner (as in docs/planar.md)."""
    out = ["| task | planner | expected | verdict | predicted peak \\|Ψ0\\| | measured peak \\|Ψ0\\| "
           "| path length | segments | planning time |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        deg = lambda x: "–" if x is None else f"{x:.4f}°"  # noqa: E731
        length = "–" if r["path_length_m"] is None else f"{r['path_length_m']:.4f} m"
        verdict = r["verdict"] + ("" if r["verdict"] != "unrealizable" else f" ({r['reason']})")
        out.append(f"| {r['task']} | {r['planner']} | {r['expected']} | {verdict} | "
                   f"{deg(r['predicted_peak_deg'])} | {deg(r['measured_peak_deg'])} | {length} | "
                   f"{r['segments']} | {r['planning_s']:.2f} s |")
    return "\n".join(out) + "\n"
