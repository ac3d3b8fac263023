"""Benchmark: planning and MuJoCo execution of the spatial suite (tasks/spatial/:
"planning of each suite task, with the per-stage table ... planning within 10 s, MuJoCo at least
40x real time").

    python benchmarks/spatial_tasks.py [--repeat 3]

For each task and planner: the planner's stages (median wall time of N plans, s), its outcome,
and for a realizable plan one MuJoCo run: its real-time factor (simulated / wall, the whole
execution: plant, controller table, rollout, measuring), the rollout's alone, and the predicted and
measured peak base rotation. Also the physics floor: the plant's own mj_step rate. Each
realizable plan is also run at the other RK4 steps of ``--steps`` (the suite's own is 1 ms):
the real-time factor (best of ``--repeat`` runs) against what the coarser step costs in accuracy
(measured - predicted rotation, momentum, end-effector error). Prints a table and writes
benchmarks/spatial_tasks.json.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from rsplan.planners.spatial import plan_spatial
from rsplan.tasks.spatial import load_spatial_task
from sim.physics.spatial import build_spatial_plant, execute

STAGES = ("model", "spaces", "search", "segments", "integration", "attitude")


def _step_us(task, steps: int = 3000) -> float:
    import mujoco

    from rsplan.spatial.chain import load_spatial_chain

    plant = build_spatial_plant(task.model_path, load_spatial_chain(task.model_path))
    m, d = plant.model, mujoco.MjData(plant.model)
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(m, d)
        best = min(best, (time.perf_counter() - t0) / steps)
    return best * 1e6


def _at_steps(task, traj, steps, repeat: int) -> list[dict]:
    out = []
    for dt in steps:
        runs = [execute(task.model_path, traj, integrator=task.sim.integrator, timestep_s=dt) for _ in range(repeat)]
        r = min(runs, key=lambda r: r.wall_s)
        out.append({"timestep_s": dt, "rtf": r.steps * r.timestep_s / r.wall_s, "wall_s": r.wall_s,
                    "diff_deg": r.diff_deg_max, "measured_deg": r.rotation_deg_max,
                    "linear_momentum_max": r.linear_momentum_max, "angular_momentum_max": r.angular_momentum_max,
                    "ee_position_error_m_max": r.ee_position_error_m_max})
    return out


def _one(path: Path, planner: str, repeat: int, steps=()) -> dict:
    task = dataclasses.replace(load_spatial_task(path), planner=planner)
    plans, totals = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        plans.append(plan_spatial(task))
        totals.append(time.perf_counter() - t0)
    p = plans[-1]
    stages = {s: statistics.median(q.timings_s.get(s, 0.0) for q in plans) for s in STAGES}
    row = {"task": path.name, "planner": planner, "reason": p.reason, "plan_s": statistics.median(totals),
           "stages_s": stages, "pgrs_cells": int(p.pgrs.sum()) if p.pgrs is not None else None,
           "method": p.spaces_method, "predicted_deg": None, "measured_deg": None, "rtf": None}
    if p.trajectory is not None:
        r = execute(task.model_path, p.trajectory, integrator=task.sim.integrator, timestep_s=task.sim.timestep_s)
        row.update(predicted_deg=r.predicted_rotation_deg_max, measured_deg=r.rotation_deg_max,
                   diff_deg=r.diff_deg_max, rtf=r.steps * r.timestep_s / r.wall_s, run_wall_s=r.wall_s,
                   physics_step_us=_step_us(task), by_step=_at_steps(task, p.trajectory, steps, repeat))
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "spatial_tasks.json"))
    ap.add_argument("--steps", default="0.001,0.002,0.004", help="RK4 steps to run each plan at, s, comma-separated")
    args = ap.parse_args(argv)
    steps = tuple(float(x) for x in args.steps.split(",") if x.strip())
    load0 = os.getloadavg()[0]
    rows = [_one(path, planner, args.repeat, steps) for path in sorted((ROOT / "tasks" / "spatial").glob("*.toml"))
            for planner in ("attitude", "paper")]
    print(f"{'task':36s} {'planner':8s} {'plan s':>7s} " + " ".join(f"{s[:6]:>6s}" for s in STAGES)
          + f" {'PGRS':>6s} {'pred deg':>9s} {'meas deg':>9s} {'x real':>7s} {'phys x':>7s}  reason")
    for r in rows:
        f = lambda x, fmt: "-" if x is None else format(x, fmt)  # noqa: E731
        phys = None if r.get("physics_step_us") is None else 1e3 / r["physics_step_us"]
        print(f"{r['task']:36s} {r['planner']:8s} {r['plan_s']:7.2f} "
              + " ".join(f"{r['stages_s'][s]:6.2f}" for s in STAGES)
              + f" {f(r['pgrs_cells'], '6d'):>6s} {f(r['predicted_deg'], '9.4f'):>9s} {f(r['measured_deg'], '9.4f'):>9s}"
              f" {f(r['rtf'], '7.1f'):>7s} {f(phys, '7.1f'):>7s}  {r['reason']}")
    print(f"\n{'task':36s} {'planner':8s} {'step ms':>7s} {'x real':>7s} {'meas-pred deg':>13s} {'lin mom':>8s} "
          f"{'ang mom':>8s} {'EE err m':>8s}")
    for r in rows:
        for b in r.get("by_step") or []:
            print(f"{r['task']:36s} {r['planner']:8s} {b['timestep_s'] * 1e3:7g} {b['rtf']:7.1f} {b['diff_deg']:13.2e} "
                  f"{b['linear_momentum_max']:8.1e} {b['angular_momentum_max']:8.1e} {b['ee_position_error_m_max']:8.1e}")
    out = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "load_before": load0,
                       "load_after": os.getloadavg()[0]}, "repeat": args.repeat, "steps_s": steps, "rows": rows}
    Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    print(f"load average before {load0:.2f}, after {out['machine']['load_after']:.2f}; wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
