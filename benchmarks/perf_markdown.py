"""Print the Performance section of docs/performance.md from benchmarks/results.json (python benchmarks/run.py)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results.json"


def ms(x):
    return f"{x * 1e3:.1f} ms"


def section(r: dict) -> str:
    st, m = r["stages"], r["machine"]

    def row(name, label, goal=""):
        s = st[name]
        return f"| {label} | {ms(s['median_s'])} | {ms(s['min_s'])}–{ms(s['max_s'])} | {goal} |"

    def met(name, goal_s):
        return "met" if st[name]["median_s"] <= goal_s else "MISSED"

    rec = st["rsplan_run_process"]["median_s"] - st["rsplan_run_process_no_record"]["median_s"]
    frac = rec / st["rsplan_run_process"]["median_s"]
    mj = st["mujoco_run"]
    lines = [
        "## Performance", "",
        "`python benchmarks/run.py` (about 4 minutes) prints the tables and writes `benchmarks/results.json`;",
        "`python benchmarks/perf_markdown.py` turns that file into this section. Last run:",
        f"{m.get('cpu_model', '?')}, {m['cpus']} cores, Python {m['python']}, numpy {m['numpy']}, "
        f"scipy {m['scipy']}, mujoco {m['mujoco']}; median of {r['repeat']} runs and the min–max spread, "
        "on the embedded paper task.", "",
        "| stage | median | spread | goal |", "|---|---|---|---|",
        row("model_load", "model load (MJCF → VM)"),
        row("crs_stack", f"CRS for every Ψ0 step ({st['crs_stack']['attitudes']} attitudes, every candidate cell)",
            f"≤ 200 ms: {met('crs_stack', 0.2)}"),
        row("mrs_grs", "MRS and GRS (per-cell early exit)"),
        row("pgrs", f"PGRS (80³ cells, {st['pgrs']['attitudes']} attitudes)", f"≤ 20 ms: {met('pgrs', 0.02)}"),
        row("astar", f"A* (both legs, {st['astar']['expanded']} cells expanded)",
            f"≤ 20 ms: {met('astar', 0.02)} (the paper: 213.5 ms)"),
        row("segments", "segments and the continuous check"),
        row("timing_integration", "timing and integration of θ(t), Ψ0(t)"),
        row("plan_total", "whole plan (incl. the Step 3 cross-check)"),
        f"| MuJoCo run (40 s at 1 ms, RK4, controller) | {ms(mj['median_s'])} | {ms(mj['min_s'])}–{ms(mj['max_s'])} "
        f"| ≥ 40× real time: {mj['real_time_factor']:.0f}×, {'met' if mj['real_time_factor'] >= 40 else 'MISSED'} |",
        row("recordings", "recordings, in process (MCAP + RRD)"),
        row("rsplan_run_process", "`rsplan run`, whole process, recordings on",
            f"≤ 3 s: {met('rsplan_run_process', 3.0)}"),
        row("rsplan_run_process_no_record", "`rsplan run --no-record`, whole process"), "",
        f"Recording costs {rec * 1e3:.0f} ms of the {st['rsplan_run_process']['median_s']:.2f} s run "
        f"({frac * 100:.0f} %, goal < 20 %): the `.rrd` is written by a helper process that imports Rerun",
        "while the task is planned and simulated.", "",
        "The paper's rasterization (Step 3: joint space sampled uniformly, poses binned with Eq. 26)",
        "against exact membership at cell centres, CRS(0°), in the same run:", "",
        "| method | poses | time | × exact | cells missed | cells added |", "|---|---|---|---|---|---|",
        f"| exact, closed form | – | {ms(r['baseline']['exact']['median_s'])} | 1 | – | – |",
    ]
    for b in r["baseline"]["sampled"]:
        lines.append(f"| Step 3, {b['samples_per_joint']} per joint | {b['poses']} | {ms(b['median_s'])} | "
                     f"{b['time_ratio_vs_exact']:.0f} | {b['missed']} ({100 * b['missed_ratio']:.1f} %) | "
                     f"{b['added']} ({100 * b['added_ratio']:.1f} %) |")
    lines += ["",
              "From 80 samples per joint the sampling misses no cell of the exact CRS, but it always adds",
              "cells: those that contain a reachable pose away from their centre (the paper's own rule).", "",
              "Scaling (MRS + GRS + PGRS, `spaces`):", "", "| size | time |", "|---|---|"]
    sc = r["scaling"]
    lines += [f"| grid {g['cells'][0]}³ = {g['total']} cells | {ms(g['median_s'])} |" for g in sc["grid"]]
    lines += [f"| Ψ0 step {g['base_step_deg']}° ({g['attitudes']} attitudes) | {ms(g['median_s'])} |"
              for g in sc["base_step"]]
    lines += [f"| {g['links']}-link chain (benchmarks/chains.py) | {ms(g['median_s'])} |" for g in sc["chain"]]
    lines += [f"| MuJoCo run, {g['sim_time_s']:.0f} s simulated | {ms(g['median_s'])} "
              f"({g['real_time_factor']:.0f}× real time) |" for g in sc["duration"]]
    ge = r["growth_exponents"]
    lines += ["",
              f"Growth (time ∝ size^k): linear in cells (k = {ge['grid']:.2f}); sublinear in the number of Ψ0 steps "
              f"(k = {ge['base_step']:.2f}: a cell leaves the running intersection at its first miss and the union "
              f"at its first hit); with chain length (k = {ge['chain']:.2f} in links) it follows the cells the longer "
              "reach covers and how many of them stay in GRS, for which the intersection cannot exit early "
              "(3 links: 159 k candidate cells, 33 k in GRS; 8 links: 461 k and 457 k), while the membership "
              f"test itself does not depend on n; linear in simulated time (k = {ge['duration']:.2f}).", ""]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else RESULTS
    sys.stdout.write(section(json.loads(path.read_text())))
