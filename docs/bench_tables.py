"""The benchmark tables of docs/*.md, rendered from the committed JSON files in benchmarks/.

Each benchmark script (benchmarks/run.py, integrators.py, real_arms.py, hold_vs_ompl.py,
spatial_tasks.py, spatial_spaces.py, spatial_detours.py, peer_pinocchio.py, sweep.py) writes a JSON
file beside it; each ``render_<name>(data)`` here is a pure function of that file's parsed contents
and returns one Markdown table (header, separator, rows, joined by newlines, no final newline) with
the README's columns and number formatting. ``TABLES`` maps each name to its JSON file (relative to
benchmarks/) and its function; ``render(name, root)`` loads ``root/benchmarks/<file>`` and renders.
docs/figures.py places these tables between ``<!-- figures:NAME -->`` markers in docs/*.md.

The three Performance tables (``performance``, ``step3``, ``scaling``) are cut out of
benchmarks/perf_markdown.py's section, so that they are its figures exactly; the other scripts import
rsplan, numba or MuJoCo at their top, so their formatting is rewritten here (in the README's style,
not the scripts' plain-text prints).

    python docs/bench_tables.py [NAME ...]      # print the tables (all without a name)
"""
from __future__ import annotations

import functools
import importlib.util
import json
import sys
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DASH = "–"
MINUS = "−"
MOMENTUM_TOL = 1e-6  # the [sim] default of linear_momentum_tol and angular_momentum_tol, SI


# --- formatting --------------------------------------------------------------------------------


def _sci(x: float, digits: int = 2, minus: str = MINUS) -> str:
    """``4.8e−9``: ``digits`` significant digits, the exponent without padding."""
    if x == 0:
        return "0"
    mantissa, exp = f"{x:.{digits - 1}e}".split("e")
    return f"{mantissa}e{int(exp)}".replace("-", minus)


def _sig(x: float, digits: int = 2) -> str:
    """``0.61``, ``1.2``, ``20``: ``digits`` significant digits, never an exponent for these sizes."""
    return format(x, f".{digits}g")


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _task_name(file_name: str) -> str:
    return file_name.removesuffix(".toml")


# --- Performance (results.json, through benchmarks/perf_markdown.py) ----------------------------


@functools.cache
def _perf_markdown():
    """benchmarks/perf_markdown.py, loaded from its file (it imports json, sys and pathlib only)."""
    path = ROOT / "benchmarks" / "perf_markdown.py"
    spec = importlib.util.spec_from_file_location("_rsplan_bench_perf_markdown", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _perf_table(data: dict, header_start: str) -> str:
    lines = _perf_markdown().section(data).splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header_start))
    block = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        block.append(line)
    return "\n".join(block)


def render_performance(data: dict) -> str:
    """Performance: stage | median | spread | goal (results.json ``stages``)."""
    return _perf_table(data, "| stage |")


def render_step3(data: dict) -> str:
    """The paper's Step 3 rasterization against exact membership (results.json ``baseline``)."""
    return _perf_table(data, "| method |")


def render_scaling(data: dict) -> str:
    """Scaling: size | time (results.json ``scaling``)."""
    return _perf_table(data, "| size |")


# --- Physical verification (integrators.json) ---------------------------------------------------


def render_integrators(data: dict) -> str:
    header = ["integrator", "step", r"max \|P\| kg·m/s", r"max \|L\| kg·m²/s", "max diff from prediction",
              "max EE error", "wall", "real time"]
    rows = [[r["integrator"], f"{r['timestep_s'] * 1e3:g} ms", _sci(r["linear_momentum_max"]),
             _sci(r["angular_momentum_max"]), _sci(r["diff_from_predicted_deg_max"]) + "°",
             _sci(r["ee_position_error_m_max"]) + " m", f"{r['wall_s']:.2f} s", f"{r['real_time_factor']:.0f}×"]
            for r in data["rows"]]
    return _table(header, rows)


# --- Real arms (real_arms.json) -----------------------------------------------------------------


def render_real_arms(data: dict) -> str:
    """Kernels off (numpy) and on (compiled), medians; the stage columns read off → on."""
    header = ["task", "numpy (× paper)", "compiled (× paper)", "attitude search", "segments (cut, merge)",
              "integration + timing law", "segments", "duration", "outcome"]

    def stage(x: dict, *names: str) -> float:
        return sum(x["stages_s_median"].get(n, 0.0) for n in names)

    def off_on(t: dict, *names: str) -> str:
        return f"{stage(t['off'], *names):.2f} → {stage(t['on'], *names):.2f} s"

    rows = []
    for name, t in data["tasks"].items():
        on, off = t["on"], t["off"]
        rows.append([
            name, f"{off['plan_s_median']:.2f} s ({off['ratio_to_paper']:.1f}×)",
            f"{on['plan_s_median']:.2f} s ({on['ratio_to_paper']:.1f}×)", off_on(t, "attitude_search"),
            off_on(t, "segments"), off_on(t, "integration", "timing_law"),
            DASH if on["segments"] is None else str(on["segments"]),
            DASH if on["duration_s"] is None else f"{on['duration_s']:.2f} s",
            "realizable" if on["realizable"] else on["reason"]])
    return _table(header, rows)


# --- Holding the base against OMPL (hold_vs_ompl.json) -------------------------------------------


def _hold_row(r: dict) -> list[str]:
    limit = f"±{r['limit_deg']:g}°"
    if not r.get("available", True):
        return [r["planner"], limit, "not available", DASH, DASH, DASH, r.get("note", DASH)]
    solved = f"{r['successes']}/{r['runs']}"
    peak = DASH if r["peak_psi0_deg"] is None else f"{r['peak_psi0_deg']:.3f}°"
    if r["successes"]:
        time = f"{r['time_s_median']:.2f} ({r['time_s_min']:.2f}–{r['time_s_max']:.2f})"
        path = f"{r['ee_path_length_m']:.3f}"
        final = _sci(r["final_position_error_m"]) + " m"
    else:
        time = f"{r['time_s_median']:.1f}"
        if r["metrics_over"] == "closest":
            path = f"{r['ee_path_length_m']:.1f} (closest)"
            final = f"{_sig(r['final_position_error_m'] * 100)} cm, {_sig(r['final_attitude_error_deg'])}°"
        else:
            path = final = DASH
    return [r["planner"], limit, solved, time, path, peak, final]


def render_hold_vs_ompl(data: dict) -> str:
    """rsplan's planners and OMPL's per base limit; OMPL rows without a solution give the medians
    of its closest approaches."""
    header = ["planner", "limit", "solved", "time s, median (min–max)", "EE path m", r"peak \|Ψ0\|", "final error"]
    return _table(header, [_hold_row(r) for r in data["rows"]])


# --- Spatial arms (spatial_tasks.json, spatial_spaces.json, spatial_detours.json, peer_pinocchio.json)


def _suite_step_s(data: dict) -> float | None:
    """The RK4 step the suite's own run used: the one of ``by_step`` whose measured − predicted
    rotation is every realizable row's own (the runs are deterministic)."""
    ran = [r for r in data["rows"] if r.get("by_step")]
    for dt in data.get("steps_s", []):
        if ran and all(any(b["timestep_s"] == dt and b["diff_deg"] == r["diff_deg"] for b in r["by_step"])
                       for r in ran):
            return dt
    return None


def render_spatial_tasks(data: dict) -> str:
    """Per task and planner: planning time and its main stages, the outcome, the predicted and
    measured peak base rotation, the whole MuJoCo execution's real-time factor and MuJoCo's own
    step (its real-time factor at the suite's step)."""
    header = ["task", "planner", "outcome", "plan", "spaces (membership)", "integration", "attitude",
              "PGRS cells", "peak rotation, predicted", "measured", "whole run", "mj_step"]
    step = _suite_step_s(data)
    rows = []
    for r in data["rows"]:
        st = r["stages_s"]
        ran = r.get("rtf") is not None
        us = r.get("physics_step_us")
        mj = DASH if us is None else f"{us:.1f} µs" + ("" if step is None else f" ({step * 1e6 / us:.0f}×)")
        rows.append([
            _task_name(r["task"]), r["planner"], r["reason"], f"{r['plan_s']:.2f} s",
            f"{st['spaces']:.2f} s ({r['method']})", f"{st['integration']:.2f} s", f"{st['attitude']:.2f} s",
            DASH if r["pgrs_cells"] is None else str(r["pgrs_cells"]),
            f"{r['predicted_deg']:.6f}°" if ran else DASH, f"{r['measured_deg']:.6f}°" if ran else DASH,
            f"{r['rtf']:.1f}× real time" if ran else DASH, mj])
    return _table(header, rows)


def render_spatial_steps(data: dict) -> str:
    """The suite's realizable plans at each RK4 step of spatial_tasks.json: the range of the whole
    run's real-time factor (best of the repeats) and the largest errors over the rows."""
    header = ["RK4 step", "whole run, × real time", "measured − predicted, deg", "momentum max (lin, ang)",
              "EE error max"]
    suite = _suite_step_s(data)
    ran = [r for r in data["rows"] if r.get("by_step")]
    rows = []
    for dt in data["steps_s"]:
        at = [(r, b) for r in ran for b in r["by_step"] if b["timestep_s"] == dt]
        rtf = [b["rtf"] for _, b in at]
        lin = max(b["linear_momentum_max"] for _, b in at)
        ang = max(b["angular_momentum_max"] for _, b in at)
        past = [f"{_task_name(r['task'])}, {r['planner']}" for r, b in at
                if max(b["linear_momentum_max"], b["angular_momentum_max"]) > MOMENTUM_TOL]
        note = f" ({'; '.join(past)}: past the {_sci(MOMENTUM_TOL, 1, '-')} bound)" if past else ""
        rows.append([f"{dt * 1e3:g} ms" + (" (the suite's)" if dt == suite else ""),
                     f"{min(rtf):.1f}–{max(rtf):.1f}", f"≤ {_sci(max(b['diff_deg'] for _, b in at), minus='-')}",
                     f"≤ {_sci(lin, minus='-')}, {_sci(ang, minus='-')}{note}",
                     f"≤ {_sci(max(b['ee_position_error_m_max'] for _, b in at), minus='-')} m"])
    return _table(header, rows)


def render_spatial_spaces(data: dict) -> str:
    """Both spatial models' representation spaces (medians of the repeats)."""
    header = ["model", "membership", "grid", "ball samples kept", "CRS cells", "CRS time", "PGRS cells",
              "PGRS time", "MRS / GRS cells", "MRS + GRS time"]
    rows = []
    for name, m in data["models"].items():
        membership = m["method"]
        if m.get("samples"):
            membership += f", {m['samples']} samples"
        if m.get("miss_rate"):
            membership += f" (miss rate {m['miss_rate']['rate'] * 100:.0f} % against {m['miss_rate']['dense']})"
        if m.get("band_cells") is not None:
            membership += f" (band {m['band_cells']} cells, wrist offset {m['wrist_offset_mm']:.2f} mm)"
        rows.append([
            name, membership, f"{m['cells']}³",
            f"{m['practical_kept']} of {m['ball_samples']} ({m['ball_deg']:g}° ball, margin {m['ball_margin_deg']:.1f}°)",
            str(m["crs_cells"]), f"{_sig(m['crs_s'])} s", str(m["pgrs_cells"]), f"{_sig(m['pgrs_s'])} s",
            f"{m['mrs_cells']} / {m['grs_cells']}", f"{_sig(m['mrs_grs_s'])} s"])
    return _table(header, rows)


def render_spatial_detours(data: dict) -> str:
    """The straight path's peak base rotation against one-via detours around the midpoint."""
    header = ["task", "joints", "limit", "straight path", "straight peak", "best detour", "median detour",
              "lower than straight", "singular"]
    rows = []
    for r in data["rows"]:
        change = (r["best_vs_straight"] - 1) * 100
        sign = "+" if round(change) > 0 else (MINUS if round(change) < 0 else "")
        rows.append([
            _task_name(r["task"]), str(r["joints"]), f"{r['limit_deg']:g}°", f"{r['straight_length_m']:.3f} m",
            f"{r['straight_peak_deg']:.3f}°", f"{r['best_peak_deg']:.3f}° ({sign}{abs(change):.0f} %)",
            f"{r['median_peak_deg']:.3f}°", f"{r['lower_than_straight']} of {r['vias'] - r['singular']}",
            f"{r['singular']} of {r['vias']}"])
    return _table(header, rows)


def render_peer_pinocchio(data: dict) -> str:
    """rsplan's spatial Jacobians and base attitude against Pinocchio's, largest differences."""
    header = ["model", "joints", "configurations", "J_g rel. error max", "J_b rel. error max",
              "J_g abs. diff max", "J_b abs. diff max", "paths", "base turned", "attitude diff max"]
    rows = [[r["model"], str(r["joints"]), str(r["configs"]), _sci(r["Jg_rel_max"], minus="-"),
             _sci(r["Jb_rel_max"], minus="-"), _sci(r["Jg_abs_max"], minus="-"), _sci(r["Jb_abs_max"], minus="-"),
             str(r["paths"]),
             f"{_sig(r['base_turn_deg_range'][0])}–{_sig(r['base_turn_deg_range'][1])}°",
             _sci(r["attitude_diff_deg_max"], minus="-") + "°"]
            for r in data["rows"]]
    return _table(header, rows)


# --- Campaigns (sweep.json) ---------------------------------------------------------------------


def render_sweep_throughput(data: dict) -> str:
    """Samples per second per backend and worker count, against one simulate() in the same run."""
    sweeps = data["sweep"]
    factor = sweeps[0]["goal"] / sweeps[0]["workers"] if sweeps else 0.8
    header = ["backend", "workers", "samples", "samples/s", "× single", f"goal ({factor:g} × workers)"]
    rows = [["ray (local cluster)" if x["backend"] == "ray" and not x.get("address") else x["backend"],
             str(x["workers"]), str(x["samples"]), f"{x['samples_per_s']:.3f}", f"{x['vs_single']:.2f}",
             f"{x['goal']:g}: {'met' if x['meets_goal'] else 'missed'}"]
            for x in sweeps]
    return _table(header, rows)



# --- against the floor (floor.json) and collision checking (collision.json) --------------------


def render_floor(data: dict) -> str:
    """rsplan's commands against their floor, both measured in one run (benchmarks/floor.py)."""
    s, goals = data["single_run"], data["goals"]
    rows = [["`rsplan run --no-record`, the paper task", f"{s['run_no_record_s']:.3f} s", f"{s['floor_s']:.3f} s",
             f"{s['ratio_run_no_record']:.2f}", f"{goals['run_no_record']:g}: "
             f"{'met' if s['ratio_run_no_record'] <= goals['run_no_record'] else 'missed'}"],
            ["`rsplan run`, both recordings", f"{s['run_record_s']:.3f} s", f"{s['floor_s']:.3f} s",
             f"{s['ratio_run_record']:.2f}", f"{goals['run_record']:g}: "
             f"{'met' if s['ratio_run_record'] <= goals['run_record'] else 'missed'}"]]
    for w in data["sweeps"]:
        rows.append([f"`rsplan sweep`, a sample, {w['workers']} worker{'s' if w['workers'] > 1 else ''}",
                     f"{w['per_sample_s']:.3f} s", f"{w['bare_per_sample_s']:.3f} s", f"{w['ratio']:.2f}",
                     f"{goals['sweep_per_sample']:g}: {'met' if w['ratio'] <= goals['sweep_per_sample'] else 'missed'}"])
    return _table(["what", "rsplan", "floor", "ratio", "goal"], rows)


def render_floor_stages(data: dict) -> str:
    """Where ``rsplan run --no-record``'s time goes, stage by stage (benchmarks/floor.py)."""
    st = data["single_run"]["stages"]
    rows = [["numpy, SciPy and MuJoCo imported (the floor's)", f"{st['floor_imports_s'] * 1e3:.0f} ms"],
            ["rsplan's and sim's modules", f"{st['run_imports_s'] * 1e3:.0f} ms"]]
    notes, beside = st.get("notes", {}), set(st.get("beside", ()))
    stages = {**{f"plan: {k}": v for k, v in st["plan"].items()}, **{f"sim: {k}": v for k, v in st["sim"].items()}}
    rows += [[f"{k}{notes.get(k, '')}", f"{v * 1e3:.1f} ms"] for k, v in stages.items()]
    rest = st["run_s"] - sum(v for k, v in stages.items() if k not in beside)  # work beside the rollout is not on the path
    rows.append(["the rest of the run (verdict, report, files)", f"{rest * 1e3:.1f} ms"])
    return _table(["stage", "time"], rows)


def render_collision(data: dict) -> str:
    """Collision checking's cost and findings on the suite's collision tasks (benchmarks/collision.py)."""
    rows = []
    for r in data["tasks"]:
        clr = "–" if r["min_clearance_m"] is None else f"{r['min_clearance_m']:.4f} m ({r['pair']}, t = {r['t_s']:.1f} s)"
        rows.append([f"`{Path(r['task']).stem}`", f"{r['plan_s']:.3f} s", f"{r['plan_without_collision_s']:.3f} s",
                     f"{r['ratio']:.2f}", f"{r['collision_stage_s'] * 1e3:.0f} ms",
                     f"{len(r['pairs_checked'])} / {len(r['pairs_ruled_out'])}", str(r["cells_removed"]), clr,
                     r["reason"]])
    return _table(["task", "plan", "plan without collision", "ratio", "collision stage", "pairs checked / ruled out",
                   "cells removed", "least clearance planned", "plan"], rows)

# --- the index ----------------------------------------------------------------------------------


# --- the published-arm benchmark (arms.json) ------------------------------------------------------


def _arm_row_name(name: str) -> str:
    return name.replace("-bus", " bus ").replace("-reach", " · ").replace("-held", " cm held").replace(
        "-free", " cm free").replace("deg", "°").replace("-", " · ")


def _arm_path(r: dict) -> str:
    """The path column: straight segments (with the null space where it was spent), or the hold
    planner's joint path with the end-effector's length along it."""
    if r["path_length_m"] is None:
        return DASH
    if r.get("path_kind") == "joint path holding the base":
        return f"hold: EE {r['ee_path_length_m']:.3f} m"
    null = ", null space" if (r.get("planner_path") or "").endswith("reaction null space") else ""
    return f"{r['path_length_m']:.3f} m, {r['segments']} seg.{null}"


def render_arms(data: dict) -> str:
    """Per task of tasks/arms/: planning (median, and its ratio to the planar paper task planned in
    the same run), the path, the predicted and measured peak base rotation, measured − predicted,
    the peak momentum, the end-effector error, the verdict and a refusal's reason."""
    header = ["task", "plan (× paper)", "path", "duration", "peak rotation, predicted", "measured",
              "measured − predicted", "momentum max (lin, ang)", "EE error max", "verdict"]
    rows = []
    for name, r in data["tasks"].items():
        ran = r["measured_peak_deg"] is not None
        verdict = r["verdict"].upper() if r["verdict"] != "unrealizable" else f"UNREALIZABLE: {r['reason']}"
        rows.append([
            f"`{name}`", f"{r['plan_s_median']:.2f} s ({r['ratio_to_paper']:.1f}×)",
            _arm_path(r),
            f"{r['duration_s']:.1f} s" if ran else DASH,
            f"{r['predicted_peak_deg']:.4f}°" if ran else DASH, f"{r['measured_peak_deg']:.4f}°" if ran else DASH,
            f"{_sci(r['meas_minus_pred_deg'])}°" if ran else DASH,
            f"{_sci(r['linear_momentum_max'])}, {_sci(r['angular_momentum_max'])}" if ran else DASH,
            f"{_sci(r['ee_error_m'])} m" if ran else DASH, verdict])
    return _table(header, rows)


def render_arm_summary(data: dict) -> str:
    """Per arm and bus: tasks passed, refused (by reason) and failed, and the largest planning ratio."""
    header = ["arm", "bus", "pass", "fail", "unrealizable (reason: count)", "planning, × paper (max)"]
    groups: dict = {}
    for name, r in data["tasks"].items():
        arm, bus = name.split("-")[:2]
        groups.setdefault((arm, bus), []).append(r)
    rows = []
    for (arm, bus), rs in groups.items():
        why: dict = {}
        for r in rs:
            if r["verdict"] == "unrealizable":
                why[r["reason"]] = why.get(r["reason"], 0) + 1
        rows.append([arm, bus.removeprefix("bus") + " kg", str(sum(r["verdict"] == "pass" for r in rs)),
                     str(sum(r["verdict"] == "fail" for r in rs)),
                     "; ".join(f"{k}: {v}" for k, v in sorted(why.items())) or DASH,
                     f"{max(r['ratio_to_paper'] for r in rs):.1f}×"])
    return _table(header, rows)


def render_arm_models(data: dict) -> str:
    """The arms: where each model came from, its end-effector and what rsplan converted."""
    header = ["arm", "source", "end-effector", "locked joints", "home pose, deg", "reach direction",
              "model conversions (bus 60 kg)", "sampled map missed (held, free)"]
    rows = []
    for arm, a in data["arms"].items():
        conv = next((r["model_conversions"] for n, r in data["tasks"].items() if n.startswith(f"{arm}-bus60-")), [])
        mr = data.get("miss_rates", {})
        miss = ", ".join(f"{100 * mr[f'{arm}-{o}']['rate']:.1f} %" for o in ("held", "free") if f"{arm}-{o}" in mr)
        ee = a["end_effector"] + ("" if not a["offset_m"] else f" + {a['offset_m']} m")
        rows.append([arm, a["source"], f"`{ee}`", ", ".join(f"{k} = {v:g}" for k, v in a["locked_joints"].items())
                     or DASH, str([round(x) for x in a["home_deg"]]), str(a["direction"]),
                     "; ".join(conv) or DASH, miss or DASH])
    return _table(header, rows)


def render_arm_holds(data: dict) -> str:
    """The tasks of tasks/arms/ whose path is the hold planner's: planning time, the end-effector's
    path, the peak base rotation predicted and measured in MuJoCo, measured − predicted, momentum,
    the end-effector error and, for a turn, the measured final base attitude's error."""
    header = ["task", "plan", "EE path", "duration", "peak rotation, predicted", "measured", "measured − predicted",
              "momentum max (lin, ang)", "EE error max", "final base attitude error", "verdict"]
    rows = []
    for name, r in data["tasks"].items():
        if r.get("path_kind") != "joint path holding the base":
            continue
        err = r.get("final_base_attitude_error_deg")
        rows.append([f"`{name}`", f"{r['plan_s_median']:.1f} s", f"{r['ee_path_length_m']:.3f} m",
                     f"{r['duration_s']:.1f} s", f"{r['predicted_peak_deg']:.4f}°", f"{r['measured_peak_deg']:.4f}°",
                     f"{_sci(r['meas_minus_pred_deg'])}°",
                     f"{_sci(r['linear_momentum_max'])}, {_sci(r['angular_momentum_max'])}",
                     f"{_sci(r['ee_error_m'])} m", DASH if err is None else f"{_sci(err)}°", r["verdict"].upper()])
    return _table(header, rows)


def render_spatial_hold(data: dict) -> str:
    """Per task and method (the reaction null space, rsplan's hold planner, OMPL's RRT and KPIECE1):
    solved runs, planning time (median), peak base rotation, end-effector path length and the final
    errors; OMPL rows without a solution give its closest approaches, marked so."""
    header = ["task", "method", "solved", "planning (median)", "peak rotation", "EE path", "final EE error",
              "final base error", "note"]
    rows = []
    for r in data["rows"]:
        if not r["available"]:
            rows.append([f"`{r['task']}`", r["method"], DASH, DASH, DASH, DASH, DASH, DASH, r.get("note", "")])
            continue
        closest = " (closest)" if r.get("metrics_over") == "closest" else ""
        peak = r.get("peak_base_rotation_deg")
        pos = r.get("final_ee_pos_err_m")
        base = r.get("final_base_att_err_deg")
        note = (r.get("note") or "").replace("|", "/")
        rows.append([f"`{r['task']}`", r["method"], f"{r['solved']}/{r['runs']}", f"{r['time_s_median']:.1f} s",
                     DASH if peak is None else f"{peak:.3f}°{closest}",
                     DASH if r.get("ee_path_length_m") is None else f"{r['ee_path_length_m']:.2f} m",
                     DASH if pos is None else f"{_sci(pos)} m", DASH if base is None else f"{_sig(base, 3)}°",
                     note[:120]])
    return _table(header, rows)


def render_spatial_brackets(data: dict) -> str:
    """Per arm model: the rank of the base connection's curvature (the first brackets of the joint
    motions at zero momentum) and of the depth-3 brackets over sampled joint space, and kappa."""
    rows = []
    for m in data["models"].values():
        k = m["kappa_per_rad"]
        rows.append([m["arm"], m["bus"].removeprefix("bus") + " kg", str(m["joints"]), str(m["samples"]),
                     f"{m['rank2_min']}–{m['rank2_max']}", f"{100 * m['rank2_deficient_share']:.1f} %",
                     str(m["rank3_min"]), _sig(k["median"]), _sci(k["min"]),
                     "yes" if m["reorientable"] and m["bracket_generating"] else "no", f"{m['time_s']:.2f} s"])
    return _table(["arm", "bus", "joints", "samples", "rank, depth 2", "rank < 3", "rank, depth 3",
                   "κ median /rad", "κ min /rad", "reorients", "time"], rows)


TABLES: dict[str, tuple[str, Callable[[dict], str]]] = {
    "performance": ("results.json", render_performance),
    "step3": ("results.json", render_step3),
    "scaling": ("results.json", render_scaling),
    "integrators": ("integrators.json", render_integrators),
    "real_arms": ("real_arms.json", render_real_arms),
    "hold_vs_ompl": ("hold_vs_ompl.json", render_hold_vs_ompl),
    "spatial_tasks": ("spatial_tasks.json", render_spatial_tasks),
    "spatial_steps": ("spatial_tasks.json", render_spatial_steps),
    "spatial_spaces": ("spatial_spaces.json", render_spatial_spaces),
    "spatial_detours": ("spatial_detours.json", render_spatial_detours),
    "peer_pinocchio": ("peer_pinocchio.json", render_peer_pinocchio),
    "sweep_throughput": ("sweep.json", render_sweep_throughput),
    "arms": ("arms.json", render_arms),
    "arm_summary": ("arms.json", render_arm_summary),
    "arm_models": ("arms.json", render_arm_models),
    "spatial_brackets": ("spatial_brackets.json", render_spatial_brackets),
    "arm_holds": ("arms.json", render_arm_holds),
    "spatial_hold": ("spatial_hold.json", render_spatial_hold),
    "floor": ("floor.json", render_floor),
    "floor_stages": ("floor.json", render_floor_stages),
    "collision": ("collision.json", render_collision),
}


def render(name: str, root: Path) -> str:
    """The table ``name`` from ``root/benchmarks/<its JSON file>``."""
    file_name, fn = TABLES[name]
    return fn(json.loads((Path(root) / "benchmarks" / file_name).read_text(encoding="utf-8")))


if __name__ == "__main__":
    for table_name in sys.argv[1:] or list(TABLES):
        print(f"<!-- figures:{table_name} -->\n{render(table_name, ROOT)}\n")
