"""rsplan against its floor, both sides measured in the same run, side by side.

    python benchmarks/floor.py [--repeat 5] [--sweep-samples 8] [--quick]

The floor of a run is what no tool can avoid: a fresh Python process importing numpy, SciPy and
MuJoCo and running a bare ``mujoco.rollout`` of the same model and steps, timed as one process (the paper MJCF at its RK4
1 ms step for the task's 40 s, one thread), with contacts off as the run executes it: the file's
collision geoms are layered so that no pair can touch (rsplan rules the pairs out by their
heights), and a run turns contacts on only for the pairs a plan declares. The rollout with the
file's contacts on (MuJoCo's collision detection at every step) is measured beside it. Measured here, interleaved with the runs:

- ``rsplan run --no-record`` on the paper task (a fresh process, wall time): goal 1.5x its floor;
- ``rsplan run`` with both recordings: goal 2x its floor;
- ``rsplan sweep`` of the paper sweep on 1 and 2 workers: the cost of one more sample (the slope
  between N and 2N samples, so the plan and the files made once drop out) against the bare
  rollout of the same perturbed models on the same number of threads: goal 1.2x.

Where the rest goes, stage by stage: the imports of the run's modules beyond the floor's (a fresh
process), the planner's stages and the simulation's (the report's ``timings_s``), the rest
(argument parsing, the report, the files). Prints the tables and writes benchmarks/floor.json.
Python writes its bytecode here as a user's does (PYTHONDONTWRITEBYTECODE is unset), after one
warm-up run of each command.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER_MJCF = ROOT / "mjcf" / "ffsm_3dof.xml"
SWEEP_TASK = ROOT / "tasks" / "sweeps" / "paper_3dof_sweep.toml"
GOALS = {"run_no_record": 1.5, "run_record": 2.0, "sweep_per_sample": 1.2}
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
ENV["PYTHONPATH"] = str(ROOT)
RUN_IMPORTS = ("sim.cli.main", "rsplan.pipeline", "sim.api", "sim.physics.execute", "sim.physics.measure")


def _wall(argv, cwd=None) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, cwd=cwd, env=ENV, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def _py(code: str) -> dict:
    out = subprocess.run([sys.executable, "-c", code], env=ENV, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


BARE_ROLLOUT = """
import json, time, numpy as np, scipy, mujoco, mujoco.rollout
m = mujoco.MjModel.from_xml_path({path!r})
m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
m.opt.timestep = 0.001
if {contacts_off!r}:
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
d = mujoco.MjData(m)
full = mujoco.mjtState.mjSTATE_FULLPHYSICS
s = np.zeros(mujoco.mj_stateSize(m, full))
mujoco.mj_getState(m, d, s, full)
ts = []
for _ in range({repeat}):
    t0 = time.perf_counter()
    mujoco.rollout.rollout(m, d, s[None], np.zeros((1, {steps}, m.nu)), nstep={steps})
    ts.append(time.perf_counter() - t0)
print(json.dumps({{"rollout_s": sorted(ts)[len(ts) // 2]}}))
"""

RUN_STAGES = """
import json, sys, time
sys.path.insert(0, {root!r})
t0 = time.perf_counter()
import numpy, scipy, mujoco
t1 = time.perf_counter()
for name in {imports!r}:
    __import__(name)
t2 = time.perf_counter()
import rsplan
from sim.api import run
task = rsplan.load_task({task!r})
t3 = time.perf_counter()
r = run(task, out={out!r}, record=False)
t4 = time.perf_counter()
rep = r.report()
print(json.dumps({{"floor_imports_s": t1 - t0, "run_imports_s": t2 - t1, "task_s": t3 - t2, "run_s": t4 - t3,
                   "plan": rep["timings_s"], "sim": rep["sim"]["timings_s"],
                   "kernels_loaded": "numba" in sys.modules}}))
"""


def single_run(repeat: int, tmp: Path) -> dict:
    """The run against its floor, ``repeat`` rounds interleaved: each round times the floor as one
    fresh process (the imports, the model, one bare rollout: what ``floor_s`` is) and then both
    runs, so that a machine whose speed drifts between rounds (a shared host's does, by 40 %
    within minutes) slows both sides alike; a ratio is the median of the rounds' ratios. The
    floor's two parts are also measured apart (``floor_imports_s``, a fresh process's imports;
    ``bare_rollout_s``, the median of warm rollouts in one process)."""
    rsplan = [sys.executable, "-m", "sim"]
    floor_cmd = [sys.executable, "-c", "import numpy, scipy, mujoco"]
    floor_process = [sys.executable, "-c", BARE_ROLLOUT.format(path=str(PAPER_MJCF), repeat=1, steps=40000,
                                                               contacts_off=True)]
    for argv in (floor_cmd, floor_process, rsplan + ["run", "--no-record", "--out", str(tmp / "w")],
                 rsplan + ["run", "--out", str(tmp / "w")]):
        _wall(argv, cwd=tmp)  # warm-up: bytecode written, numba's cache (if any kernel runs) filled
    rows = {"floor_imports": [], "floor_process": [], "run_no_record": [], "run_record": []}
    for i in range(repeat):
        rows["floor_imports"].append(_wall(floor_cmd, cwd=tmp))
        rows["floor_process"].append(_wall(floor_process, cwd=tmp))
        rows["run_no_record"].append(_wall(rsplan + ["run", "--no-record", "--out", str(tmp / f"n{i}")], cwd=tmp))
        rows["run_record"].append(_wall(rsplan + ["run", "--out", str(tmp / f"r{i}")], cwd=tmp))
    bare = _py(BARE_ROLLOUT.format(path=str(PAPER_MJCF), repeat=max(3, repeat), steps=40000, contacts_off=True))["rollout_s"]
    bare_contacts = _py(BARE_ROLLOUT.format(path=str(PAPER_MJCF), repeat=max(3, repeat), steps=40000,
                                            contacts_off=False))["rollout_s"]
    med = {k: statistics.median(v) for k, v in rows.items()}
    ratios = {k: statistics.median(r / f for r, f in zip(rows[k], rows["floor_process"]))
              for k in ("run_no_record", "run_record")}
    stages = [_py(RUN_STAGES.format(root=str(ROOT), imports=RUN_IMPORTS, task=str(ROOT / "tasks" / "paper_3dof.toml"),
                                    out=str(tmp / f"s{i}"))) for i in range(max(1, repeat // 2))]
    return {"floor_imports_s": med["floor_imports"], "bare_rollout_s": bare, "floor_s": med["floor_process"],
            "bare_rollout_contacts_on_s": bare_contacts,
            "run_no_record_s": med["run_no_record"], "run_record_s": med["run_record"],
            "ratio_run_no_record": ratios["run_no_record"], "ratio_run_record": ratios["run_record"],
            "rounds": repeat, "ratios_by_round": {k: [round(r / f, 3) for r, f in zip(rows[k], rows["floor_process"])]
                                                  for k in ("run_no_record", "run_record")},
            "spread_s": {k: [min(v), max(v)] for k, v in rows.items()}, "stages": _median_stages(stages)}


def _median_stages(rows: list[dict]) -> dict:
    out = {}
    for key in ("floor_imports_s", "run_imports_s", "task_s", "run_s"):
        out[key] = statistics.median(r[key] for r in rows)
    for part in ("plan", "sim"):
        out[part] = {k: statistics.median(r[part][k] for r in rows) for k in rows[0][part]}
    out["kernels_loaded"] = any(r["kernels_loaded"] for r in rows)
    out["notes"] = {**{f"plan: {k}": v for k, v in BESIDE.items()}, **{f"sim: {k}": v for k, v in SIM_NOTES.items()}}
    out["beside"] = [f"plan: {k}" for k in BESIDE]  # not on the run's path: left out of "the rest"
    return out


SWEEP_CHILD = """
import json, sys, time
sys.path.insert(0, {root!r})
import numpy as np, mujoco, mujoco.rollout
from rsplan.tasks.planar import load_task
from rsplan.planners.planar import plan
from sim.campaign.sweep import run_sweep
from sim.campaign.batch import Campaign
from sim.campaign.sweep import _spec
task = load_task({task!r})
walls = {{}}
for n in ({n}, {n2}):
    r = run_sweep(task, {out!r} + f"/{{n}}", samples=n, workers={workers})
    walls[n] = r["wall_s"]
c = Campaign(plan(task), _spec(task, {n2}, None), {workers})
plants = [c.sample_plant(i)[0] for i in range({n2})]
state0 = np.stack([c.start(p, {{}}, c.datas[0])[0] for p in plants])
ts = []
for _ in range(2):
    t0 = time.perf_counter()
    for k in range(0, {n2}, c.batch):
        c.rollout([p.model for p in plants[k:k + c.batch]], state0[k:k + c.batch])
    ts.append(time.perf_counter() - t0)
print(json.dumps({{"walls": walls, "bare_s": min(ts), "batch": c.batch}}))
"""


def sweep(workers: int, n: int, tmp: Path) -> dict:
    """The marginal cost of a sample, (wall(2n) - wall(n)) / n, against the bare rollout of the
    same 2n perturbed models on the same threads, batched as the sweep batches them."""
    r = _py(SWEEP_CHILD.format(root=str(ROOT), task=str(SWEEP_TASK), n=n, n2=2 * n, out=str(tmp / f"sw{workers}"),
                               workers=workers))
    walls = {int(k): v for k, v in r["walls"].items()}
    per_sample = (walls[2 * n] - walls[n]) / n
    bare = r["bare_s"] / (2 * n)
    fixed = walls[n] - n * per_sample
    return {"workers": workers, "samples": [n, 2 * n], "wall_s": walls, "per_sample_s": per_sample,
            "bare_per_sample_s": bare, "ratio": per_sample / bare, "fixed_s": fixed, "batch": r["batch"],
            "thousand_samples_s": fixed + 1000 * per_sample}


def machine() -> dict:
    import mujoco
    import numpy
    import scipy

    load = os.getloadavg()
    return {"platform": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version(),
            "mujoco": mujoco.__version__, "numpy": numpy.__version__, "scipy": scipy.__version__,
            "loadavg_1_5_15": [round(x, 2) for x in load]}


# Stages that run on the lane beside the rollout (sim.physics.beside): timed there, not on the run's path.
BESIDE = {"cross_check": " (on the second thread, beside the rollout)"}
SIM_NOTES = {"control": " (the first segment's; the others beside the rollout)",
             "step": " (the rollout; each chunk measured beside the next)"}


def _table(single: dict, sweeps: list[dict]) -> str:
    s = single
    lines = ["| what | rsplan s | floor s | ratio | goal |", "|---|---|---|---|---|",
             f"| `rsplan run --no-record` (paper task) | {s['run_no_record_s']:.3f} | {s['floor_s']:.3f} | "
             f"{s['ratio_run_no_record']:.2f} | {GOALS['run_no_record']} |",
             f"| `rsplan run` (both recordings) | {s['run_record_s']:.3f} | {s['floor_s']:.3f} | "
             f"{s['ratio_run_record']:.2f} | {GOALS['run_record']} |"]
    for w in sweeps:
        lines.append(f"| sweep, per sample, {w['workers']} worker{'s' if w['workers'] > 1 else ''} | "
                     f"{w['per_sample_s']:.3f} | {w['bare_per_sample_s']:.3f} | {w['ratio']:.2f} | "
                     f"{GOALS['sweep_per_sample']} |")
    st = s["stages"]
    lines += ["", f"floor: one process, {s['floor_s']:.3f} s (median of {s['rounds']} rounds; ratios are the "
                  f"rounds' medians); apart: imports {s['floor_imports_s']:.3f} s, warm bare rollout {s['bare_rollout_s']:.3f} s "
                  f"(with the file's contacts on: {s['bare_rollout_contacts_on_s']:.3f} s)", "",
              "| stage of `rsplan run --no-record` | s |", "|---|---|",
              f"| numpy, SciPy, MuJoCo imports (the floor's) | {st['floor_imports_s']:.3f} |",
              f"| rsplan's and sim's modules | {st['run_imports_s']:.3f} |",
              f"| reading the task | {st['task_s']:.3f} |"]
    lines += [f"| plan: {k}{BESIDE.get(k, '')} | {v:.3f} |" for k, v in st["plan"].items()]
    lines += [f"| sim: {k}{SIM_NOTES.get(k, '')} | {v:.3f} |" for k, v in st["sim"].items()]
    on_path = {k: v for k, v in st["plan"].items() if k not in BESIDE}
    rest = st["run_s"] - sum(on_path.values()) - sum(st["sim"].values())
    lines.append(f"| the rest of sim.api.run (verdict, report, files) | {rest:.3f} |")
    lines.append(f"\nnumba loaded: {st['kernels_loaded']}")
    for w in sweeps:
        lines.append(f"sweep {w['workers']} worker(s): fixed {w['fixed_s']:.2f} s, 1000 samples ~ "
                     f"{w['thousand_samples_s']:.0f} s (batch {w['batch']})")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--sweep-samples", type=int, default=16, help="N: the sweeps run N and 2N samples")
    ap.add_argument("--quick", action="store_true", help="2 repeats, 4 sweep samples (a smoke run)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "floor.json"))
    a = ap.parse_args()
    repeat, n = (2, 8) if a.quick else (a.repeat, a.sweep_samples)
    before = machine()
    with tempfile.TemporaryDirectory(prefix="rsplan-floor-") as tmp:
        single = single_run(repeat, Path(tmp))
        sweeps = [sweep(w, n, Path(tmp)) for w in (1, 2)]
    result = {"machine": before, "loadavg_after": [round(x, 2) for x in os.getloadavg()], "goals": GOALS,
              "single_run": single, "sweeps": sweeps}
    print(_table(single, sweeps))
    if not a.quick:
        Path(a.out).write_text(json.dumps(result, indent=2) + "\n")
        print(f"\nwrote {a.out}")


if __name__ == "__main__":
    main()
