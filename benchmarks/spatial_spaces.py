"""Benchmark: spatial representation spaces on a 48^3 grid of end-effector positions
(the goal: the spatial PGRS on a 48^3 grid within 5 s).

    python benchmarks/spatial_spaces.py [--cells 48] [--angle-deg 10] [--repeat 3]

Both spatial models, end-effector attitude fixed at the start keyframe's, base at the keyframe's
attitude: CRS(start), PGRS over the rotation ball (Eq. 20's filter on a start and a goal point, and
Eq. 21's intersection, timed together),
MRS and GRS over the SO(3) samples (with the practical ones among them). The 6-DOF uses the
exact wrist-shell test on the default ball; the 7-DOF the certified sampling, on a smaller ball
and fewer samples (each attitude costs a pass over all samples), with its miss rate against 4x
denser sampling. Prints a table and writes benchmarks/spatial_spaces.json (medians of N runs).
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

from rsplan.spatial import chain as sp
from rsplan.spatial import spaces as ss
from rsplan.spatial.kinds import spatial_kind_of
from rsplan.model.robot import load_mjmodel

CONFIGS = {"spatial_6dof": {"samples": None, "axes": 192, "levels": 6},
           "spatial_7dof": {"samples": 40_000, "axes": 16, "levels": 2}}


def _start(name):
    model = load_mjmodel(ROOT / "mjcf" / f"{name}.xml")
    chain = sp.spatial_chain_from_mjmodel(model)
    qpos = np.array(model.key("start").qpos)
    quat, theta = qpos[3:7], qpos[7:]
    f = sp.frames(chain, theta, quat)
    return chain, quat, f.ee_pos, f.ee_rot


def _timed(fn, repeat):
    out, times = None, []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, float(np.median(times))


def _one(name, cfg, args) -> dict:
    chain, quat, p0, R_ee = _start(name)
    grid = ss.workspace_grid(chain, quat, cells=args.cells)
    reach = spatial_kind_of(chain).reach(chain, R_ee, samples=cfg["samples"] or 1)
    ball = ss.rotation_ball(quat, np.radians(args.angle_deg), axes=cfg["axes"], levels=cfg["levels"])
    full = ss.so3_samples()
    goal = p0 + np.array([0.3, -0.2, 0.2])
    pts = np.stack([p0, goal])
    crs, t_crs = _timed(lambda: reach.crs(grid, quat), args.repeat)
    (pgrs, prac, dropped), t_pgrs = _timed(lambda: ss.pgrs_of(reach, grid, ball, pts), args.repeat)
    fq = np.concatenate([full.quats, prac])
    (mrs, grs), t_full = _timed(lambda: reach.union_intersection(grid, fq), 1)
    row = {"method": reach.method, "cells": args.cells, "grid_side_m": grid.size[0], "samples": cfg["samples"],
           "ball_deg": args.angle_deg, "ball_samples": len(ball.quats), "ball_margin_deg": float(np.degrees(ball.margin_rad)),
           "practical_kept": len(prac), "practical_dropped": dropped, "so3_samples": len(fq),
           "so3_margin_deg": float(np.degrees(full.margin_rad)),
           "crs_cells": int(crs.sum()), "pgrs_cells": int(pgrs.sum()), "mrs_cells": int(mrs.sum()), "grs_cells": int(grs.sum()),
           "crs_s": t_crs, "pgrs_s": t_pgrs, "mrs_grs_s": t_full}
    if reach.method == "exact":
        row["band_cells"] = int(reach.band(grid, quat).sum())
        row["wrist_offset_mm"] = reach.shell.offset_m * 1e3
    else:
        mr = ss.miss_rate(chain, grid, quat, R_ee, cfg["samples"], 4 * cfg["samples"])
        row["miss_rate"] = {"samples": mr.samples, "dense": mr.dense, "cells": mr.cells, "dense_cells": mr.dense_cells,
                            "missed": mr.missed, "rate": mr.rate}
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=48)
    ap.add_argument("--angle-deg", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    out = {"machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine(),
                       "cpus": os.cpu_count()}, "repeat": args.repeat, "models": {}}
    print(f"{'model':14s} {'method':9s} {'CRS':>7s} {'PGRS':>7s} {'MRS':>7s} {'GRS':>6s} {'ball':>5s} {'margin':>7s} "
          f"{'CRS s':>7s} {'PGRS s':>7s} {'MRS/GRS s':>9s}  notes")
    for name, cfg in CONFIGS.items():
        r = _one(name, cfg, args)
        out["models"][name] = r
        note = (f"band {r['band_cells']} cells ({r['wrist_offset_mm']:.2f} mm wrist offset)" if r["method"] == "exact"
                else f"{r['samples']} samples, miss rate {r['miss_rate']['rate']:.1%} vs {r['miss_rate']['dense']}")
        print(f"{name:14s} {r['method']:9s} {r['crs_cells']:7d} {r['pgrs_cells']:7d} {r['mrs_cells']:7d} {r['grs_cells']:6d} "
              f"{r['ball_samples']:5d} {r['ball_margin_deg']:6.2f}d {r['crs_s']:7.3f} {r['pgrs_s']:7.2f} "
              f"{r['mrs_grs_s']:9.2f}  {note}")
    (ROOT / "benchmarks" / "spatial_spaces.json").write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
