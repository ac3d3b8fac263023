"""Benchmarks: each stage of the paper task, the paper's rasterization side by side, scaling.

    python benchmarks/run.py [--repeat N] [--quick]

Prints a table and writes benchmarks/results.json with the machine, library versions, the
median of several runs and the min-max spread. Speed is measured here, never asserted in tests.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from rsplan.planar.attitude import annulus
from rsplan.tasks.examples import PAPER_MODEL, paper_task
from rsplan.planar.kinds import make_kinematics
from rsplan.model.robot import load_mjmodel
from rsplan.planar.chain import chain_from_mjmodel
from rsplan.planners.planar import plan
from rsplan.planar.trajectory import timed_trajectory
from rsplan.planar.search import fewest_segments, psi_scale, search_leg
from rsplan.planar.spaces import cell_wrists, crs, crs_sampled, crs_stack_candidates, spaces, union_intersection

GOALS = {  # stage -> goal in seconds, or real-time factor for the sim
    "crs_stack": 0.2,
    "pgrs": 0.02,
    "astar": 0.02,
    "rsplan_run_process": 3.0,
}


def timed(fn, repeat):
    """Run fn ``repeat`` times; return (stats, last result). stats: median/min/max seconds."""
    ts, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return {"median_s": float(np.median(ts)), "min_s": float(np.min(ts)), "max_s": float(np.max(ts)),
            "runs": repeat}, out


def machine():
    import mujoco
    import scipy

    info = {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(), "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "mujoco": mujoco.__version__}
    try:
        import rerun

        info["rerun_sdk"] = rerun.__version__
    except Exception:
        pass
    try:
        import mcap

        info["mcap"] = getattr(mcap, "__version__", "?")
    except Exception:
        pass
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    info["cpu_model"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return info


def stages(repeat):
    """Each stage of the embedded paper task, timed on its own."""
    task = paper_task()
    out = {}
    out["model_load"], chain = timed(lambda: chain_from_mjmodel(load_mjmodel(PAPER_MODEL)), repeat)
    kin = make_kinematics(chain)
    an = annulus(kin)
    grid = task.grid
    p = plan(task)
    practical = p.practical
    full = grid.base_attitudes()
    prac = grid.base_attitudes(*practical)
    def stack():
        return crs_stack_candidates(cell_wrists(grid, an), an, full)

    out["crs_stack"], _ = timed(stack, repeat)
    out["crs_stack"].update(attitudes=int(len(full)), note="CRS(Psi0) on every candidate cell, every step")
    out["mrs_grs"], _ = timed(lambda: union_intersection(cell_wrists(grid, an), an, full), repeat)
    out["mrs_grs"].update(attitudes=int(len(full)), note="union/intersection with early exit per cell")
    out["pgrs"], _ = timed(lambda: union_intersection(cell_wrists(grid, an), an, prac, union=False), repeat)
    out["pgrs"]["attitudes"] = int(len(prac))
    out["spaces_all"], sp = timed(lambda: spaces(grid, an, practical), repeat)
    free = sp.pgrs
    stops = [p.start_pose, *task.via, p.goal_pose]

    def astar_all():
        return [search_leg(grid, free, an, a, b, practical) for a, b in zip(stops[:-1], stops[1:])]

    out["astar"], legs = timed(astar_all, repeat)
    out["astar"]["legs"] = len(legs)
    out["astar"]["expanded"] = int(sum(l.expanded for l in legs))
    rho = psi_scale(grid)
    out["segments"], _ = timed(lambda: [fewest_segments(an, l.points, practical, rho) for l in legs], repeat)
    out["timing_integration"], traj = timed(lambda: timed_trajectory(kin, p.waypoints, task.timing, task.start_joints, task.start_base_attitude), repeat)
    out["plan_total"], _ = timed(lambda: plan(task), repeat)
    try:
        from sim.physics.execute import simulate

        st, res = timed(lambda: simulate(p), repeat)
        st["sim_time_s"] = float(res.t[-1])
        st["real_time_factor"] = float(res.t[-1] / st["median_s"])
        st["steps"] = int(res.steps)
        out["mujoco_run"] = st
        try:
            from sim.recording.record import record_run

            with tempfile.TemporaryDirectory() as d:
                from rsplan.reports.planar import plan_report

                report = plan_report(p)
                out["recordings"], _ = timed(lambda: record_run(p, res, report, d), repeat)
        except ImportError:
            pass
    except ImportError:
        pass
    return out, p


def process_run(repeat):
    """The whole `rsplan run` of the paper task, as a process, recordings included."""
    exe = Path(sys.executable).parent / "rsplan"
    cmd = [str(exe) if exe.exists() else "rsplan", "run"]
    with tempfile.TemporaryDirectory() as d:
        def go():
            r = subprocess.run(cmd + ["--out", d], capture_output=True, text=True)
            if r.returncode != 0:
                raise RuntimeError(f"rsplan run exited {r.returncode}: {r.stderr.strip()[-300:]}")
        st, _ = timed(go, repeat)
        def go_norec():
            subprocess.run(cmd + ["--out", d, "--no-record"], capture_output=True, text=True, check=True)
        st2, _ = timed(go_norec, repeat)
    return st, st2


def baseline(repeat, densities):
    """Exact membership against the paper's Step 3 (joint-space sampling binned into cells)."""
    task = paper_task()
    kin = make_kinematics(chain_from_mjmodel(load_mjmodel(PAPER_MODEL)))
    an = annulus(kin)
    grid = task.grid
    psi0 = 0.0
    ex_st, exact = timed(lambda: crs(grid, an, psi0), repeat)
    rows = []
    for spj in densities:
        st, sampled = timed(lambda: crs_sampled(grid, kin, psi0, spj), max(1, repeat // 2))
        missed = int((exact & ~sampled).sum())
        added = int((sampled & ~exact).sum())
        rows.append({"samples_per_joint": spj, "poses": spj ** kin.n, **st,
                     "time_ratio_vs_exact": st["median_s"] / ex_st["median_s"],
                     "cells": int(sampled.sum()), "missed": missed, "added": added,
                     "missed_ratio": missed / int(exact.sum()), "added_ratio": added / int(exact.sum())})
    return {"exact": {**ex_st, "cells": int(exact.sum())}, "sampled": rows}


def scaling(repeat, quick):
    task = paper_task()
    kin = make_kinematics(chain_from_mjmodel(load_mjmodel(PAPER_MODEL)))
    an = annulus(kin)
    out = {"grid": [], "base_step": [], "chain": [], "duration": []}
    prac = (np.radians(-20), np.radians(20))
    for c in ((40, 40, 40), (80, 80, 80)) + (() if quick else ((160, 160, 160),)):
        g = dataclasses.replace(task.grid, cells=c)
        st, _ = timed(lambda: spaces(g, an, prac), max(1, repeat // 2))
        out["grid"].append({"cells": list(c), "total": int(np.prod(c)), **st})
    for step in (2.0, 1.0, 0.5):
        g = dataclasses.replace(task.grid, base_step=np.radians(step))
        st, _ = timed(lambda: spaces(g, an, prac), max(1, repeat // 2))
        out["base_step"].append({"base_step_deg": step, "attitudes": int(len(g.base_attitudes())), **st})
    from chains import chain_mjcf

    import mujoco

    for n in (3, 5, 8):
        ch = chain_from_mjmodel(mujoco.MjModel.from_xml_string(chain_mjcf(n)))
        a = annulus(make_kinematics(ch))
        st, _ = timed(lambda: spaces(task.grid, a, prac), max(1, repeat // 2))
        out["chain"].append({"links": n, **st})
    try:
        from sim.physics.execute import simulate

        for seg in (5.0, 20.0) + (() if quick else (80.0,)):
            t2 = dataclasses.replace(task, timing=dataclasses.replace(task.timing, segment_duration_s=seg))
            p = plan(t2, with_cross_check=False)
            st, res = timed(lambda: simulate(p), max(1, repeat // 2))
            out["duration"].append({"sim_time_s": float(res.t[-1]), **st,
                                    "real_time_factor": float(res.t[-1] / st["median_s"])})
    except ImportError:
        pass
    return out


def growth(xs, ys):
    """Exponent k of y ~ x^k fitted over the points (log-log least squares)."""
    xs, ys = np.log(np.asarray(xs, float)), np.log(np.asarray(ys, float))
    return float(np.polyfit(xs, ys, 1)[0])


def fmt_ms(s):
    return f"{s * 1e3:9.2f} ms"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--quick", action="store_true", help="fewer repeats, skip the largest sizes")
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results.json"))
    args = ap.parse_args(argv)
    repeat = 3 if args.quick else args.repeat
    results = {"machine": machine(), "repeat": repeat}
    st, p = stages(repeat)
    results["stages"] = st
    try:
        results["stages"]["rsplan_run_process"], results["stages"]["rsplan_run_process_no_record"] = \
            process_run(max(1, repeat // 2))
    except (RuntimeError, FileNotFoundError, subprocess.CalledProcessError) as exc:
        results["stages"]["rsplan_run_process"] = {"error": str(exc)}
    results["baseline"] = baseline(repeat, (20, 40, 80) if args.quick else (20, 40, 80, 120))
    results["scaling"] = sc = scaling(repeat, args.quick)
    gr = {}
    if len(sc["grid"]) > 1:
        gr["grid"] = growth([r["total"] for r in sc["grid"]], [r["median_s"] for r in sc["grid"]])
    gr["base_step"] = growth([r["attitudes"] for r in sc["base_step"]], [r["median_s"] for r in sc["base_step"]])
    gr["chain"] = growth([r["links"] for r in sc["chain"]], [r["median_s"] for r in sc["chain"]])
    if len(sc["duration"]) > 1:
        gr["duration"] = growth([r["sim_time_s"] for r in sc["duration"]], [r["median_s"] for r in sc["duration"]])
    results["growth_exponents"] = gr

    print(f"machine: {results['machine'].get('cpu_model', results['machine']['processor'])}, "
          f"{results['machine']['cpus']} cpus; median of {repeat} runs [min-max]")
    print(f"{'stage':34s} {'median':>12s} {'spread':>22s}  goal")
    for name, s in st.items():
        if "median_s" not in s:
            print(f"{name:34s} {s}")
            continue
        goal = GOALS.get(name)
        gtxt = ""
        if goal is not None:
            gtxt = f"<= {goal * 1e3:.0f} ms: {'met' if s['median_s'] <= goal else 'MISSED'}"
        if name == "mujoco_run":
            rtf = s["real_time_factor"]
            gtxt = f">= 40x real time: {rtf:.0f}x {'met' if rtf >= 40 else 'MISSED'}"
        print(f"{name:34s} {fmt_ms(s['median_s'])} [{s['min_s'] * 1e3:8.2f}-{s['max_s'] * 1e3:8.2f} ms]  {gtxt}")
    b = results["baseline"]
    print(f"\nexact CRS(0) membership: {fmt_ms(b['exact']['median_s'])}, {b['exact']['cells']} cells")
    print(f"{'Step 3 sampling':18s} {'poses':>9s} {'time':>12s} {'x exact':>8s} {'missed':>7s} {'added':>7s}")
    for r in b["sampled"]:
        print(f"{r['samples_per_joint']:>4d} per joint     {r['poses']:9d} {fmt_ms(r['median_s'])} "
              f"{r['time_ratio_vs_exact']:7.0f}x {r['missed']:7d} {r['added']:7d}")
    print("\nscaling (spaces: MRS + GRS + PGRS)")
    for r in sc["grid"]:
        print(f"  grid {r['total']:8d} cells  {fmt_ms(r['median_s'])}")
    for r in sc["base_step"]:
        print(f"  base step {r['base_step_deg']:.1f} deg ({r['attitudes']} attitudes) {fmt_ms(r['median_s'])}")
    for r in sc["chain"]:
        print(f"  {r['links']} links  {fmt_ms(r['median_s'])}")
    for r in sc["duration"]:
        print(f"  sim {r['sim_time_s']:.0f} s  {fmt_ms(r['median_s'])}  ({r['real_time_factor']:.0f}x real time)")
    print("  growth exponents (time ~ size^k): " + ", ".join(f"{k} {v:.2f}" for k, v in gr.items()))
    Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()
