"""The measured figures of docs/*.md, written between a ``<!-- figures:NAME -->`` line and a
``<!-- /figures:NAME -->`` line by the block NAME's own renderer, so that no table is typed by hand.

    python docs/figures.py                  # every block: runs the suites, rewrites the docs
    python docs/figures.py --check          # exit 1 and name each stale block, writing nothing
    python docs/figures.py --only suite,paper_run [--suite-out DIR] [--spatial-out DIR]

Three sources:

- ``bench``: the benchmarks' committed JSON files (benchmarks/*.json, docs/bench_tables.py); a
  benchmark script rewrites its JSON, this script the tables;
- ``suite``: fresh runs of the planar suite (``rsplan verify tasks``) and the spatial suite
  (``rsplan verify tasks/spatial``), their rows and run reports; ``--suite-out`` and
  ``--spatial-out`` read a verify run's output folder instead of running one;
- ``plan``: planning and MuJoCo runs of the paper task (the reproduction of its figures, what its
  recordings hold).

Only figures that do not depend on the machine's speed come from the suites and the plans
(verdicts, peaks, lengths, errors); times come from the benchmarks' JSON. tests/unit/test_docs.py
checks the ``bench`` blocks, tests/e2e/test_verify.py the ``suite`` blocks against the suite it
runs, and tests/e2e/test_paper_example.py the ``plan`` blocks.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
BLOCK = re.compile(r"^<!-- figures:([a-z0-9_]+) -->\n(.*?)^<!-- /figures:\1 -->$", re.M | re.S)
DASH = "–"


def _deg(x, digits=4):
    return DASH if x is None else f"{x:.{digits}f}°"


def _g(x, digits=2):
    return DASH if x is None else f"{x:.{digits}g}".replace("e-0", "e-").replace("e+0", "e+")


class Sources:
    """Where the blocks' figures come from: the suites' verify folders (run on first use when not
    given) and the paper task's plan and run."""

    def __init__(self, suite_out: Path | None = None, spatial_out: Path | None = None):
        self._dirs = {"tasks": suite_out, "tasks/spatial": spatial_out}
        self._tmp = None
        self._paper = None

    def suite_dir(self, suite: str) -> Path:
        if self._dirs[suite] is None:
            from sim.campaign.verify import verify

            if self._tmp is None:
                self._tmp = tempfile.TemporaryDirectory(prefix="rsplan-figures-")
            out = Path(self._tmp.name) / suite.replace("/", "_")
            rows, _ = verify(ROOT / suite, out, echo=lambda *_: None, workers=None)
            (out / "verify.json").write_text(json.dumps({"rows": rows}), encoding="utf-8")
            self._dirs[suite] = out
        return Path(self._dirs[suite])

    def rows(self, suite: str) -> list[dict]:
        return json.loads((self.suite_dir(suite) / "verify.json").read_text(encoding="utf-8"))["rows"]

    def report(self, suite: str, name: str) -> dict:
        return json.loads((self.suite_dir(suite) / name).read_text(encoding="utf-8"))

    def close(self):
        if self._tmp is not None:
            self._tmp.cleanup()


# --- suite blocks ---------------------------------------------------------------------------------


def suite_table(src: Sources) -> str:
    """The planar suite, one row per task and planner (verify's rows, without times)."""
    out = ["| task | planner | expected | verdict | predicted peak \\|Ψ0\\| | measured peak \\|Ψ0\\| | path length | "
           "segments |", "|---|---|---|---|---|---|---|---|"]
    for r in src.rows("tasks"):
        verdict = r["verdict"] + ("" if r["verdict"] != "unrealizable" else f" ({r['reason']})")
        length = DASH if r["path_length_m"] is None else f"{r['path_length_m']:.4f} m"
        out.append(f"| {r['task']} | {r['planner']} | {r['expected']} | {verdict} | {_deg(r['predicted_peak_deg'])} | "
                   f"{_deg(r['measured_peak_deg'])} | {length} | {r['segments']} |")
    return "\n".join(out)


def _report_of(src: Sources, suite: str, row: dict) -> dict:
    return src.report(suite, Path(row["report"]).name)


def spatial_suite_table(src: Sources) -> str:
    """The spatial suite: verdicts, the peak base rotation predicted and measured, measured -
    predicted, the momenta and the end-effector error of each run."""
    out = ["| task | planner | verdict | predicted peak rotation | measured peak rotation | measured − predicted | "
           "momentum max (lin, ang) | EE error |", "|---|---|---|---|---|---|---|---|"]
    for r in src.rows("tasks/spatial"):
        rep = _report_of(src, "tasks/spatial", r)
        m = rep.get("measured")
        verdict = r["verdict"] + (f" ({r['reason']})" if r["verdict"] == "unrealizable" else "")
        if m:
            cells = (f"{_deg(r['predicted_peak_deg'], 6)} | {_deg(r['measured_peak_deg'], 6)} | "
                     f"{_g(m['base_rotation_diff_from_predicted_deg_max'])}° | "
                     f"{_g(m['linear_momentum_max'])}, {_g(m['angular_momentum_max'])} | "
                     f"{_g(m['ee_position_error_m_max'])} m")
        else:
            cells = " | ".join([DASH] * 5)
        out.append(f"| {r['task'].removesuffix('.toml')} | {r['planner']} | {verdict} | {cells} |")
    return "\n".join(out)


HOLD_TASKS = ("paper_3dof_hold.toml", "paper_3dof_hold_exact.toml", "paper_3dof_reorient.toml",
              "servicer_5dof_hold.toml", "reorient_outside_limit.toml")


def hold_runs_table(src: Sources) -> str:
    """The hold planner's paths in MuJoCo (the planar suite's runs of the hold tasks with the
    task's own planner)."""
    out = ["| task | path | measured Ψ0 | diff from prediction | max \\|P\\|, \\|L\\| | final errors |",
           "|---|---|---|---|---|---|"]
    own = {r["task"]: r for r in src.rows("tasks") if r["planner"] == "attitude"}
    for name in HOLD_TASKS:
        r = own[name]
        rep = _report_of(src, "tasks", r)
        if not rep["realizable"]:
            out.append(f"| `{name.removesuffix('.toml')}` | {DASH} | {DASH} | {DASH} | {DASH} | "
                       f"{rep['reason']} ({rep['reason_kind']}, exit 3) |")
            continue
        m, path = rep["measured"], rep["path"]
        seg = path["segments"][0]
        ba = m["base_attitude_deg"]
        fin = m["final"]
        goal = rep["goal"].get("base_attitude_deg")
        base = "" if goal is None else f", base {_g(abs(fin['base_attitude_deg'] - goal))}° off {goal:+g}°"
        out.append(f"| `{name.removesuffix('.toml')}` | hold, "
                   f"{path['duration_s']:.2f} s, EE {seg['d_linear_m']:.2f} m | [{ba['min']:.4f}°, {ba['max']:.4f}°] | "
                   f"{_g(m['diff_from_predicted_deg_max'])}° | {_g(m['linear_momentum_max'])}, "
                   f"{_g(m['angular_momentum_max'])} | {_g(fin['ee_position_error_m'])} m{base} |")
    return "\n".join(out)


def redundancy_table(src: Sources) -> str:
    """Peak base deflection measured in MuJoCo on the straight reaches, pseudo-inverse against
    the null-space term that cancels the base rotation."""
    own = {r["task"]: r for r in src.rows("tasks") if r["planner"] == "attitude"}
    out = ["| model | pseudo-inverse | min_base_rotation | saved |", "|---|---|---|---|"]
    for model, pinv, quiet in (("4-DOF", "ffsm_4dof_reach.toml", "ffsm_4dof_min_base_rotation.toml"),
                               ("6-DOF", "ffsm_6dof_reach.toml", "ffsm_6dof_min_base_rotation.toml")):
        a, b = own[pinv]["measured_peak_deg"], own[quiet]["measured_peak_deg"]
        out.append(f"| {model} | {_deg(a)} | {_deg(b)} | {100 * (1 - b / a):.1f} % |")
    return "\n".join(out)


def paper_run_table(src: Sources) -> str:
    """The paper run (RK4 at 1 ms) as MuJoCo measured it: the suite's run of paper_3dof.toml."""
    rep = src.report("tasks", "paper-3dof.json")
    m, p = rep["measured"], rep["predicted"]["base_attitude_deg"]
    ba = m["base_attitude_deg"]
    peak = max(abs(ba["min"]), abs(ba["max"]))
    rows = [("base attitude", f"[{ba['min']:.6f}°, {ba['max']:.6f}°] (predicted [{p['min']:.6f}°, {p['max']:.6f}°])"),
            ("largest difference from the prediction", f"{_g(m['diff_from_predicted_deg_max'])}°"),
            ("max \\|P\\|, max \\|L\\| (every step)",
             f"{_g(m['linear_momentum_max'])} kg·m/s, {_g(m['angular_momentum_max'])} kg·m²/s"),
            ("base tilt out of the plane", f"{_g(m['tilt_deg_max'])}°"),
            ("CoM drift", f"{_g(m['com_drift_m_max'])} m"),
            ("joint tracking error", f"{_g(m['joint_error_deg_max'])}°"),
            ("end-effector error", f"{_g(m['ee_position_error_m_max'])} m, {_g(m['ee_attitude_error_deg_max'])}°"),
            ("Fig. 45's claim, deflection ≤ 3°", f"{'holds' if peak <= 3.0 else 'does not hold'}: {peak:.3f}°")]
    return "\n".join(["| figure | measured |", "|---|---|"] + [f"| {a} | {b} |" for a, b in rows])


# --- plan blocks -----------------------------------------------------------------------------------


def case_b_ratio() -> tuple[float, float]:
    """Case B of §IV.B.5 (b0 = 1.5 m, l1 = l2 = l3 = 2 m, practical range [0, 90 deg]): every
    Psi_e section of PGRS is the intersection of the disks |p - B(q)| <= 4 over the arc, of GRS
    the disk of radius 2.5, so the volume ratio is an area ratio. The intersection is star-shaped
    about the origin, its radius along phi the smallest of r_q(phi) = 1.5 cos(phi - q) +
    sqrt(16 - 2.25 sin^2(phi - q)) over q, which falls with |phi - q|: reached at an end of the
    arc, or at q = phi + pi when that lies on it. (exact area ratio by quadrature over 2e6
    directions, the ratio of cells on the 80^3 grid)."""
    import numpy as np

    from rsplan.core.grid import GridSpec
    from rsplan.planar.attitude import Annulus
    from rsplan.planar.spaces import spaces

    def radius(d):
        d = (d + np.pi) % (2 * np.pi) - np.pi
        return 1.5 * np.cos(d) + np.sqrt(16 - 2.25 * np.sin(d) ** 2)

    phi = np.linspace(-np.pi, np.pi, 2_000_001)[:-1]
    anti = (phi + np.pi) % (2 * np.pi)
    r = np.minimum(radius(phi), radius(phi - np.pi / 2))
    r = np.where(anti <= np.pi / 2, np.minimum(r, radius(np.pi)), r)
    exact = float(np.pi * np.mean(r ** 2) / (np.pi * 2.5 ** 2))
    an = Annulus(L0=1.5, gamma0=0.0, last=np.array([2.0, 0.0]), ee_offset=0.0, r_in=0.0, r_out=4.0)
    sp = spaces(GridSpec(), an, (0.0, np.pi / 2))
    return exact, float(sp.pgrs.sum() / sp.grs.sum())


def a5_spread_deg() -> tuple[float, float]:
    """How far a5 moves Psi0 at a given point of the paper path over a5's admissible range
    (v(t) >= 0 on both segments): in prediction (rsplan.planar.drift.a5_sweep) and in MuJoCo (the
    runs at the range's ends and at 0, compared at equal arc length), deg."""
    import dataclasses

    import numpy as np
    from scipy.interpolate import CubicSpline

    from rsplan.pipeline import load_task, plan
    from rsplan.planar.drift import a5_sweep
    from rsplan.planar.trajectory import path_parameter, segment_distance
    from rsplan.timing.quintic import a5_nonnegative_range
    from sim.physics.execute import simulate

    base = plan(load_task(ROOT / "tasks" / "paper_3dof.toml"))
    tm = base.task.timing
    sw = a5_sweep(base.kin, base.waypoints, base.task.start_joints, base.task.start_base_attitude,
                  duration_s=tm.segment_duration_s, interval_s=tm.interval_s)
    ranges = [a5_nonnegative_range(segment_distance(a, b), tm.segment_duration_s, tm.interval_s)
              for a, b in zip(base.waypoints[:-1], base.waypoints[1:])]
    lo, hi = max(r[0] for r in ranges), min(r[1] for r in ranges)

    runs = {}
    for a5 in (lo, 0.0, hi):
        p = plan(dataclasses.replace(base.task, timing=dataclasses.replace(tm, a5=a5)))
        r = simulate(p)
        runs[a5] = (path_parameter(p.trajectory, r.t), r.base_attitude)
    s_ref, b_ref = runs[0.0]
    worst = 0.0
    for s, b in runs.values():
        for i in range(len(base.waypoints) - 1):
            sel = (s_ref >= i) & (s_ref <= i + 1)
            keep = np.concatenate([[True], np.diff(s_ref[sel]) > 0])
            spline = CubicSpline(s_ref[sel][keep], b_ref[sel][keep])
            mine = (s >= i) & (s <= i + 1)
            worst = max(worst, float(np.max(np.abs(spline(s[mine]) - b[mine]))))
    return float(np.degrees(sw.spread)), float(np.degrees(worst))


def reproduction_table(src: Sources) -> str:
    """The paper's printed numbers beside rsplan's (the paper column and the notes are the paper's
    text and our reading of it; every rsplan figure is computed here)."""
    from rsplan.pipeline import load_task, plan

    r = plan(load_task(ROOT / "tasks" / "paper_3dof.toml")).report()
    vm, s, g = r["vm"], r["start"], r["goal"]
    segs = r["path"]["segments"]
    pb = r["predicted"]["base_attitude_deg"]
    exact, grid = case_b_ratio()
    spread_pred, spread_mj = a5_spread_deg()
    bench = json.loads((ROOT / "benchmarks" / "results.json").read_text(encoding="utf-8"))["stages"]["astar"]
    links = [vm["b0_m"], *vm["links_m"]]
    want = (10 / 7, 122 / 63, 122 / 63, 125 / 63)
    vm_err = max(abs(a - b) for a, b in zip(links, want))
    rng = lambda rs: ", ".join(f"[{lo:.4f}°, {hi:.4f}°]" for lo, hi in rs)  # noqa: E731
    coef = [sg["coefficients"] for sg in segs]
    rows = [
        ("VM b̂0, l̂1, l̂2, l̂3", "10/7, 122/63, 122/63, 125/63 m", f"same, to {_g(max(vm_err, 1e-16), 1)}", ""),
        ("start pose", "(2.1347 m, 4.6294 m, 90°)",
         f"({s['pose'][0]:.6f} m, {s['pose'][1]:.6f} m, {s['pose'][2]:g}°)", "the paper's x is a digit transposition"),
        ("start base-attitude range", "[−47°, 149°]", rng(s["base_attitude_ranges_deg"]), "the paper rounds to degrees"),
        ("goal base-attitude range", "[−180°, 180°]", rng(g["base_attitude_ranges_deg"]), ""),
        ("practical range", "[−20°, 20°]", rng([r["practical_range_deg"]]), ""),
        ("d_linear of the two segments", "3.9296 m, 5.1478 m", ", ".join(f"{sg['d_linear_m']:.5f} m" for sg in segs), ""),
        ("d_angular", "102.5363°, 77.4637°", ", ".join(f"{sg['d_angular_deg']:.4f}°" for sg in segs), ""),
        ("segment 1 a2, a3, a4", "0.0147, −0.0015, 3.6840e−5", f"{coef[0][2]:.6g}, {coef[0][3]:.6g}, {coef[0][4]:.5g}", ""),
        ("segment 2 a2, a3, a4", "0.0193, −0.0019, 4.8140e−5", f"{coef[1][2]:.6g}, {coef[1][3]:.6g}, {coef[1][4]:.5g}",
         "the paper's a4 does not reproduce: with a5 = 0, a4 = a2/t_e²; 4.8140 looks like a typo"),
        ("Eq. 40 closed forms", "printed", "not used",
         "a3's `2 a5 A5 t_e^5` term is dimensionally wrong; Eq. 39 is solved as a linear system instead"),
        ("Eq. 1 coefficient of a_n", "Σ_{i=1}^{n−1} m_i / M", "Σ_{i=0}^{n−1} m_i / M",
         "the derivation (Eq. 58–59) includes the base mass; the paper's own VM numbers agree with the corrected form"),
        ("max base deflection on the path (Fig. 45)", "≤ 3°", f"predicted [{pb['min']:.4f}°, {pb['max']:.4f}°]",
         "holds" if max(abs(pb["min"]), abs(pb["max"])) <= 3 else "does not hold"),
        ("PGRS/GRS volume ratio, Case B (b̂0 = 1.5, l̂ = 2, 2, 2, [0°, 90°])", "1.5607",
         f"{exact:.4f} exact (area ratio); {grid:.4f} on the 80³ grid",
         "does not reproduce; our figure is the exact intersection of the disks over the arc"),
        ("Table 2 inertia unit", "kg·m", "kg·m²", ""),
        ("A* search time", "0.2135 s", f"{bench['median_s'] * 1e3:.1f} ms (benchmarks/results.json)",
         "different machine and implementation; see [performance](performance.md)"),
        ("a5 steering the base (Eq. 41)", "proposed as the lever",
         f"changes Ψ0 at a given path point by {_g(spread_pred)}° in prediction, {_g(spread_mj)}° in MuJoCo",
         "the zero-momentum system is driftless: the path is the lever ([planar](planar.md))"),
    ]
    out = ["| quantity | paper | rsplan | note |", "|---|---|---|---|"]
    return "\n".join(out + [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows])


# --- run blocks ----------------------------------------------------------------------------------


def recordings_table(src: Sources) -> str:
    """What a paper run's recordings hold: ``rsplan run`` (the command a user types) into a
    temporary folder, the MCAP's summary and the RRD's chunks read back."""
    import subprocess

    import mcap.reader
    from rerun.chunk import RrdReader

    with tempfile.TemporaryDirectory(prefix="rsplan-figures-") as tmp:
        subprocess.run([sys.executable, "-m", "sim", "run", "--out", tmp], check=True, cwd=ROOT,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        paths = {p.suffix[1:]: p for p in Path(tmp).iterdir() if p.suffix in (".mcap", ".rrd", ".json")}
        with open(paths["mcap"], "rb") as f:
            s = mcap.reader.make_reader(f).get_summary()
        with open(paths["mcap"], "rb") as f:
            meta = {m.name: m.metadata for m in mcap.reader.make_reader(f).iter_metadata()}
        counts = {c.topic: s.statistics.channel_message_counts[i] for i, c in s.channels.items()}
        rec = meta["rsplan.recording"]
        chunks = RrdReader(paths["rrd"]).stream().to_chunks()
        data = sorted({c.entity_path for c in chunks if c.entity_path.startswith(("/world", "/rs", "/plots", "/run"))})
        report = json.loads(paths["json"].read_text(encoding="utf-8"))
        per_sample = sorted(t for t, n in counts.items() if n == int(rec["samples"]))
        once = sorted(t for t, n in counts.items() if n == 1)
        sizes = {k: paths[k].stat().st_size / 1e6 for k in ("mcap", "rrd")}
    rows = [
        ("run", f"`rsplan run` on the paper example, verdict {report.get('verdict')}"),
        ("samples recorded", f"{rec['samples']} (every {rec['stride']}th of the simulation's samples, plus extremes)"),
        ("MCAP topics", f"{len(counts)}: {len(per_sample)} with one message a sample, {len(once)} with one message"),
        ("MCAP messages", f"{s.statistics.message_count:,}".replace(",", " ")),
        ("MCAP schemas", ", ".join(sorted({sc.name for sc in s.schemas.values()}))),
        ("PGRS cells", f"{rec['pgrs']}"),
        ("RRD data entities", f"{len(data)} (under /world, /rs, /plots, /run)"),
        ("RRD chunks", str(len(chunks))),
        ("`paper-3dof.mcap`", f"{sizes['mcap']:.2f} MB"),
        ("`paper-3dof.rrd`", f"{sizes['rrd']:.2f} MB"),
    ]
    return "\n".join(["| figure | value |", "| --- | --- |"] + [f"| {k} | {v} |" for k, v in rows])


# --- the registry ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Block:
    source: str  # "bench", "suite" or "plan"
    render: Callable[[Sources], str]


def _bench(name: str) -> Block:
    def render(src: Sources) -> str:
        sys.path.insert(0, str(DOCS))
        import bench_tables

        return bench_tables.render(name, ROOT)

    return Block("bench", render)


BLOCKS = {
    "suite": Block("suite", suite_table),
    "spatial_suite": Block("suite", spatial_suite_table),
    "hold_runs": Block("suite", hold_runs_table),
    "redundancy": Block("suite", redundancy_table),
    "paper_run": Block("suite", paper_run_table),
    "reproduction": Block("plan", reproduction_table),
    "recordings": Block("plan", recordings_table),
    **{name: _bench(name) for name in ("performance", "step3", "scaling", "integrators", "real_arms", "hold_vs_ompl",
                                       "spatial_tasks", "spatial_steps", "spatial_spaces", "spatial_detours",
                                       "peer_pinocchio", "sweep_throughput", "arms", "arm_summary", "arm_models",
                                       "spatial_brackets", "arm_holds", "spatial_hold", "floor", "floor_stages",
                                       "collision")},
}


def docs_blocks() -> dict[str, list[tuple[Path, str]]]:
    """Every block found in docs/*.md: name -> [(file, current content)]."""
    found: dict[str, list] = {}
    for path in sorted(DOCS.glob("*.md")):
        for m in BLOCK.finditer(path.read_text(encoding="utf-8")):
            found.setdefault(m.group(1), []).append((path, m.group(2)))
    return found


def stale(names, src: Sources) -> list[str]:
    """The blocks among ``names`` whose text in docs/ is not what their renderer gives now."""
    found = docs_blocks()
    out = []
    for name in names:
        text = BLOCKS[name].render(src) + "\n"
        if any(content != text for _, content in found.get(name, [])):
            out.append(name)
    return out


def write(names, src: Sources) -> list[Path]:
    """Rewrite the blocks ``names`` in every doc that holds them; the files changed."""
    texts = {name: BLOCKS[name].render(src) + "\n" for name in names}
    changed = []
    for path in sorted(DOCS.glob("*.md")):
        old = path.read_text(encoding="utf-8")
        new = BLOCK.sub(lambda m: (f"<!-- figures:{m.group(1)} -->\n{texts[m.group(1)]}<!-- /figures:{m.group(1)} -->"
                                   if m.group(1) in texts else m.group(0)), old)
        if new != old:
            path.write_text(new, encoding="utf-8")
            changed.append(path)
    return changed


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="name the stale blocks and exit 1; write nothing")
    ap.add_argument("--only", help="comma-separated block names (default: all)")
    ap.add_argument("--suite-out", type=Path, help="a folder `rsplan verify tasks --out` wrote")
    ap.add_argument("--spatial-out", type=Path, help="a folder `rsplan verify tasks/spatial --out` wrote")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    names = args.only.split(",") if args.only else list(BLOCKS)
    unknown = sorted(set(names) - set(BLOCKS)) + sorted(set(docs_blocks()) - set(BLOCKS))
    if unknown:
        print(f"figures: unknown blocks {', '.join(unknown)}", file=sys.stderr)
        return 2
    src = Sources(args.suite_out, args.spatial_out)
    try:
        if args.check:
            bad = stale(names, src)
            for name in bad:
                print(f"stale: {name} (python docs/figures.py --only {name})")
            return 1 if bad else 0
        for path in write(names, src):
            print(f"wrote {path.relative_to(ROOT)}")
        return 0
    finally:
        src.close()


if __name__ == "__main__":
    sys.exit(main())
