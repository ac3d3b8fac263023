"""Benchmark: planning the real-arm tasks per stage, with the compiled kernels
(rsplan.planar.edge_kernel) and without them (RSPLAN_KERNEL=0: the numpy code they replace), side by
side, each against the paper task planned in the same run.

    python benchmarks/real_arms.py [--repeat N] [--tasks a.toml b.toml ...]

Runs alternate kernel on / off (the machine throttles over time: the order would bias a
before-after series). Prints a table and writes benchmarks/real_arms.json: medians of N runs
(min-max spread), stage timings, segments, path duration and the verdict-relevant figures.
The first compile of the kernels (numba, then cached on disk) is done before timing and reported
separately.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from rsplan.planners.planar import plan
from rsplan.tasks.planar import load_task

TASKS = ["paper_3dof.toml", "light_4dof_reach.toml", "servicer_5dof_reach.toml", "servicer_5dof_hold.toml",
         "ffsm_4dof_limits.toml"]


def _once(task, kernel: bool) -> dict:
    os.environ["RSPLAN_KERNEL"] = "1" if kernel else "0"
    t0 = time.perf_counter()
    p = plan(task)
    wall = time.perf_counter() - t0
    tr = p.trajectory
    return {"wall_s": wall, "stages_s": dict(p.timings_s), "realizable": bool(p.realizable), "reason": p.reason,
            "segments": None if p.waypoints is None else int(len(p.waypoints) - 1),
            "duration_s": None if tr is None else float(tr.duration_s),
            "peak_base_deg": None if tr is None else float(np.degrees(np.max(np.abs(tr.psi0 - tr.psi0[0])))),
            "expanded": int(p.search_expanded)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--tasks", nargs="*", default=TASKS)
    args = ap.parse_args(argv)
    tasks = {name: load_task(ROOT / "tasks" / name) for name in args.tasks}
    t0 = time.perf_counter()
    first = _once(tasks[args.tasks[1] if len(args.tasks) > 1 else args.tasks[0]], True)  # compile (or load) kernels
    warmup = time.perf_counter() - t0
    runs = {name: {"on": [], "off": []} for name in tasks}
    for r in range(args.repeat):
        for name, task in tasks.items():
            for mode in (("on", "off") if r % 2 == 0 else ("off", "on")):
                runs[name][mode].append(_once(task, mode == "on"))
    out = {"machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine(),
                       "cpus": os.cpu_count()},
           "repeat": args.repeat, "warmup_s": warmup, "warmup_task": first, "tasks": {}}
    paper = {m: float(np.median([x["wall_s"] for x in runs[args.tasks[0]][m]])) for m in ("on", "off")}
    print(f"first plan with the kernels (compile or cache load): {warmup:.1f} s")
    print(f"{'task':30s} {'kernel':6s} {'plan s':>8s} {'spread':>13s} {'x paper':>8s} {'search s':>9s} {'segs':>5s} "
          f"{'dur s':>8s} {'peak deg':>9s}  verdict")
    for name in tasks:
        out["tasks"][name] = {}
        for m in ("on", "off"):
            xs = runs[name][m]
            walls = [x["wall_s"] for x in xs]
            med = float(np.median(walls))
            stages = {k: float(np.median([x["stages_s"].get(k, 0.0) for x in xs])) for k in xs[0]["stages_s"]}
            last = xs[-1]
            out["tasks"][name][m] = {"plan_s_median": med, "plan_s_min": min(walls), "plan_s_max": max(walls),
                                     "ratio_to_paper": med / paper[m], "stages_s_median": stages,
                                     **{k: last[k] for k in ("realizable", "reason", "segments", "duration_s",
                                                             "peak_base_deg", "expanded")}}
            srch = stages.get("attitude_search", 0.0)
            dur = "-" if last["duration_s"] is None else f"{last['duration_s']:.2f}"
            peak = "-" if last["peak_base_deg"] is None else f"{last['peak_base_deg']:.3f}"
            print(f"{name:30s} {m:6s} {med:8.2f} {min(walls):6.2f}-{max(walls):<6.2f} {med / paper[m]:8.1f} "
                  f"{srch:9.2f} {str(last['segments']):>5s} {dur:>8s} {peak:>9s}  "
                  f"{'realizable' if last['realizable'] else last['reason']}")
    path = ROOT / "benchmarks" / "real_arms.json"
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"written: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
