"""What collision checking costs the planners, stage by stage, and what it finds, on the suite's
collision tasks: each task planned with its pairs checked and again with ``[collision] enabled =
false`` (the same task otherwise), side by side in one run, medians of ``--repeat`` plans.

    python benchmarks/collision.py [--repeat 3]

Prints a table and writes benchmarks/collision.json: per task the planning time both ways and
their ratio, the collision stage's share, the pairs checked and ruled out, the cells removed,
the reroutes, the planned least clearance with its pair and time, and the verdict.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

TASKS = ("tasks/paper_3dof.toml", "tasks/paper_3dof_antenna.toml", "tasks/paper_3dof_coplanar.toml",
         "tasks/spatial/spatial_6dof_through_bus.toml")


def _plan(task, repeat: int):
    import rsplan

    times, p = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        p = rsplan.plan(task)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), p


def measure(path: str, repeat: int) -> dict:
    import rsplan
    from rsplan.tasks.collision import CollisionSpec

    task = rsplan.load_task(ROOT / path)
    off = dataclasses.replace(task, collision=CollisionSpec(enabled=False))
    _plan(task, 1)  # warm: imports, numba's cache
    t_on, p_on = _plan(task, repeat)
    t_off, p_off = _plan(off, repeat)
    rep = p_on.report()
    c = rep.get("collision") or {}
    path_c = c.get("path") or {}
    return {"task": path, "plan_s": t_on, "plan_without_collision_s": t_off, "ratio": t_on / t_off,
            "collision_stage_s": float(p_on.timings_s.get("collision", 0.0)),
            "stages_s": {k: float(v) for k, v in p_on.timings_s.items()},
            "pairs_checked": c.get("pairs_checked", []), "pairs_ruled_out": [x["pair"] for x in c.get("pairs_ruled_out", [])],
            "cells_removed": c.get("cells_removed", 0), "reroutes": c.get("reroutes", 0),
            "realizable": bool(p_on.realizable), "reason": p_on.reason,
            "realizable_without_collision": bool(p_off.realizable),
            "min_clearance_m": path_c.get("min_clearance_m"), "pair": path_c.get("pair"), "t_s": path_c.get("t_s")}


def _table(rows) -> str:
    out = ["| task | plan s | without collision s | ratio | collision stage s | pairs checked / ruled out | cells removed "
           "| least clearance m (pair, t s) | plan |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        clr = "-" if r["min_clearance_m"] is None else f"{r['min_clearance_m']:.4f} ({r['pair']}, {r['t_s']:.2f})"
        out.append(f"| {Path(r['task']).stem} | {r['plan_s']:.3f} | {r['plan_without_collision_s']:.3f} | {r['ratio']:.2f} | "
                   f"{r['collision_stage_s']:.3f} | {len(r['pairs_checked'])} / {len(r['pairs_ruled_out'])} | "
                   f"{r['cells_removed']} | {clr} | {r['reason']} |")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "collision.json"))
    a = ap.parse_args()
    load = [round(x, 2) for x in os.getloadavg()]
    rows = [measure(t, a.repeat) for t in TASKS]
    print(_table(rows))
    Path(a.out).write_text(json.dumps({"loadavg_before": load, "loadavg_after": [round(x, 2) for x in os.getloadavg()],
                                       "repeat": a.repeat, "tasks": rows}, indent=2) + "\n")
    print(f"\nwrote {a.out}")


if __name__ == "__main__":
    main()
