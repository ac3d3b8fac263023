"""Benchmark: the clearance of every suite task's planned path, as if all of the model's geoms
collided.

    python benchmarks/clearance.py [--step 0.05] [--json benchmarks/clearance.json]

For each task of tasks/*.toml and tasks/spatial/*.toml: plan it (``rsplan.plan``, the task's own
planner), sample the plan's trajectory every ``--step`` s (joint angles and the predicted base
attitude; the system's centre of mass at the origin, as the sim starts a run), and measure every
pair of the model's geoms that MuJoCo would test if every geom had contype = conaffinity = 1
(rsplan.model.collision.all_colliding: the parent-child filter and <exclude> kept), with
``mj_geomDistance``. The models in mjcf/ switch contacts off, so nothing here is a collision the
sim would see today: it is what the planner would have to avoid once the geometry is declared.

Per task: the smallest clearance, its pair and time, the time spans where a pair is inside
another (distance < 0), the pairs inside at every sample (overlapping by construction), the
largest motion bound of one step over all pairs (what sampling at this step costs in margin,
rsplan.model.collision.MotionBound), whether the sampled path is certified at a zero margin, and
a check of the bound: between consecutive samples where a pair is apart, its distance changes by
no more than the bound (``bound_violations`` must be 0). Prints a table and writes
benchmarks/clearance.json.
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import mujoco

import rsplan
from rsplan.core import rotation
from rsplan.core.errors import RsplanError
from rsplan.model import collision as C

DISTMAX_M = 20.0  # larger than any model here: no distance is capped


def _samples(plan, step_s: float):
    """(t (k,), theta (k, n), base quaternions (k, 4)) along the plan's trajectory."""
    traj = plan.trajectory
    T = float(traj.duration_s)
    t = np.unique(np.append(np.arange(0.0, T, step_s), T))
    if plan.pipeline == "spatial":
        theta, quat = traj.state(t)
    else:
        theta, _, psi = traj.evaluate(t)
        quat = rotation.from_yaw(psi)
    return t, theta, quat


def _spans(t, inside) -> list[list[float]]:
    """[[t_first, t_last], ...] of the runs where ``inside`` holds, s."""
    out, start = [], None
    for k, flag in enumerate(inside):
        if flag and start is None:
            start = k
        if start is not None and (not flag or k == len(inside) - 1):
            end = k if flag else k - 1
            out.append([round(float(t[start]), 3), round(float(t[end]), 3)])
            start = None
    return out


def measure(path: Path, step_s: float) -> dict:
    """One task's row (see the module docstring)."""
    rel = str(path.relative_to(ROOT))
    try:
        task = rsplan.load_task(path)
        t0 = time.perf_counter()
        plan = rsplan.plan(task)
        plan_s = time.perf_counter() - t0
    except RsplanError as exc:
        return {"task": rel, "status": f"error: {exc}"}
    row = {"task": rel, "name": task.name, "pipeline": plan.pipeline, "planner": plan.task.planner,
           "plan_s": round(plan_s, 3), "realizable": bool(plan.realizable), "reason": plan.reason}
    if plan.trajectory is None:
        row["status"] = "no path"
        return row
    chain = plan.kin.chain if plan.pipeline == "planar" else plan.chain
    model = C.all_colliding(plan.robot.model)
    pairs = C.collision_pairs(model)
    t, theta, quat = _samples(plan, step_s)
    qpos = C.chain_qpos(model, chain.body_names, theta, quat)
    t1 = time.perf_counter()
    d = C.clearances(model, pairs, qpos, DISTMAX_M)
    row["clearance_s"] = round(time.perf_counter() - t1, 4)
    motion = C.motion_bound(model, chain.body_names, pairs)
    bounds = motion.bound(qpos[:-1], qpos[1:])
    k, j = np.unravel_index(int(np.argmin(d)), d.shape)
    row.update(status="path", duration_s=round(float(t[-1]), 3), samples=len(t), pairs=[p.label for p in pairs],
               min_clearance_m=round(float(d[k, j]), 4), pair=pairs[j].label, t_s=round(float(t[k]), 3),
               per_pair={p.label: {"min_m": round(float(d[:, i].min()), 4),
                                   "t_s": round(float(t[int(np.argmin(d[:, i]))]), 3)}
                         for i, p in enumerate(pairs)},
               inside={p.label: _spans(t, d[:, i] < 0.0) for i, p in enumerate(pairs) if np.any(d[:, i] < 0.0)},
               bound_step_max_m=round(float(bounds.max()), 4),
               certified_at_zero=bool(C.certify(d, bounds, 0.0).certified))
    # a check of the bound on the suite's own geometry: the distance is a function of the
    # configuration, so between two samples apart it changes by at most their bound
    apart = (d[:-1] > 0) & (d[1:] > 0)
    row["bound_checked"] = int(apart.sum())
    row["bound_violations"] = int((apart & (np.abs(d[1:] - d[:-1]) > bounds + 1e-9)).sum())
    # pairs inside at every sample overlap by construction (a wrist's capsules meeting at its
    # centre): <exclude> candidates, reported apart so they do not hide the path's own figure
    always = [i for i in range(len(pairs)) if np.all(d[:, i] < 0.0)]
    row["always_inside"] = [pairs[i].label for i in always]
    rest = [i for i in range(len(pairs)) if i not in always]
    if rest:
        k, i = np.unravel_index(int(np.argmin(d[:, rest])), (len(t), len(rest)))
        row["others"] = {"min_clearance_m": round(float(d[k, rest[i]]), 4), "pair": pairs[rest[i]].label,
                         "t_s": round(float(t[k]), 3)}
    return row


def _table(rows) -> str:
    lines = [f"{'task':44s} {'min m':>7s}  {'pair':36s} {'t s':>6s}  {'step bound m':>12s}  inside (s)"]
    for r in rows:
        name = r["task"].removeprefix("tasks/").removesuffix(".toml")
        if r.get("status") != "path":
            lines.append(f"{name:44s} {'':7s}  {r.get('status', '')}")
            continue
        inside = "; ".join(f"{k}: " + ", ".join(f"{a:g}-{b:g}" for a, b in v) for k, v in r["inside"].items()
                           if k not in r["always_inside"])
        lines.append(f"{name:44s} {r['min_clearance_m']:7.3f}  {r['pair']:36s} {r['t_s']:6.2f}  "
                     f"{r['bound_step_max_m']:12.4f}  {inside or '-'}")
        if r["always_inside"]:
            o = r.get("others")
            tail = f"; the others' least {o['min_clearance_m']:.3f} m, {o['pair']} at {o['t_s']:g} s" if o else ""
            lines.append(f"{'':44s}   inside at every sample: {', '.join(r['always_inside'])}{tail}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--step", type=float, default=0.05, help="sampling step along each trajectory, s")
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "clearance.json"))
    args = ap.parse_args(argv)
    paths = sorted((ROOT / "tasks").glob("*.toml")) + sorted((ROOT / "tasks" / "spatial").glob("*.toml"))
    t0 = time.perf_counter()
    rows = []
    for p in paths:
        rows.append(measure(p, args.step))
        print(f"  {p.relative_to(ROOT)}: {rows[-1].get('status')}", file=sys.stderr)
    print(_table(rows))
    out = {"machine": {"platform": platform.platform(), "python": platform.python_version(),
                       "mujoco": mujoco.__version__},
           "step_s": args.step, "distmax_m": DISTMAX_M, "wall_s": round(time.perf_counter() - t0, 1),
           "geometry": "every geom with contype = conaffinity = 1, MuJoCo's parent-child filter kept",
           "tasks": rows}
    Path(args.json).write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {args.json} ({out['wall_s']} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
