"""Benchmark: published arms on a free-floating bus, planned and run in MuJoCo (tasks/arms/).

    python benchmarks/arms.py [--repeat N] [--only ARM] [--tasks-only]

Three public arm models (mjcf/arms/: a UR5e, a Franka Panda with its hand, a KUKA iiwa 14, from
MuJoCo Menagerie with their inertials, joints, damping and armature as published; see each file's
header for where it came from), each on a 60 kg and on a 500 kg bus. For each arm and bus, a reach
of 0.3 m and of 0.6 m from the arm's home pose along a fixed direction, with the end-effector's
attitude held and free, under base-rotation limits of 5 deg and 1 deg: 48 tasks.

The script first writes tasks/arms/*.toml (the goal is the start's end-effector position plus
the reach along the direction, the held attitude the start's), then plans each task ``--repeat``
times, alternating with the planar paper task (tasks/paper_3dof.toml) so that the ratio of their
planning times is measured in the same run on the same machine, then runs each realizable plan
in MuJoCo (sim.run: the base floating freely, RK4 at 1 ms). It prints a table and writes
benchmarks/arms.json; the task files are then rewritten with an ``[expect]`` table holding the
verdict (and the reason of a refusal) found, which ``rsplan verify tasks/arms`` checks.
docs/benchmark.md shows the JSON (``python docs/figures.py``). ``--tasks-only`` writes the task
files (with the [expect] of the committed JSON) and stops.

Also measured per arm: the miss rate of the sampled reach map (rsplan.spatial.spaces.miss_rate,
the arm's grid at the start attitude), which decides cells only, never membership.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

TASK_DIR = ROOT / "tasks" / "arms"
JSON = ROOT / "benchmarks" / "arms.json"


@dataclass(frozen=True)
class Arm:
    """An arm model and its benchmark: the home pose (deg), the reach direction (inertial frame,
    normalized here) and the ``[robot]`` table's values."""

    stem: str
    home_deg: tuple
    direction: tuple
    end_effector: str
    offset_m: tuple | None = None
    locked: dict = field(default_factory=dict)
    source: str = ""


ARMS = {
    "ur5e": Arm("ur5e", (-90.0, -90.0, 90.0, -90.0, -90.0, 0.0), (-1.0, -1.0, 0.0), "arm_wrist_3_link", (0.0, 0.1, 0.0),
                source="MuJoCo Menagerie universal_robots_ur5e/ur5e.xml (meshes stripped)"),
    "panda": Arm("panda", (0.0, 0.0, 0.0, -90.0, 0.0, 90.0, -45.0), (-1.0, -1.0, 0.0), "arm_hand", (0.0, 0.0, 0.1034),
                 {"arm_finger_joint1": 0.04, "arm_finger_joint2": 0.04},
                 source="MuJoCo Menagerie franka_emika_panda/panda.xml, with its hand (meshes stripped)"),
    "iiwa14": Arm("iiwa14", (0.0, 45.0, 0.0, -90.0, 0.0, -45.0, 0.0), (-1.0, -1.0, 1.0), "arm_attachment_site",
                  source="MuJoCo Menagerie kuka_iiwa_14/iiwa14.xml (meshes stripped)"),
}
BUSES_KG = (60, 500)
REACHES_M = (0.3, 0.6)
ORIENTATIONS = ("held", "free")
LIMITS_DEG = (5.0, 1.0)
SEGMENT_S = {0.3: 10.0, 0.6: 20.0}  # the quintic segment's duration: the same mean speed, 3 cm/s
GRID = {"cells": 24, "samples": 40000, "ball_axes": 16, "ball_levels": 2}
# Beyond the grid of 48 (what the hold planner does that straight paths cannot), per arm:
# the 0.6 m reach on the 500 kg bus at 0.5 deg, and a turn of the 60 kg bus by 10 deg about z with the
# end-effector back at its start pose (arm motion alone: [goal] base_attitude_rpy_deg).
HOLD_LIMIT_DEG = 0.5
TURN_DEG = 10.0
TURN_LIMIT_DEG = 12.0
PAPER_TASK = ROOT / "tasks" / "paper_3dof.toml"


def task_name(arm: str, bus: int, reach: float, orientation: str, limit: float) -> str:
    return f"{arm}-bus{bus}-reach{round(reach * 100)}-{orientation}-{limit:g}deg"


def turn_name(arm: str, bus: int = 60) -> str:
    return f"{arm}-bus{bus}-turn{TURN_DEG:g}deg"


def _fmt(v, digits: int = 4) -> str:
    return "[" + ", ".join(f"{x:.{digits}f}" if isinstance(x, float) else str(x) for x in v) + "]"


def _start_pose(arm: Arm, bus: int) -> tuple[np.ndarray, np.ndarray]:
    """(end-effector position (3,), its attitude rpy deg (3,)) at the home pose, base unturned."""
    import rsplan
    from rsplan.core import rotation
    from rsplan.planners.spatial import load_task_model
    from rsplan.spatial.chain import frames

    text = _task_text(arm, bus, 0.3, "free", 5.0, goal=np.zeros(3), rpy=None)
    with tempfile.NamedTemporaryFile("w", suffix=".toml", dir=TASK_DIR, delete=False) as f:
        f.write(text)
    try:
        chain, _ = load_task_model(rsplan.load_task(f.name))
    finally:
        os.unlink(f.name)
    fr = frames(chain, np.radians(arm.home_deg), np.array([1.0, 0.0, 0.0, 0.0]))
    from scipy.spatial.transform import Rotation

    q = rotation.from_xyzw(Rotation.from_matrix(fr.ee_rot).as_quat())
    return np.asarray(fr.ee_pos, dtype=float), rotation.rpy_deg(q)


def _task_text(arm: Arm, bus: int, reach: float, orientation: str, limit: float, *, goal, rpy,
               expect: dict | None = None, turn_deg: float | None = None) -> str:
    name = task_name(arm.stem, bus, reach, orientation, limit) if turn_deg is None else turn_name(arm.stem, bus)
    what = (f"a reach of {reach:g} m with the end-effector's\n# attitude {orientation}" if turn_deg is None else
            f"the bus turned {turn_deg:g} deg about z by arm motion\n# alone, the end-effector back at its start pose")
    lines = ["# Benchmark task written by benchmarks/arms.py (do not edit; rerun the script): the published",
             f"# {arm.stem} ({arm.source}) on a {bus} kg bus, {what}, the base's rotation limited to {limit:g} deg.",
             f'name = "{name}"', f'model = "../../mjcf/arms/{arm.stem}_bus{bus}.xml"', "",
             "[robot]", 'base_body = "bus"', f'end_effector = "{arm.end_effector}"']
    if arm.offset_m is not None:
        lines.append(f"end_effector_offset_m = {_fmt(arm.offset_m)}")
    if arm.locked:
        lines.append("locked_joints = {" + ", ".join(f"{k} = {v:g}" for k, v in arm.locked.items()) + "}")
    lines += ["", "[start]", f"joints_deg = {_fmt(arm.home_deg)}", "base_attitude_rpy_deg = [0.0, 0.0, 0.0]", "",
              "[goal]", f"position_m = {_fmt([float(x) for x in goal], 4 if turn_deg is None else 6)}"]
    lines.append('orientation = "free"' if rpy is None else f"orientation_rpy_deg = {_fmt([float(x) for x in rpy])}")
    if turn_deg is not None:
        lines.append(f"base_attitude_rpy_deg = [0.0, 0.0, {turn_deg:.1f}]")
    lines += ["", "[limits]", f"base_rotation_deg = {limit:g}", "", "[grid]"]
    lines += [f"{k} = {v}" for k, v in GRID.items()]
    lines += ["", "[timing]", f"segment_duration_s = {SEGMENT_S[reach]:g}", "interval_s = 0.05",
              'redundancy = "auto"']
    if expect is not None:
        lines += ["", "[expect]", f'verdict = "{expect["verdict"]}"']
        if expect.get("reason") and expect["verdict"] == "unrealizable":
            lines.append(f'reason = "{expect["reason"]}"')
    return "\n".join(lines) + "\n"


def write_tasks(arms, expects: dict) -> dict[str, Path]:
    """Write tasks/arms/*.toml; name -> path. ``expects``: name -> {verdict, reason}."""
    TASK_DIR.mkdir(parents=True, exist_ok=True)
    paths = {}
    for arm in arms:
        for bus in BUSES_KG:
            pos, rpy = _start_pose(arm, bus)
            d = np.asarray(arm.direction, dtype=float)
            d /= np.linalg.norm(d)
            for reach in REACHES_M:
                goal = np.round(pos + reach * d, 4)
                for orientation in ORIENTATIONS:
                    for limit in LIMITS_DEG:
                        name = task_name(arm.stem, bus, reach, orientation, limit)
                        text = _task_text(arm, bus, reach, orientation, limit, goal=goal,
                                          rpy=np.round(rpy, 4) if orientation == "held" else None,
                                          expect=expects.get(name))
                        path = TASK_DIR / f"{name.replace('-', '_')}.toml"
                        path.write_text(text)
                        paths[name] = path
        for name, text in _hold_texts(arm, expects):
            path = TASK_DIR / f"{name.replace('-', '_')}.toml"
            path.write_text(text)
            paths[name] = path
    return paths


def _hold_texts(arm: Arm, expects: dict):
    """(name, text) of the arm's two tasks beyond the grid (HOLD_LIMIT_DEG, TURN_DEG)."""
    d = np.asarray(arm.direction, dtype=float)
    d /= np.linalg.norm(d)
    pos, rpy = _start_pose(arm, 500)
    name = task_name(arm.stem, 500, 0.6, "held", HOLD_LIMIT_DEG)
    yield name, _task_text(arm, 500, 0.6, "held", HOLD_LIMIT_DEG, goal=np.round(pos + 0.6 * d, 4), rpy=np.round(rpy, 4),
                           expect=expects.get(name))
    pos, rpy = _start_pose(arm, 60)
    name = turn_name(arm.stem, 60)
    yield name, _task_text(arm, 60, 0.3, "held", TURN_LIMIT_DEG, goal=np.round(pos, 6), rpy=np.round(rpy, 4),
                           expect=expects.get(name), turn_deg=TURN_DEG)


def _plan_once(task):
    import rsplan

    t0 = time.perf_counter()
    p = rsplan.plan(task)
    return p, time.perf_counter() - t0


def _miss_rates(arms) -> dict:
    """Per arm and orientation: the sampled reach map's miss rate at the start attitude (bus60 task)."""
    import rsplan
    from rsplan.planners.spatial import load_task_model
    from rsplan.spatial import spaces

    out = {}
    for arm in arms:
        for orientation in ORIENTATIONS:
            name = task_name(arm.stem, 60, 0.3, orientation, 5.0)
            task = rsplan.load_task(TASK_DIR / f"{name.replace('-', '_')}.toml")
            p = rsplan.plan(task)
            chain, _ = load_task_model(task)
            goal_rot = "free" if task.goal_quat is None else task.goal_quat
            mr = spaces.miss_rate(chain, p.grid, task.start_quat, goal_rot, GRID["samples"], 4 * GRID["samples"])
            out[f"{arm.stem}-{orientation}"] = {k: (float(v) if isinstance(v, (float, np.floating)) else int(v))
                                                for k, v in mr.__dict__.items()}
    return out


def _figures(report: dict, plan) -> dict:
    pred = report.get("predicted") or {}
    meas = report.get("measured") or {}
    path = report.get("path") or {}
    segs = path.get("segments") or []
    return {"verdict": report["verdict"], "reason": report["reason"], "reason_kind": report.get("reason_kind"),
            "detail": report.get("detail", ""), "failures": report.get("failures", []),
            "redundancy": path.get("redundancy"), "segments": len(segs), "path_kind": path.get("kind"),
            "planner_path": (report.get("planner_choice") or {}).get("path"),
            "ee_path_length_m": (report.get("planner_choice") or {}).get("length_m"),
            "hold_attempts": len((report.get("hold") or {}).get("attempts") or []),
            "final_base_attitude_error_deg": meas.get("final_base_attitude_error_deg"),
            "path_length_m": float(sum(s["d_linear_m"] for s in segs)) if segs else None,
            "duration_s": None if plan.trajectory is None else float(plan.trajectory.duration_s),
            "predicted_peak_deg": pred.get("base_rotation_deg_max"),
            "measured_peak_deg": meas.get("base_rotation_deg_max"),
            "meas_minus_pred_deg": meas.get("base_rotation_diff_from_predicted_deg_max"),
            "linear_momentum_max": meas.get("linear_momentum_max"),
            "angular_momentum_max": meas.get("angular_momentum_max"),
            "ee_error_m": meas.get("ee_position_error_m_max"),
            "joint_passive": sorted((report.get("sim") or {}).get("joint_passive", {}) or {}),
            "model_conversions": report.get("model_conversions", []),
            "pgrs_cells": (report.get("spaces") or {}).get("pgrs_cells")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="planning runs per task (median reported)")
    ap.add_argument("--only", choices=sorted(ARMS), help="one arm (the JSON then holds that arm only)")
    ap.add_argument("--tasks-only", action="store_true", help="write tasks/arms/*.toml and stop")
    args = ap.parse_args(argv)
    arms = [ARMS[args.only]] if args.only else list(ARMS.values())
    old = json.loads(JSON.read_text()) if JSON.exists() else {"tasks": {}}
    expects = {n: {"verdict": r["verdict"], "reason": r["reason"]} for n, r in old["tasks"].items()}
    paths = write_tasks(arms, expects)
    if args.tasks_only:
        print(f"written: {len(paths)} tasks in {TASK_DIR.relative_to(ROOT)}")
        return 0

    import rsplan
    import sim

    paper = rsplan.load_task(PAPER_TASK)
    tasks = {n: rsplan.load_task(p) for n, p in paths.items()}
    _plan_once(paper)  # warm-up: imports, numba kernels compiled or loaded from the cache
    for t in tasks.values():
        _plan_once(t)
    plan_s = {n: [] for n in tasks}
    paper_s = []
    plans = {}
    for r in range(args.repeat):
        for n, t in tasks.items():
            _, w = _plan_once(paper)
            paper_s.append(w)
            plans[n], w = _plan_once(t)
            plan_s[n].append(w)
    paper_med = float(np.median(paper_s))
    rows = {}
    with tempfile.TemporaryDirectory() as out:
        for n, p in plans.items():
            run = sim.run(p, out=out, record=False)
            fig = _figures(run.report(), p)
            med = float(np.median(plan_s[n]))
            rows[n] = {"plan_s_median": med, "plan_s_min": min(plan_s[n]), "plan_s_max": max(plan_s[n]),
                       "ratio_to_paper": med / paper_med, "stages_s": {k: float(v) for k, v in p.timings_s.items()},
                       **fig}
    result = {"machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine(),
                          "cpus": os.cpu_count()},
              "repeat": args.repeat, "paper_task": PAPER_TASK.name, "paper_plan_s_median": paper_med,
              "arms": {a.stem: {"source": a.source, "end_effector": a.end_effector,
                                "offset_m": a.offset_m, "locked_joints": a.locked, "home_deg": a.home_deg,
                                "direction": a.direction} for a in arms},
              "miss_rates": _miss_rates(arms), "tasks": rows}
    JSON.write_text(json.dumps(result, indent=1) + "\n")
    write_tasks(arms, {n: {"verdict": r["verdict"], "reason": r["reason"]} for n, r in rows.items()})
    print(f"paper task planning: {paper_med:.3f} s (median of {len(paper_s)})")
    print(f"{'task':34s} {'plan s':>7s} {'x paper':>7s} {'path m':>7s} {'dur s':>6s} {'pred deg':>9s} "
          f"{'meas deg':>9s} {'m-p deg':>8s} {'L kgm/s':>8s} {'H kgm2/s':>8s} {'ee m':>8s}  verdict")
    for n, r in rows.items():
        def g(k, f):
            return "-" if r[k] is None else format(r[k], f)
        print(f"{n:34s} {r['plan_s_median']:7.2f} {r['ratio_to_paper']:7.1f} {g('path_length_m', '7.3f')} "
              f"{g('duration_s', '6.1f')} {g('predicted_peak_deg', '9.4f')} {g('measured_peak_deg', '9.4f')} "
              f"{g('meas_minus_pred_deg', '8.1e')} {g('linear_momentum_max', '8.1e')} "
              f"{g('angular_momentum_max', '8.1e')} {g('ee_error_m', '8.1e')}  {r['verdict']}"
              + ("" if r["verdict"] != "unrealizable" else f" ({r['reason']})"))
    print(f"written: {JSON.relative_to(ROOT)}, {len(paths)} tasks in {TASK_DIR.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
