"""Benchmark: where the published arms on a free-floating bus can reorient the bus with their joints
returning (rsplan.hold.spatial_brackets).

    python benchmarks/spatial_brackets.py [--samples 512] [--repeat 3]

The six arm models of tasks/arms/ (a UR5e, a Franka Panda, a KUKA iiwa 14, each on a 60 kg and a
500 kg bus; the chain read from one task per model, as the planner reads it), each over the same
``--samples`` quasi-random joint configurations inside its joint ranges: the vertical rank of the
curvature F_ij (depth 2) and with the depth-3 brackets, the share of samples where the curvature
alone falls short of rank 3, kappa = sigma_3(F) / sigma_1(A) (1/rad: the net base turn of a small
joint loop per unit of the swing the base makes along it) and sigma_3(F) (rad of base turn per
rad^2 of joint-loop area), the time of the whole map (median of ``--repeat``), and, once, the
time of the depth-3 brackets on every sample (the map computes them only where depth 2 falls
short of rank 3). Prints a markdown table and writes benchmarks/spatial_brackets.json.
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

import rsplan
from rsplan.hold import spatial_brackets as S
from rsplan.planners.spatial import load_task_model

JSON = ROOT / "benchmarks" / "spatial_brackets.json"
ARMS = ("ur5e", "panda", "iiwa14")
BUSES = ("bus60", "bus500")


def _task(arm: str, bus: str) -> Path:
    """One task of the model (all tasks of an arm and bus share the model file and its [robot])."""
    return ROOT / "tasks" / "arms" / f"{arm}_{bus}_reach30_held_5deg.toml"


def _one(arm: str, bus: str, samples: int, repeat: int) -> dict:
    task = _task(arm, bus)
    chain, _ = load_task_model(rsplan.load_task(task))
    S.spatial_bracket_map(chain, samples=8)  # warm up (imports, first calls)
    times, m = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        m = S.spatial_bracket_map(chain, samples=samples)
        times.append(time.perf_counter() - t)
    r = m.report()
    # the map computes depth 3 only where depth 2 falls short; here on every sample, once, to
    # show what the shortcut saves and that depth 3 keeps rank 3 there
    t = time.perf_counter()
    full3 = S.vertical_rank(chain, m.theta, depth=3, full=True)
    depth3_all_s = time.perf_counter() - t
    return {"arm": arm, "bus": bus, "task": str(task.relative_to(ROOT)), "joints": chain.n,
            "base_mass_kg": float(chain.masses[0]), "arm_mass_kg": float(chain.masses[1:].sum()),
            "depth3_computed": int((m.rank2 < S.VERTICAL).sum()), "time_s": float(np.median(times)),
            "depth3_all_samples": {"rank_min": int(full3.min()), "time_s": depth3_all_s},
            "summary": m.summary(), **r}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=S.SAMPLES)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    rows = [_one(arm, bus, args.samples, args.repeat) for arm in ARMS for bus in BUSES]
    out = {"machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine(),
                       "cpus": os.cpu_count()},
           "samples": args.samples, "repeat": args.repeat, "rank_rtol": S.RANK_RTOL, "rank_rtol_depth3": S.RANK_RTOL3,
           "fd_step_rad": S.FD_STEP, "models": {f"{r['arm']}_{r['bus']}": r for r in rows}}
    JSON.write_text(json.dumps(out, indent=1) + "\n")
    print("| arm | bus | joints | samples | depth-2 rank min/max | depth-2 rank < 3 | depth-3 rank min "
          "| kappa median /rad | kappa min /rad | sigma_3(F) median rad/rad^2 | time s | depth 3 on all s |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        k = r["kappa_per_rad"]
        print(f"| {r['arm']} | {r['bus']} | {r['joints']} | {r['samples']} | {r['rank2_min']}/{r['rank2_max']} "
              f"| {100 * r['rank2_deficient_share']:.1f} % | {r['rank3_min']} | {k['median']:.3g} | {k['min']:.3g} "
              f"| {r['sigma_rad_per_rad2']['median']:.3g} | {r['time_s']:.3f} | {r['depth3_all_samples']['time_s']:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
