"""Every figure the README quotes outside its generated tables, computed now.

    python docs/readme_figures.py

The README's generated tables come from their own scripts: the suite table from
``rsplan verify --markdown FILE``, Performance from ``benchmarks/run.py`` and
``benchmarks/perf_markdown.py``, the integrator table from ``benchmarks/integrators.py``. This
script prints the rest, grouped by the README section they appear in, so that each can be
checked against a fresh run (planning and MuJoCo runs of the suite's tasks, no recordings).
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from rsplan.planar.attitude import Annulus
from rsplan.planar.drift import a5_sweep
from rsplan.core.grid import GridSpec
from rsplan.planners.planar import plan
from rsplan.planar.spaces import spaces
from rsplan.tasks.planar import load_task
from rsplan.timing.quintic import a5_nonnegative_range
from rsplan.planar.trajectory import segment_distance
from sim.physics.execute import simulate
from sim.runs.planar import run as run_task

TASKS = ROOT / "tasks"


def _run(name: str, out: Path, planner: str | None = None) -> dict:
    task = load_task(TASKS / f"{name}.toml")
    if planner:
        import dataclasses

        task = dataclasses.replace(task, planner=planner)
    return run_task(task, out, record=False)


def _peak(block) -> float:
    b = block["base_attitude_deg"]
    return max(abs(b["min"]), abs(b["max"]))


def paper(out: Path):
    r = _run("paper_3dof", out)
    vm, s, m = r["vm"], r["start"], r["measured"]
    print("## How the method is implemented / Reproduction")
    print(f"  VM b0, l1, l2, l3: {vm['b0_m']:.12f}, " + ", ".join(f"{x:.12f}" for x in vm["links_m"]) + " m"
          f"  (10/7 = {10 / 7:.12f}, 122/63 = {122 / 63:.12f}, 125/63 = {125 / 63:.12f})")
    print(f"  start pose: ({s['pose'][0]:.6f} m, {s['pose'][1]:.6f} m, {s['pose'][2]:.4f} deg)")
    print("  start range: " + ", ".join(f"[{lo:.4f}, {hi:.4f}]" for lo, hi in s["base_attitude_ranges_deg"]) + " deg")
    print("  goal range: " + ", ".join(f"[{lo:.4f}, {hi:.4f}]" for lo, hi in r["goal"]["base_attitude_ranges_deg"]))
    print(f"  practical range: {r['practical_range_deg']}")
    print(f"  cells: {r['cells']}")
    for i, sg in enumerate(r["path"]["segments"]):
        a = sg["coefficients"]
        print(f"  segment {i + 1}: d_linear {sg['d_linear_m']:.6f} m, d_angular {sg['d_angular_deg']:.4f} deg, "
              f"a2 {a[2]:.6g}, a3 {a[3]:.6g}, a4 {a[4]:.5g}")
    pb = r["predicted"]["base_attitude_deg"]
    print(f"  predicted base attitude: [{pb['min']:.4f}, {pb['max']:.4f}] deg")
    print(f"  rho: {r['grid']['cell_size'][0] / np.radians(r['grid']['cell_size'][2]):.3f} m/rad")
    print("## Physical verification: the paper run")
    ba = m["base_attitude_deg"]
    print(f"  base attitude [{ba['min']:.6f}, {ba['max']:.6f}] deg (predicted [{pb['min']:.6f}, {pb['max']:.6f}])")
    print(f"  largest difference from the prediction {m['diff_from_predicted_deg_max']:.2g} deg")
    print(f"  max |P| {m['linear_momentum_max']:.2g} kg m/s, max |L| {m['angular_momentum_max']:.2g} kg m^2/s")
    print(f"  tilt {m['tilt_deg_max']:.2g} deg, CoM drift {m['com_drift_m_max']:.2g} m, "
          f"joint error {m['joint_error_deg_max']:.2g} deg")
    print(f"  end-effector error {m['ee_position_error_m_max']:.2g} m, {m['ee_attitude_error_deg_max']:.2g} deg")
    print(f"  Fig. 45 deflection: {_peak(m):.3f} deg")


def _path_parameter(p, t):
    """Sample times -> s = segment index + the fraction of it covered, by the plan's profiles."""
    s = np.empty_like(t)
    segs = p.trajectory.segments
    for i, sg in enumerate(segs):
        end = sg.t0 + sg.profile.duration_s
        sel = (t >= sg.t0) & ((t < end) | (i == len(segs) - 1))
        s[sel] = i + sg.profile.progress(t[sel] - sg.t0)
    return s


def a5_spread():
    """Psi0 at equal arc length across a5: in prediction (rsplan.planar.drift.a5_sweep) and in MuJoCo."""
    import dataclasses

    base = plan(load_task(TASKS / "paper_3dof.toml"), with_cross_check=False)
    tm = base.task.timing
    sw = a5_sweep(base.kin, base.waypoints, base.task.start_joints, base.task.start_base_attitude,
                  duration_s=tm.segment_duration_s, interval_s=tm.interval_s)
    ranges = [a5_nonnegative_range(segment_distance(a, b), tm.segment_duration_s, tm.interval_s)
              for a, b in zip(base.waypoints[:-1], base.waypoints[1:])]
    lo, hi = max(r[0] for r in ranges), min(r[1] for r in ranges)
    runs = {}
    for a5 in (lo, 0.0, hi):
        p = plan(dataclasses.replace(base.task, timing=dataclasses.replace(tm, a5=a5)), with_cross_check=False)
        r = simulate(p)
        runs[a5] = (_path_parameter(p, r.t), r.base_attitude)
    s_ref, b_ref = runs[0.0]
    worst = 0.0
    for a5, (s, b) in runs.items():
        for i in range(len(base.waypoints) - 1):
            sel = (s_ref >= i) & (s_ref <= i + 1)
            keep = np.concatenate([[True], np.diff(s_ref[sel]) > 0])
            spline = CubicSpline(s_ref[sel][keep], b_ref[sel][keep])
            mine = (s >= i) & (s <= i + 1)
            worst = max(worst, float(np.max(np.abs(spline(s[mine]) - b[mine]))))
    print("## Attitude-aware planning / Reproduction (Eq. 41)")
    print(f"  Psi0 spread at equal arc length across the admissible a5: prediction {np.degrees(sw.spread):.1e} deg, "
          f"MuJoCo {np.degrees(worst):.1e} deg")


def chains(out: Path):
    print("## General planar manipulators")
    lim = plan(load_task(TASKS / "ffsm_4dof_limits.toml")).joint_limits.report()["membership"]
    print(f"  limited 4-DOF certified membership: miss rate {100 * lim['miss_rate']:.2f} % "
          f"({lim['missed']} of {lim['members_dense']} members, {lim['cells_tested']} cells)")
    r = _run("limits_detour", out)
    print(f"  limits_detour margin: planned {r['joint_limits']['path_margin_deg']:.4f} deg, "
          f"measured {r['measured']['joint_limit_margin_deg_min']:.4f} deg")
    c = plan(load_task(TASKS / "singular_margin.toml")).constraints.report()
    print(f"  singular_margin ({c['min_singular_value']:g}): {c['cells_removed']} cells removed, "
          f"path keeps >= {c['path_min_singular_value']:.3f}")
    for model, a, b in (("4-DOF", "ffsm_4dof_reach", "ffsm_4dof_min_base_rotation"),
                        ("6-DOF", "ffsm_6dof_reach", "ffsm_6dof_min_base_rotation")):
        pa, pb = _peak(_run(a, out)["measured"]), _peak(_run(b, out)["measured"])
        print(f"  {model}: pinv {pa:.4f} deg, min_base_rotation {pb:.4f} deg, saved {100 * (1 - pb / pa):.1f} %")


def case_b():
    """Case B of §IV.B.5 (b0 = 1.5 m, l1 = l2 = l3 = 2 m, practical range [0, 90 deg]): every
    Psi_e section of PGRS is the intersection of the disks |p - B(q)| <= 4 over the arc, of GRS
    the disk of radius 2.5, so the volume ratio is an area ratio. The intersection is star-shaped
    about the origin, its radius along phi the smallest of r_q(phi) = 1.5 cos(phi - q) +
    sqrt(16 - 2.25 sin^2(phi - q)) over q, which falls with |phi - q|: reached at an end of the
    arc, or at q = phi + pi when that lies on it. Its area by quadrature (2e6 directions)."""
    def radius(d):
        d = (d + np.pi) % (2 * np.pi) - np.pi
        return 1.5 * np.cos(d) + np.sqrt(16 - 2.25 * np.sin(d) ** 2)

    phi = np.linspace(-np.pi, np.pi, 2_000_001)[:-1]
    anti = (phi + np.pi) % (2 * np.pi)
    r = np.minimum(radius(phi), radius(phi - np.pi / 2))
    r = np.where(anti <= np.pi / 2, np.minimum(r, radius(np.pi)), r)
    exact = np.pi * np.mean(r ** 2) / (np.pi * 2.5 ** 2)
    an = Annulus(L0=1.5, gamma0=0.0, last=np.array([2.0, 0.0]), ee_offset=0.0, r_in=0.0, r_out=4.0)
    sp = spaces(GridSpec(), an, (0.0, np.pi / 2))
    print("## Reproduction: Case B")
    print(f"  PGRS/GRS: exact {exact:.5f}, 80^3 grid {sp.pgrs.sum() / sp.grs.sum():.4f} (the paper: 1.5607)")


def main():
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        paper(out)
        a5_spread()
        chains(out)
        case_b()


if __name__ == "__main__":
    main()
