"""``rsplan verify [DIR]``: run every task of a suite and check its expected outcome
(sim.campaign.verify), print the table and write ``OUT/verify.json``. Exit codes: 0 all as
expected, 1 otherwise, 2 bad input."""
from __future__ import annotations

import sys
from pathlib import Path

from rsplan.core.errors import RsplanError
from rsplan.tasks.reader import shown_path

from sim.cli.codes import EXIT_FAIL, EXIT_OK


def build(subparsers):
    p = subparsers.add_parser("verify", help="run every task of a suite and check the expected verdicts")
    p.add_argument("dir", nargs="?", default="tasks", help="folder of task files (default tasks/)")
    p.add_argument("--out", default=None, help="where the reports go (default logs/verify/<the suite's folder, "
                                               "its parts joined by '-'>, e.g. logs/verify/tasks-spatial)")
    p.add_argument("--markdown", help="also write the table as Markdown to this file")
    p.add_argument("--allow-no-expect", action="store_true",
                   help="run tasks without [expect] too, instead of counting them as failures")
    p.add_argument("--workers", type=int, default=None,
                   help="processes (or Ray CPUs) that run the tasks (default: one per core; a cluster's CPUs "
                        "with --address)")
    p.add_argument("--backend", choices=("local", "ray"), default=None,
                   help="local: a pool of processes here (default); ray: Ray tasks, as rsplan sweep's (needs rsplan[ray])")
    p.add_argument("--address", help="an existing Ray cluster (HOST:PORT, ray://HOST:PORT or auto); implies "
                                     "--backend ray; its nodes need the suite's task and model files at the same paths")
    p.set_defaults(func=cmd_verify, imports=("mujoco", "rsplan.pipeline", "sim.campaign.verify", "sim.physics.execute",
                                             "sim.physics.measure"))


def _write_text_atomic(path: Path, text: str):
    import os
    import tempfile

    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def default_out(suite) -> Path:
    """logs/verify/<the suite's folder>: its path from here, parts joined by "-" (its own name when
    it lies elsewhere), so that two suites never write one verify.json."""
    path = Path(suite)
    try:
        parts = path.resolve().relative_to(Path.cwd().resolve()).parts
    except ValueError:
        parts = (path.resolve().name,)
    return Path("logs") / "verify" / ("-".join(parts) or "suite")


def _not_in_the_way(path: Path, what: str) -> None:
    """Before any work: ``path``, which the suite's end replaces, is a file or nothing (a folder would
    fail the rename after every run, a FIFO or a link be replaced unasked)."""
    import stat

    try:
        mode = path.lstat().st_mode
    except (FileNotFoundError, NotADirectoryError):
        return
    except OSError as exc:  # a name too long, a folder that cannot be read
        raise RsplanError(f"{what}: {shown_path(path)}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(mode):
        raise RsplanError(f"{what}: {path} exists and is not a file; remove it or choose another folder")


def cmd_verify(args) -> int:
    from sim.recording.files import WriterLock, check_folder, refuse_empty

    refuse_empty(args.out)
    refuse_empty(args.markdown, "--markdown")
    if args.out is None:
        args.out = str(default_out(args.dir))
    check_folder(Path(args.out), "verify.json")
    _not_in_the_way(Path(args.out) / "verify.json", "--out")
    if args.markdown:
        _not_in_the_way(Path(args.markdown), "--markdown")
    lock = WriterLock(Path(args.out), "verify.json", "verify").acquire()  # one verify per folder at a time
    try:
        return _verify(args)
    finally:
        lock.release()


def _verify(args) -> int:
    from sim.campaign.verify import markdown_table, verify
    from sim.recording.files import check_folder

    if args.markdown:
        check_folder(Path(args.markdown).parent, Path(args.markdown).name, "--markdown")
    if args.workers is not None and args.workers < 1:
        raise RsplanError(f"--workers: expected at least 1, got {args.workers}")
    from sim.campaign.sweep import WORKERS_PER_CPU, max_workers

    if args.workers is not None and args.address is None and args.workers > max_workers():
        raise RsplanError(f"--workers: {args.workers} is over the budget of {max_workers()} here ({WORKERS_PER_CPU} per "
                          "core, at least 16): each is a process with its own MuJoCo, and more than the cores only wait")
    if args.address is not None and args.backend == "local":
        raise RsplanError("--address names a Ray cluster: it needs --backend ray (or no --backend)")
    backend = "ray" if args.address is not None else (args.backend or "local")
    if backend == "ray":
        from sim.campaign import on_ray as sweep_ray

        sweep_ray._require()
        if args.address is not None:
            sweep_ray.probe(args.address)
    rows, ok = verify(args.dir, args.out, allow_no_expect=args.allow_no_expect, workers=args.workers,
                      progress=args.status, backend=backend, address=args.address)
    out = Path(args.out) / "verify.json"
    from rsplan.core.jsonio import write_json_atomic

    write_json_atomic(out, {"suite": str(args.dir), "ok": ok, "rows": rows})
    if args.markdown:
        _write_text_atomic(Path(args.markdown), markdown_table(rows))
    bad = [r for r in rows if r["problems"]]
    print(f"verify: {len(rows) - len(bad)} as expected, {len(bad)} differ")
    print(f"  summary: {out}")
    print(f"  reports: {Path(args.out)}/<name>.json (the task's own planner), <name>.paper.json (--planner paper); "
          "rsplan run TASK writes the recordings to view")
    if bad:
        print("rsplan verify: " + "; ".join(f"{r['task']} ({r['planner']}): {r['problems'][0]}" for r in bad),
              file=sys.stderr)
    return EXIT_OK if ok else EXIT_FAIL
