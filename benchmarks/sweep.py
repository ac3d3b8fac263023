"""rsplan sweep throughput and memory: samples per second on 1 and 2 workers against
the single-run ``simulate()`` rate measured in the same run, the time of 1000 paper samples
(measured when it fits in the time given, else extrapolated from the measured rate), and peak
memory (``resource.getrusage`` maxrss of a fresh process) for 100 and 1000 samples.

Each sweep runs in its own process (``--child``), so that its maxrss is its own. The memory runs
use the paper sweep with 1 s segments (2 s of motion instead of 40 s, the same model, laws and
files): the question is whether memory grows with N, and 1000 full paper samples do not fit
in a benchmark run here. Prints a table, writes benchmarks/sweep.json with the machine's load.

Also Ray with 2 CPUs (``--backend ray``, a local cluster) and the physics floor: the rate of the
paper plant's own mj_step, which bounds what any batching can reach.

    python benchmarks/sweep.py [--samples-1 8] [--samples-2 16] [--samples-ray 16] [--full-budget-s 300]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TASK = ROOT / "tasks" / "sweeps" / "paper_3dof_sweep.toml"


def _child(task_path: str, samples: int, workers: int, out: str, backend: str = "local") -> None:
    sys.path.insert(0, str(ROOT))
    from rsplan.tasks.planar import load_task
    from sim.campaign.sweep import run_sweep

    task = load_task(task_path)
    t0 = time.perf_counter()
    r = run_sweep(task, out, samples=samples, workers=workers, backend=backend)
    total = time.perf_counter() - t0
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps({"backend": backend, "samples": samples, "workers": workers, "wall_s": r["wall_s"],
                      "total_s": total, "samples_per_s": r["samples_per_s"], "maxrss_mb": rss_mb,
                      "passed": r["passed"]}))


def _sweep(task_path: Path, samples: int, workers: int, backend: str = "local") -> dict:
    """One sweep in its own process. ``wall_s`` (and the rate) count from the campaign's start, after
    planning and, for Ray, after the local cluster is up; ``total_s`` counts the plan and the
    cluster's start too."""
    with tempfile.TemporaryDirectory() as out:
        got = subprocess.run([sys.executable, __file__, "--child", str(task_path), str(samples), str(workers), out,
                              backend], capture_output=True, text=True, check=True)
    return json.loads(got.stdout.strip().splitlines()[-1])


def _step_floor(repeats: int = 5, steps: int = 5000) -> dict:
    """The physics alone: the paper plant's mj_step (RK4, 1 ms, the task's own settings) in a C
    loop of steps, best of ``repeats``; what 1000 samples of the task cost on 2 cores at that rate."""
    sys.path.insert(0, str(ROOT))
    import mujoco
    import mujoco.rollout

    from rsplan.planners.planar import plan
    from rsplan.tasks.planar import load_task
    from sim.campaign.sweep import _spec
    from sim.campaign.batch import Campaign

    task = load_task(TASK)
    c = Campaign(plan(task), _spec(task, 1, None), 1)
    m, d = c.plant.model, mujoco.MjData(c.plant.model)
    state = np.zeros((1, c.nstate))
    mujoco.mj_getState(m, d, state[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        mujoco.rollout.rollout(m, d, state, c.table.ctrl[None, :steps], control_spec=int(mujoco.mjtState.mjSTATE_CTRL),
                               nstep=steps)
        best = min(best, (time.perf_counter() - t0) / steps)
    return {"step_us": best * 1e6, "steps_per_sample": c.nsteps, "integrator": int(m.opt.integrator),
            "floor_1000_samples_2_cores_s": 1000 * c.nsteps * best / 2}


def _single_rate(repeats: int = 3) -> dict:
    sys.path.insert(0, str(ROOT))
    from rsplan.planners.planar import plan
    from rsplan.tasks.planar import load_task
    from sim.physics.execute import simulate

    p = plan(load_task(TASK))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        simulate(p)
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    return {"simulate_s": times, "median_s": med, "samples_per_s": 1.0 / med}


def _short_task(folder: Path) -> Path:
    text = TASK.read_text().replace("segment_duration_s = 20.0", "segment_duration_s = 1.0").replace(
        'model = "../../mjcf/', f'model = "{ROOT}/mjcf/')
    path = folder / "paper_3dof_sweep_short.toml"
    path.write_text(text)
    return path


def _load() -> dict:
    one, five, fifteen = os.getloadavg()
    return {"load_1min": one, "load_5min": five, "load_15min": fifteen, "cpus": os.cpu_count()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples-1", type=int, default=8, help="paper samples timed on 1 worker")
    ap.add_argument("--samples-2", type=int, default=16, help="paper samples timed on 2 workers")
    ap.add_argument("--samples-ray", type=int, default=16, help="paper samples timed on Ray, 2 CPUs (0: skip)")
    ap.add_argument("--full-budget-s", type=float, default=300.0, help="time 1000 paper samples if they fit in it")
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "sweep.json"))
    args = ap.parse_args(argv)
    load_before = _load()
    single = _single_rate()
    rows = [_sweep(TASK, args.samples_1, 1), _sweep(TASK, args.samples_2, 2)]
    if args.samples_ray:
        rows.append(_sweep(TASK, args.samples_ray, 2, "ray"))
    floor = _step_floor()
    for r in rows:
        r["vs_single"] = r["samples_per_s"] / single["samples_per_s"]
        r["goal"] = 0.8 * r["workers"]
        r["meets_goal"] = r["vs_single"] >= r["goal"]
    best = max(r["samples_per_s"] for r in rows if r["backend"] == "local")
    full = {"samples": 1000, "workers": 2, "extrapolated_s": 1000 / best, "measured": None, "physics_floor": floor}
    if full["extrapolated_s"] <= args.full_budget_s:
        full["measured"] = _sweep(TASK, 1000, 2)
    with tempfile.TemporaryDirectory() as tmp:
        short = _short_task(Path(tmp))
        memory = [_sweep(short, n, 2) for n in (100, 1000)]
    report = {"task": str(TASK.relative_to(ROOT)), "single_run": single, "sweep": rows, "paper_1000": full,
              "memory_short_task": memory, "load_before": load_before, "load_after": _load(),
              "python": sys.version.split()[0]}
    Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    _print(report)
    return 0


def _print(r: dict) -> None:
    s = r["single_run"]
    print(f"single run simulate(): {s['median_s']:.3f} s median -> {s['samples_per_s']:.3f} samples/s")
    print(f"{'backend':>7} {'workers':>7} {'samples':>7} {'wall s':>8} {'total s':>8} {'samples/s':>10} "
          f"{'x single':>9} {'goal':>5} {'maxrss MB':>10}")
    for x in r["sweep"]:
        print(f"{x['backend']:>7} {x['workers']:>7} {x['samples']:>7} {x['wall_s']:>8.2f} {x['total_s']:>8.2f} "
              f"{x['samples_per_s']:>10.3f} {x['vs_single']:>9.2f} {x['goal']:>5.1f} {x['maxrss_mb']:>10.0f}")
    f = r["paper_1000"]
    if f["measured"]:
        print(f"1000 paper samples on 2 workers: {f['measured']['wall_s']:.1f} s (measured)")
    else:
        print(f"1000 paper samples on 2 workers: about {f['extrapolated_s']:.0f} s (extrapolated from the 2-worker rate)")
    fl = r["paper_1000"]["physics_floor"]
    print(f"physics alone: {fl['step_us']:.1f} us per step (integrator {fl['integrator']}), "
          f"{fl['steps_per_sample']} steps a sample: 1000 samples on 2 cores take at least "
          f"{fl['floor_1000_samples_2_cores_s']:.0f} s")
    for m in r["memory_short_task"]:
        print(f"memory, {m['samples']} samples (1 s segments), 2 workers: maxrss {m['maxrss_mb']:.0f} MB, "
              f"{m['wall_s']:.1f} s")
    print(f"load average before {r['load_before']['load_1min']:.2f}, after {r['load_after']['load_1min']:.2f} "
          f"({r['load_before']['cpus']} cpus)")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        _child(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5], *sys.argv[6:7])
        sys.exit(0)
    sys.exit(main())
