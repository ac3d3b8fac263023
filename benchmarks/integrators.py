"""Integrator choice, by measurement: RK4 vs implicitfast at 1 ms and 0.25 ms on the paper task.

For each setting the paper plan is executed with :func:`sim.physics.execute.simulate` (same controller,
same plan) and the run's figures are taken from :func:`sim.physics.measure.measure`: the largest linear
and angular momentum (conserved exactly by the physics, so any value is integration error), the
largest difference between the measured and the predicted base attitude, the end-effector
position error, and the wall time (best of ``--repeat`` runs) with its real-time factor.

Usage: python benchmarks/integrators.py [--repeat N] [--json PATH]
Prints a table and writes benchmarks/integrators.json.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

SETTINGS = [("RK4", 1e-3), ("RK4", 2.5e-4), ("implicitfast", 1e-3), ("implicitfast", 2.5e-4)]


def measure_setting(p, integrator: str, dt: float, repeat: int) -> dict:
    from sim.physics.execute import simulate
    from sim.physics.measure import measure

    walls = []
    result = None
    for _ in range(repeat):
        result = simulate(p, integrator=integrator, timestep_s=dt)
        walls.append(result.wall_s)
    m = measure(result)
    wall = min(walls)
    return {
        "integrator": integrator,
        "timestep_s": dt,
        "steps": result.steps,
        "linear_momentum_max": m.linear_momentum_max,
        "angular_momentum_max": m.angular_momentum_max,
        "diff_from_predicted_deg_max": math.degrees(m.diff_from_predicted_max),
        "ee_position_error_m_max": m.ee_position_error_max,
        "joint_error_deg_max": math.degrees(m.joint_error_max),
        "wall_s": wall,
        "wall_s_all": walls,
        "step_s": min(result.timings_s.get("step", wall), wall),
        "real_time_factor": result.steps * dt / wall,
    }


def table(rows: list[dict]) -> str:
    head = ("| integrator | dt (ms) | max abs P (kg m/s) | max abs L (kg m^2/s) | max diff from prediction (deg) "
            "| max EE error (m) | wall (s) | real-time factor |")
    lines = [head, "|" + "---|" * 8]
    for r in rows:
        lines.append(f"| {r['integrator']} | {r['timestep_s'] * 1e3:g} | {r['linear_momentum_max']:.2e} | "
                     f"{r['angular_momentum_max']:.2e} | {r['diff_from_predicted_deg_max']:.2e} | "
                     f"{r['ee_position_error_m_max']:.2e} | {r['wall_s']:.2f} | {r['real_time_factor']:.0f}x |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per setting; the best wall time is kept")
    ap.add_argument("--json", default=str(HERE / "integrators.json"))
    args = ap.parse_args(argv)

    import mujoco

    from rsplan.tasks.examples import paper_task
    from rsplan.planners.planar import plan

    p = plan(paper_task(), compute_spaces=False)
    rows = []
    for integrator, dt in SETTINGS:
        rows.append(measure_setting(p, integrator, dt, args.repeat))
        print(f"  {integrator} {dt * 1e3:g} ms: done", file=sys.stderr)
    print(table(rows))
    out = {
        "task": p.task.name,
        "simulated_s": p.trajectory.duration_s,
        "repeat": args.repeat,
        "machine": {"platform": platform.platform(), "python": platform.python_version(),
                    "cpus": os.cpu_count(), "mujoco": mujoco.__version__},
        "rows": rows,
    }
    Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    print(f"written {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
