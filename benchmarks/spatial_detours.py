"""Experiment: how much can the shape of the end-effector's path change the base's rotation?

    python benchmarks/spatial_detours.py [--vias 40]

Why the spatial attitude-aware planner spends a null space instead of searching for other paths.
For a task of the suite with the attitude held, the straight path's peak base
rotation against those of one-via detours start -> v -> goal, the via points drawn around the
midpoint (normal, 0.25 m per axis; the attitude slerped by path length; each integrated with the
task's joint-rate rule, pinv; detours are not certified in the PGRS here: the question is only
whether any path shape would help). At these scales the rotation is nearly first order in the joint
displacement, which the start and the goal fix, so detours change it little. Prints a table and
writes benchmarks/spatial_detours.json.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from rsplan.spatial.path import integrate, segments_through
from rsplan.planners.spatial import attitude_figures, plan_spatial
from rsplan.tasks.spatial import load_spatial_task
from rsplan.core.errors import SingularityError

TASKS = ("spatial_6dof_reach.toml", "spatial_7dof_tight_limit.toml")
SPREAD_M = 0.25


def _slerp(qa, qb, s):
    from rsplan.core import rotation

    return rotation.mul(rotation.exp(s * rotation.log(rotation.mul(qb, rotation.conj(qa)))), qa)


def detours(name: str, vias: int, seed: int = 1) -> dict:
    task = dataclasses.replace(load_spatial_task(ROOT / "tasks" / "spatial" / name), planner="paper",
                               redundancy="pinv")
    p = plan_spatial(task)
    straight = p.predicted()["base_rotation_deg_max"]
    ps, pg, qs, qg = p.start_position, task.goal_position, p.start_ee_quat, task.goal_quat
    rng = np.random.default_rng(seed)
    peaks, singular = [], 0
    for _ in range(vias):
        v = (ps + pg) / 2 + rng.normal(size=3) * SPREAD_M
        la, lb = np.linalg.norm(v - ps), np.linalg.norm(pg - v)
        segs = segments_through(np.stack([ps, v, pg]), np.stack([qs, _slerp(qs, qg, la / (la + lb)), qg]),
                                task.segment_duration_s, task.interval_s)
        try:
            traj = integrate(p.chain, segs, task.start_joints, task.start_quat, task.interval_s, rtol=1e-8, atol=1e-10)
        except SingularityError:
            singular += 1
            continue
        peaks.append(attitude_figures(traj.quat)["base_rotation_deg_max"])
    return {"task": name, "joints": p.chain.n, "straight_length_m": float(np.linalg.norm(pg - ps)),
            "straight_peak_deg": straight, "vias": vias, "singular": singular, "best_peak_deg": min(peaks),
            "median_peak_deg": statistics.median(peaks), "lower_than_straight": sum(x < straight for x in peaks),
            "best_vs_straight": min(peaks) / straight, "limit_deg": float(np.degrees(task.rotation_limit))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vias", type=int, default=40)
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "spatial_detours.json"))
    args = ap.parse_args(argv)
    rows = [detours(t, args.vias) for t in TASKS]
    print(f"{'task':32s} {'straight deg':>12s} {'best detour':>11s} {'median':>8s} {'lower':>7s} {'singular':>8s}")
    for r in rows:
        print(f"{r['task']:32s} {r['straight_peak_deg']:12.4f} {r['best_peak_deg']:11.4f} {r['median_peak_deg']:8.4f} "
              f"{r['lower_than_straight']:3d}/{r['vias'] - r['singular']:<3d} {r['singular']:8d}")
    Path(args.json).write_text(json.dumps({"spread_m": SPREAD_M, "rows": rows}, indent=2) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
