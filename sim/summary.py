"""What the console prints: the plan and run summaries, and the task a command line names."""
from __future__ import annotations

from rsplan.tasks.examples import paper_task


def load_task_arg(task_path):
    """The task named on the command line, or the embedded paper example when none is."""
    from rsplan.tasks.load import load_task

    return paper_task() if task_path is None else load_task(task_path)


PLANNER_WORDS = {"attitude": "attitude-aware", "paper": "the paper's", "hold": "base-holding"}


def planner_words(planner: str) -> str:
    """A planner's name in words: "attitude-aware", "the paper's"."""
    return PLANNER_WORDS.get(planner, planner)


def view_command(path) -> str:
    """The exact command that opens a recording."""
    import shlex

    return f"rsplan view {shlex.quote(str(path))}"


def _fmt_ranges(rs) -> str:
    return ", ".join(f"[{lo:.4f}, {hi:.4f}] deg" for lo, hi in rs) or "none (outside MRS: no base attitude reaches it)"


def _header(report: dict) -> list[str]:
    """The verdict with the path's origin (planner_choice): which planner, which path, why."""
    choice = report.get("planner_choice") or {}
    if not report["realizable"]:
        return [f"task {report['name']}: UNREALIZABLE ({report['reason']}"
                f"{': ' + report['detail'] if report.get('detail') else ''})"]
    lines = [f"task {report['name']}: REALIZABLE ({choice.get('path') or 'a path'}, "
             f"{planner_words(report.get('planner'))} planner)"]
    if choice.get("why"):
        figures = ""
        if choice.get("peak_change_deg") is not None:
            figures = f"; the base turns {choice['peak_change_deg']:.4f} deg at most"
            margin = choice.get("limit_margin_deg")
            if margin is not None:
                figures += (f", {margin:.4f} deg inside the practical range at its closest" if margin >= 0 else
                            f", {-margin:.4f} deg outside the practical range at its worst")
        lines.append(f"  why: {choice['why']}{figures}")
    return lines


def plan_summary(report: dict) -> str:
    lines = _header(report)
    planner = planner_words(report.get("planner"))
    lines.append(f"  planner: {planner}" + (f", joint rates by {report['redundancy']}" if report.get("redundancy") else "")
                 + (f", {report['timing']['law']} timing" if report.get("timing") else ""))
    vm = report["vm"]
    lines.append(f"  VM: b0 = {vm['b0_m']:.6f} m, links = " + ", ".join(f"{x:.6f}" for x in vm["links_m"]) + " m")
    for key in ("start", "goal"):
        p = report[key]["pose"]
        lines.append(f"  {key}: ({p[0]:.6f} m, {p[1]:.6f} m, {p[2]:.4f} deg), base attitude range "
                     f"{_fmt_ranges(report[key]['base_attitude_ranges_deg'])}")
    pr = report["practical_range_deg"]
    lines.append(f"  practical range: {'none' if pr is None else f'[{pr[0]:.4f}, {pr[1]:.4f}] deg'}")
    c = report["cells"]
    if "mrs" in c:
        lines.append(f"  cells: total {c['total']}, MRS {c['mrs']}, GRS {c['grs']}, PGRS {c['pgrs']}")
    if report.get("path") and not report["path"]["segments"]:
        lines.append(f"  path: none joins the {len(report['path']['waypoints'])} poses (start, via poses, goal)")
    elif report.get("path"):
        segs = report["path"]["segments"]
        dur = report["path"].get("duration_s")
        law = (report.get("timing") or {}).get("law", "quintic")
        lines.append(f"  path: {len(report['path']['waypoints'])} waypoints, {len(segs)} segment"
                     f"{'' if len(segs) == 1 else 's'}, {sum(s['d_linear_m'] for s in segs):.4f} m"
                     + ("" if dur is None else f", {dur:.3f} s ({law} timing)"))
        if report["path"].get("joint_travel_deg"):
            lines.append("  joint travel: " + ", ".join(f"{x:.1f}" for x in report["path"]["joint_travel_deg"]) + " deg")
    if report.get("predicted"):
        pb = report["predicted"]["base_attitude_deg"]
        lines.append(f"  predicted base attitude: [{pb['min']:.4f}, {pb['max']:.4f}] deg, "
                     f"min singular value {report['predicted']['min_singular_value']:.4f}")
    for w in report.get("warnings") or ():
        lines.append(f"  warning: {w}")
    if collision_line(report):
        lines.append(collision_line(report))
    lines.append("  timings: " + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in report["timings_s"].items()))
    return "\n".join(lines)


def collision_line(report: dict) -> str:
    """The plan's collision block in one line ("" without one): what was kept clear, or why
    nothing needed to be."""
    c = report.get("collision")
    if not c:
        return ""
    if not c["enabled"]:
        return "  collision: not checked ([collision] enabled = false)"
    if not c["needed"]:
        return (f"  collision: none needed: {len(c['pairs_ruled_out'])} pair(s) never meet "
                f"({c['pairs_ruled_out'][0]['why']}{', ...' if len(c['pairs_ruled_out']) > 1 else ''})")
    out = f"  collision: {len(c['pairs_checked'])} pair(s) kept {c['margin_m']:g} m apart"
    if c.get("cells_removed"):
        out += f", {c['cells_removed']} cells removed"
    if c.get("reroutes"):
        out += f", {c['reroutes']} reroute(s)"
    path = c.get("path")
    if path:
        out += f"; least clearance {path['min_clearance_m']:.4f} m ({path['pair']}, t = {path['t_s']:.3f} s)"
    return out


def run_summary(report: dict, report_path=None) -> str:
    """Readable lines for the measured part of a run report; last the verdict, the files and
    the command that opens the Rerun recording."""
    lines = []
    m = report.get("measured")
    if m:
        ba = m["base_attitude_deg"]
        pred = (report.get("predicted") or {}).get("base_attitude_deg")
        ptxt = f" (predicted [{pred['min']:.4f}, {pred['max']:.4f}])" if pred else ""
        lines += [
            f"  measured base attitude: [{ba['min']:.4f}, {ba['max']:.4f}] deg{ptxt}, "
            f"max diff from prediction {m['diff_from_predicted_deg_max']:.3g} deg, tilt max {m['tilt_deg_max']:.3g} deg",
            f"  momentum max: |P| {m['linear_momentum_max']:.3g} kg m/s, |L| {m['angular_momentum_max']:.3g} kg m^2/s; "
            f"CoM drift max {m['com_drift_m_max']:.3g} m",
            f"  tracking max: joints {m['joint_error_deg_max']:.3g} deg, end-effector {m['ee_position_error_m_max']:.3g} m"
            f" / {m['ee_attitude_error_deg_max']:.3g} deg",
        ]
        if m.get("min_clearance_m"):
            mc, ct = m["min_clearance_m"], m.get("contacts") or {}
            lines.append(f"  measured clearance min: {mc['value']:.4f} m ({mc['pair']}, t = {mc['t_s']:.3f} s), "
                         f"{ct.get('steps', 0)} physics steps in contact")
    s = report.get("sim")
    if s:
        simulated = s.get("simulated_s", s["steps"] * s["timestep_s"])
        lines.append(f"  sim: {s['integrator']} at {s['timestep_s']:g} s, {s['steps']} steps, {simulated:.2f} s simulated "
                     f"in {s['wall_s']:.2f} s wall, {s['real_time_factor']:.1f}x real time")
    lines.append(f"  verdict: {report['verdict'].upper()}")
    for f in report["failures"]:
        lines.append(f"    - {f}")
    logs = report.get("logs") or {}
    if report_path is not None:
        lines.append(f"  report: {report_path}")
    for key, path in logs.items():
        lines.append(f"  {key}: {path}")
    if logs.get("rrd"):
        lines.append(f"  view: {view_command(logs['rrd'])}")
    return "\n".join(lines)


def spatial_summary(report: dict) -> str:
    """The console's lines for a spatial report."""
    import numpy as np

    lines = [f"{report['name']}: spatial task, {report['planner']} planner: {report['reason']}"
             + (f" ({report['detail']})" if report.get("detail") else "")]
    sp = report.get("spaces")
    if sp:
        lines.append(f"  spatial PGRS: {sp['pgrs_cells']} of {np.prod(sp['grid_cells'])} cells ({sp['method']}), "
                     f"{sp['practical_base_attitudes']} base attitudes within {sp['ball']['angle_deg']:g} deg")
    if report.get("path") and report["path"].get("kind") == "joint path holding the base":
        path = report["path"]
        lines.append(f"  path: a joint path holding the base (hold planner), the end-effector travels "
                     f"{path['ee_path_length_m']:.4f} m off the straight line, the joints {path['joint_length_deg']:.1f} deg")
    elif report.get("path"):
        segs = report["path"]["segments"]
        lines.append(f"  path: {len(segs)} segment{'s' if len(segs) != 1 else ''}, "
                     f"{sum(s['d_linear_m'] for s in segs):.4f} m, joint rates by {report['path']['redundancy']}")
    for key in ("predicted", "measured"):
        b = report.get(key)
        if b:
            lines.append(f"  {key}: peak base rotation {b['base_rotation_deg_max']:.4f} deg (limit "
                         f"{report['limits']['base_rotation_deg']:g} deg)")
    m = report.get("measured")
    if m:
        lines.append(f"  measured - predicted {m['base_rotation_diff_from_predicted_deg_max']:.2e} deg, momentum "
                     f"{m['linear_momentum_max']:.1e} kg m/s, {m['angular_momentum_max']:.1e} kg m^2/s, "
                     f"end-effector error {m['ee_position_error_m_max']:.1e} m")
    if collision_line(report):
        lines.append(collision_line(report))
    for f in report.get("failures") or []:
        lines.append(f"  failed: {f}")
    return "\n".join(lines)


def spatial_run_summary(report: dict, report_path=None) -> str:
    """A spatial run's lines after the simulation: the summary, the verdict, the files and the
    command that opens the Rerun recording."""
    logs = report.get("logs") or {}
    lines = [spatial_summary(report), f"  verdict: {(report['verdict'] or '').upper()}",
             f"  report: {report.get('report', report_path)}"]
    lines += [f"  {key}: {logs[key]}" for key in ("mcap", "rrd") if logs.get(key)]
    if logs.get("rrd"):
        lines.append(f"  view: {view_command(logs['rrd'])}")
    return "\n".join(lines)


def planar_plan_echo(report: dict) -> str:
    """What ``rsplan run`` of a planar task prints once planned, before simulating: the plan's
    summary and, when its predicted base attitude already leaves the limits, why."""
    text = plan_summary(report)
    if report.get("predicted_leaves_limits"):
        text += "\n  " + "\n  ".join(report["failures"])
    return text
