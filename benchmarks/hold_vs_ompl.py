"""Benchmark: OMPL's kinodynamic planners against rsplan on the paper task
(tasks/paper_3dof.toml) under tight base-attitude limits, side by side in one run.

    pip install ompl            # not a dependency of rsplan; without it the OMPL rows are left out
    python benchmarks/hold_vs_ompl.py [--limits 4 3 0.2] [--seeds 5] [--time-limit 30] [--quick]

For each limit L (deg) the task's [limits] base_attitude_deg becomes [-L, L] and is planned by:

* rsplan, default planner, and rsplan with ``planner = "hold"`` (reported "not available" while
  the task parser does not know that value). rsplan is deterministic: it is planned
  --rsplan-repeat times (after one untimed warm-up plan that loads the compiled kernels) for a
  median time; success = plan.realizable.
* OMPL 2.0 (PyPI ``ompl``) control-based RRT and KPIECE1 (in the 2.0 bindings ``oc.SST`` has no
  constructor), --seeds runs each, one at a time, each in a fresh process: OMPL's seed generator
  can be seeded once per process (a second ``RNG.setSeed`` is ignored with "Random number
  generation already started"). State (theta1..3, Psi0): joints in [-2 pi, 2 pi] (the model's
  hinges are unlimited), Psi0 in [-L, L]; validity: |Psi0| <= L. Controls: joint rates, each in
  [-max_rate, max_rate] (default 0.35 rad/s, the peak joint rate of rsplan's paper trajectory).
  Propagation: zero momentum, theta' = u, Psi0' = J_bm(theta) . u, exact in theta and 3-point
  Gauss-Legendre in Psi0 per step. Goal region: end-effector within --goal-tol-m and
  --goal-tol-deg of the goal pose (1 cm, 0.5 deg). KPIECE1 projects onto the end-effector (x, y).
  Success = an exact solution within --time-limit s of planner time.

Measured per run: planner time, end-effector path length (sum of |delta(x, y)| along the path,
sampled at 0.05 s or finer), peak |Psi0| (deg) on that sampling (OMPL checks validity only at
the end of each propagation step), final end-effector position (m) and attitude (deg) error.
Rows give medians over successful runs; a row with no success gives them over the approximate
solutions OMPL returns (its closest approach), marked "closest". The rsplan path also passes
the task's via point; OMPL aims at the goal directly.

Prints a markdown table and writes benchmarks/hold_vs_ompl.json (machine, versions, settings,
rows, every run). Single-threaded, one run at a time.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import importlib.metadata as md
import json
import math
import multiprocessing
import os
import platform
import re
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from rsplan.planar.kinds import make_kinematics
from rsplan.core.errors import TaskError
from rsplan.planar.kinematics import forward, generalized_jacobian, wrap_angle
from rsplan.planners.planar import load_task_model, plan
from rsplan.tasks.planar import parse_task

TASK = ROOT / "tasks" / "paper_3dof.toml"
OUT = ROOT / "benchmarks" / "hold_vs_ompl.json"
OMPL_PLANNERS = ("RRT", "KPIECE1")
GL3 = np.array([[0.5 - math.sqrt(15) / 10, 5 / 18], [0.5, 8 / 18], [0.5 + math.sqrt(15) / 10, 5 / 18]])  # nodes, weights on [0, 1]


# --- the task ------------------------------------------------------------------------------------


def task_text(limit_deg: float, planner: str | None = None) -> str:
    """The paper task's text with [limits] base_attitude_deg = [-L, L] (and a top-level planner)."""
    text = TASK.read_text(encoding="utf-8")
    text, n = re.subn(r"(\[limits\][^\[]*?base_attitude_deg\s*=\s*)\[[^\]]*\]",
                      lambda m: f"{m.group(1)}[{-limit_deg!r}, {limit_deg!r}]", text, count=1)
    if n != 1:
        raise SystemExit(f"{TASK}: no [limits] base_attitude_deg to replace")
    if planner is not None:
        first_table = re.search(r"^\[", text, flags=re.M).start()
        text = text[:first_table] + f'planner = "{planner}"\n\n' + text[first_table:]
    return text


def load(limit_deg: float, planner: str | None = None):
    """(task, kin) for limit L; TaskError when the parser refuses (e.g. an unknown planner)."""
    text = task_text(limit_deg, planner)
    origin = f"{TASK} (limits +-{limit_deg:g} deg{', planner ' + planner if planner else ''})"
    task = parse_task(text, origin, TASK.parent)
    assert np.allclose(task.limits, np.radians([-limit_deg, limit_deg])), task.limits
    chain, _ = load_task_model(task)
    return task, make_kinematics(chain)


# --- compiled kinematics for the propagator (checked against rsplan at start-up) -----------------


@njit(cache=True)
def _phi(theta, psi0, beta, T):
    """Absolute body angles phi_k = Psi0 + beta_k + (T theta)_k (loops: numba's small matrix
    products go through BLAS, which costs microseconds a call)."""
    phi = np.empty(T.shape[0])
    for k in range(T.shape[0]):
        acc = psi0 + beta[k]
        for j in range(T.shape[1]):
            acc += T[k, j] * theta[j]
        phi[k] = acc
    return phi


@njit(cache=True)
def _jbm_dot(theta, u, beta, T, hA, hB, inertia):
    """J_bm(theta) . u, with J_bm as rsplan.planar.kinematics.generalized_jacobian writes it:
    h_l = I_l + c_l sum_k (hA_kl c_k - hB_kl s_k) + s_l sum_k (hA_kl s_k + hB_kl c_k),
    J_bm = -(h T) / sum(h)."""
    phi = _phi(theta, 0.0, beta, T)
    c, s = np.cos(phi), np.sin(phi)
    m = phi.shape[0]
    hs, num = 0.0, 0.0
    for l in range(m):
        a, b = 0.0, 0.0
        for k in range(m):
            a += hA[k, l] * c[k] - hB[k, l] * s[k]
            b += hA[k, l] * s[k] + hB[k, l] * c[k]
        hl = inertia[l] + c[l] * a + s[l] * b
        hs += hl
        for j in range(T.shape[1]):
            num += hl * T[l, j] * u[j]
    return -num / hs


@njit(cache=True)
def _ee(theta, psi0, beta, T, vm, ee_offset):
    """End-effector (x, y, Psi_e unwrapped) in the centre-of-mass frame."""
    phi = _phi(theta, psi0, beta, T)
    x, y = 0.0, 0.0
    for k in range(phi.shape[0]):
        c, s = math.cos(phi[k]), math.sin(phi[k])
        x += c * vm[k, 0] - s * vm[k, 1]
        y += s * vm[k, 0] + c * vm[k, 1]
    return x, y, phi[-1] + ee_offset


@njit(cache=True)
def _step(theta, psi0, u, dt, beta, T, hA, hB, inertia):
    """Exact in theta (constant rates), 3-point Gauss-Legendre in Psi0 = integral of J_bm(theta) . u."""
    dpsi = 0.0
    for q in range(3):
        dpsi += GL3[q, 1] * _jbm_dot(theta + u * (GL3[q, 0] * dt), u, beta, T, hA, hB, inertia)
    return theta + u * dt, psi0 + dpsi * dt


class Fast:
    """J_bm(theta), one propagation step and the end-effector pose at one configuration,
    compiled: the propagator runs them thousands of times a second, where numpy's per-call cost
    would dominate."""

    def __init__(self, kin):
        ch = kin.chain
        self.n = ch.n
        self.beta = np.asarray(ch.beta, dtype=float)
        self.T = np.ascontiguousarray(kin.T, dtype=float)
        self.hA, self.hB = np.ascontiguousarray(kin.hA, dtype=float), np.ascontiguousarray(kin.hB, dtype=float)
        self.inertia = np.asarray(ch.inertias, dtype=float)
        self.vm = np.ascontiguousarray(kin.vm.vectors, dtype=float)
        self.ee_offset = float(ch.ee_offset)
        self._check(kin)

    def jbm_dot(self, theta, u):
        return _jbm_dot(np.asarray(theta, dtype=float), np.asarray(u, dtype=float), self.beta, self.T, self.hA,
                        self.hB, self.inertia)

    def ee(self, theta, psi0):
        return _ee(np.asarray(theta, dtype=float), float(psi0), self.beta, self.T, self.vm, self.ee_offset)

    def step(self, theta, psi0, u, dt):
        return _step(np.asarray(theta, dtype=float), float(psi0), np.asarray(u, dtype=float), float(dt),
                     self.beta, self.T, self.hA, self.hB, self.inertia)

    def _check(self, kin):
        rng = np.random.default_rng(0)
        for _ in range(20):
            th, p0 = rng.uniform(-math.pi, math.pi, self.n), float(rng.uniform(-0.5, 0.5))
            _, jbm = generalized_jacobian(kin, th, p0)
            pose = forward(kin, th, p0, wrap=False)
            u = rng.uniform(-1.0, 1.0, self.n)
            assert np.isclose(self.jbm_dot(th, u), jbm @ u, atol=1e-12), "compiled J_bm disagrees with rsplan"
            assert np.allclose(self.ee(th, p0), pose, atol=1e-12), "compiled forward disagrees with rsplan"


def pose_errors(pose, goal) -> tuple[float, float]:
    """(position error m, attitude error deg) of an end-effector pose against the goal."""
    return (float(math.hypot(pose[0] - goal[0], pose[1] - goal[1])),
            float(abs(math.degrees(wrap_angle(pose[2] - goal[2])))))


def path_metrics(kin, theta, psi0, goal) -> dict:
    """EE path length, peak |Psi0| and the final errors of a sampled joint-space path."""
    ee = forward(kin, np.asarray(theta), np.asarray(psi0))
    pos, att = pose_errors(ee[-1], goal)
    return {"ee_path_length_m": float(np.sum(np.hypot(*np.diff(ee[:, :2], axis=0).T))),
            "peak_psi0_deg": float(np.degrees(np.max(np.abs(psi0)))),
            "final_position_error_m": pos, "final_attitude_error_deg": att}


# --- OMPL ----------------------------------------------------------------------------------------


def ompl_version() -> str | None:
    try:
        import ompl  # noqa: F401
        from ompl import base, control  # noqa: F401
    except ImportError:
        return None
    return md.version("ompl")


def _ompl_problem(fast: Fast, task, limit: float, s: dict):
    """SimpleSetup of the kinodynamic problem: state (theta, Psi0), joint-rate controls."""
    from ompl import base as ob, control as oc
    n = fast.n
    space = ob.RealVectorStateSpace(n + 1)
    b = ob.RealVectorBounds(n + 1)
    for i in range(n):
        b.setLow(i, -2 * math.pi)
        b.setHigh(i, 2 * math.pi)
    b.setLow(n, -limit)
    b.setHigh(n, limit)
    space.setBounds(b)
    cspace = oc.RealVectorControlSpace(space, n)
    cb = ob.RealVectorBounds(n)
    cb.setLow(-s["max_rate_rad_s"])
    cb.setHigh(s["max_rate_rad_s"])
    cspace.setBounds(cb)
    si = oc.SpaceInformation(space, cspace)
    si.setStateValidityChecker(lambda st: abs(st[n]) <= limit and si.satisfiesBounds(st))

    def propagate(start, control, duration, result):
        theta, psi0 = fast.step([start[i] for i in range(n)], start[n], [control[i] for i in range(n)], duration)
        for i in range(n):
            result[i] = theta[i]
        result[n] = psi0

    si.setStatePropagator(propagate)
    si.setPropagationStepSize(s["step_s"])
    si.setMinMaxControlDuration(1, s["max_steps"])
    goal_pose, tol_m, tol_rad = task.goal_pose, s["goal_tol_m"], math.radians(s["goal_tol_deg"])

    class Goal(ob.GoalRegion):
        """Within tol_m and tol_deg of the goal pose: distance in tolerance units, threshold 1."""

        def distanceGoal(self, st):
            pos, att = pose_errors(fast.ee([st[i] for i in range(n)], st[n]), goal_pose)
            return max(pos / tol_m, math.radians(att) / tol_rad)

    class EEProjection(ob.ProjectionEvaluator):
        def getDimension(self):
            return 2

        def project(self, st, out):
            out[0], out[1], _ = fast.ee([st[i] for i in range(n)], st[n])

    proj = EEProjection(space)
    pb = ob.RealVectorBounds(2)
    pb.setLow(-10.0)
    pb.setHigh(10.0)
    proj.setBounds(pb)
    proj.inferCellSizes()  # sizes the cell vector; the 2.0 bindings refuse setCellSizes before
    for i in range(2):
        proj.setCellSizes(i, s["kpiece_cell_m"])
    space.registerDefaultProjection(proj)
    ss = oc.SimpleSetup(si)
    start = space.allocState()
    for i in range(n):
        start[i] = float(task.start_joints[i])
    start[n] = float(task.start_base_attitude)
    ss.setStartState(start)
    goal = Goal(si)
    goal.setThreshold(1.0)
    ss.setGoal(goal)
    return ss, si, (goal, proj, propagate)  # keep the Python objects alive while OMPL holds them


def _rollout(fast: Fast, path, n: int, dt_max: float):
    """The solution's controls re-integrated at dt_max or finer: joint and Psi0 samples."""
    st = path.getState(0)
    theta, psi0 = [st[i] for i in range(n)], st[n]
    ths, p0s = [np.array(theta)], [psi0]
    for k, dur in enumerate(path.getControlDurations()):
        c = path.getControl(k)
        u = [c[i] for i in range(n)]
        m = max(1, math.ceil(dur / dt_max - 1e-9))
        for _ in range(m):
            theta, psi0 = fast.step(theta, psi0, u, dur / m)
            ths.append(theta)
            p0s.append(psi0)
    last = path.getState(path.getStateCount() - 1)
    drift = max(abs(a - b) for a, b in zip(list(theta) + [psi0], [last[i] for i in range(n + 1)]))
    return np.array(ths), np.array(p0s), drift


def ompl_run(planner: str, limit_deg: float, seed: int, s: dict) -> dict:
    """One OMPL run (call in a fresh process: the seed only takes in a new one)."""
    from ompl import base as ob, control as oc, util as ou
    ou.setLogLevel(ou.LOG_ERROR)
    ou.RNG.setSeed(seed)
    task, kin = load(limit_deg)
    fast = Fast(kin)
    ss, si, _keep = _ompl_problem(fast, task, math.radians(limit_deg), s)
    ss.setPlanner(getattr(oc, planner)(si))
    t0 = time.perf_counter()
    status = ss.solve(s["time_limit_s"])
    wall = time.perf_counter() - t0
    out = {"planner": f"OMPL {planner}", "limit_deg": limit_deg, "seed": seed, "status": status.asString(),
           "success": bool(ss.haveExactSolutionPath()), "time_s": wall}
    data = ob.PlannerData(si)
    ss.getPlannerData(data)
    out["tree_states"] = int(data.numVertices())  # how far the Python propagator let the planner get
    if ss.haveSolutionPath():
        path = ss.getSolutionPath()
        theta, psi0, drift = _rollout(fast, path, fast.n, 0.05)
        out.update(path_metrics(kin, theta, psi0, task.goal_pose), duration_s=float(sum(path.getControlDurations())),
                   controls=int(path.getControlCount()), rollout_drift=drift)
    return out


def ompl_runs(limits, seeds: int, s: dict, log) -> list[dict]:
    """Every OMPL run, one at a time, each in a fresh process."""
    runs = []
    ctx = multiprocessing.get_context("spawn")
    for limit in limits:
        for planner in OMPL_PLANNERS:
            for seed in range(1, seeds + 1):
                with cf.ProcessPoolExecutor(max_workers=1, mp_context=ctx) as ex:
                    r = ex.submit(ompl_run, planner, limit, seed, s).result()
                runs.append(r)
                log(f"OMPL {planner:8s} +-{limit:g} deg seed {seed}: {r['status']}, {r['time_s']:.1f} s"
                    + (f", {r['final_position_error_m'] * 100:.2f} cm / {r['final_attitude_error_deg']:.2f} deg, "
                       f"peak {r['peak_psi0_deg']:.3f} deg" if "final_position_error_m" in r else ""))
    return runs


# --- rsplan --------------------------------------------------------------------------------------


def rsplan_runs(limit_deg: float, planner: str | None, repeat: int) -> list[dict]:
    """rsplan on limit L, ``repeat`` times (deterministic: the repeats are for the time)."""
    name = "rsplan " + (planner or "default")
    try:
        task, kin = load(limit_deg, planner)
    except TaskError as exc:
        return [{"planner": name, "limit_deg": limit_deg, "available": False, "reason": str(exc)}]
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        p = plan(task)
        wall = time.perf_counter() - t0
        r = {"planner": name, "limit_deg": limit_deg, "available": True, "success": bool(p.realizable),
             "reason": p.reason, "time_s": wall}
        tr = p.trajectory
        if tr is not None:
            r.update(path_metrics(kin, tr.theta, tr.psi0, task.goal_pose), duration_s=float(tr.duration_s),
                     peak_joint_rate_rad_s=float(np.max(np.abs(tr.theta_dot))))
        runs.append(r)
    return runs


# --- report --------------------------------------------------------------------------------------

METRICS = ("ee_path_length_m", "peak_psi0_deg", "final_position_error_m", "final_attitude_error_deg")


def summarize(runs: list[dict]) -> dict:
    """One row: success count, time median (min-max) over all runs (a failed OMPL run takes its
    whole time limit; time_s_success_median is over the successes), metric medians over the
    successful runs (over the approximate ones, marked "closest", when none succeeded)."""
    r0 = runs[0]
    row = {"planner": r0["planner"], "limit_deg": r0["limit_deg"], "available": r0.get("available", True)}
    if not row["available"]:
        return row | {"runs": 0, "successes": 0, "reason": r0["reason"],
                      "note": "this rsplan's task parser refuses it (" + r0["reason"].rsplit(": ", 1)[-1] + ")"}
    ok = [r for r in runs if r["success"]]
    times = [r["time_s"] for r in runs]
    row |= {"runs": len(runs), "successes": len(ok), "time_s_median": float(np.median(times)),
            "time_s_min": min(times), "time_s_max": max(times),
            "time_s_success_median": float(np.median([r["time_s"] for r in ok])) if ok else None}
    basis = ok or [r for r in runs if "final_position_error_m" in r]
    row["metrics_over"] = "successes" if ok else ("closest" if basis else "none")
    for k in METRICS:
        row[k] = float(np.median([r[k] for r in basis])) if basis else None
    if not ok and "reason" in r0:
        row["note"] = r0["reason"]
    return row


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


def table(rows: list[dict]) -> str:
    head = ("| planner | limit | success | time s median (min-max) | EE path m | peak abs(Psi0) deg | "
            "final pos err m | final att err deg | note |")
    lines = [head, "|" + "---|" * 9]
    for r in rows:
        if not r["available"]:
            lines.append(f"| {r['planner']} | +-{r['limit_deg']:g} | not available | | | | | | {r['note']} |")
            continue
        tag = " (closest)" if r["metrics_over"] == "closest" else ""
        lines.append(
            f"| {r['planner']} | +-{r['limit_deg']:g} | {r['successes']}/{r['runs']} | "
            f"{r['time_s_median']:.2f} ({r['time_s_min']:.2f}-{r['time_s_max']:.2f}) | "
            f"{_fmt(r['ee_path_length_m'], '.3f')}{tag} | {_fmt(r['peak_psi0_deg'], '.3f')}{tag} | "
            f"{_fmt(r['final_position_error_m'], '.2e')}{tag} | {_fmt(r['final_attitude_error_deg'], '.3g')}{tag} | "
            f"{r.get('note', '')} |")
    return "\n".join(lines)


def machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import mujoco
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "versions": {"ompl": ompl_version(), "numpy": np.__version__, "mujoco": mujoco.__version__}}


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limits", type=float, nargs="+", default=[4.0, 3.0, 0.2], help="base limits L, deg")
    ap.add_argument("--seeds", type=int, default=5, help="OMPL runs per planner and limit (seeds 1..N)")
    ap.add_argument("--time-limit", type=float, default=30.0, help="OMPL planner time per run, s")
    ap.add_argument("--quick", action="store_true", help="smoke run: 2 seeds x 5 s, 1 rsplan repeat")
    ap.add_argument("--rsplan-repeat", type=int, default=3)
    ap.add_argument("--max-rate", type=float, default=0.35, help="OMPL joint-rate bound, rad/s")
    ap.add_argument("--step", type=float, default=0.2, help="OMPL propagation step, s")
    ap.add_argument("--max-steps", type=int, default=20, help="OMPL control duration, at most this many steps")
    ap.add_argument("--goal-tol-m", type=float, default=0.01)
    ap.add_argument("--goal-tol-deg", type=float, default=0.5)
    ap.add_argument("--kpiece-cell", type=float, default=0.25, help="KPIECE1 projection cell, m")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    if args.quick:
        args.seeds, args.time_limit, args.rsplan_repeat = 2, 5.0, 1
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    s = {"time_limit_s": args.time_limit, "max_rate_rad_s": args.max_rate, "step_s": args.step,
         "max_steps": args.max_steps, "goal_tol_m": args.goal_tol_m, "goal_tol_deg": args.goal_tol_deg,
         "kpiece_cell_m": args.kpiece_cell}
    log = lambda msg: print(msg, flush=True)  # noqa: E731
    info = machine()
    log(f"{info['cpu']}, {info['cores']} cores; versions {info['versions']}")
    t0 = time.perf_counter()
    plan(load(args.limits[0])[0])  # compile or load the kernels, untimed
    warmup = time.perf_counter() - t0
    runs = []
    for limit in args.limits:
        for planner in (None, "hold"):
            rs = rsplan_runs(limit, planner, args.rsplan_repeat)
            runs += rs
            log(f"{rs[0]['planner']:14s} +-{limit:g} deg: "
                + (f"{'realizable' if rs[0]['success'] else rs[0]['reason']}, {rs[0]['time_s']:.2f} s"
                   if rs[0]["available"] else "not available"))
    if ompl_version() is None:
        log("OMPL is not installed (pip install ompl): its rows are left out")
    else:
        runs += ompl_runs(args.limits, args.seeds, s, log)
    order = ["rsplan default", "rsplan hold"] + [f"OMPL {p}" for p in OMPL_PLANNERS]
    rows = [summarize([r for r in runs if r["planner"] == name and r["limit_deg"] == limit])
            for limit in args.limits for name in order
            if any(r["planner"] == name and r["limit_deg"] == limit for r in runs)]
    print()
    print(table(rows))
    out = {"machine": info, "task": str(TASK.relative_to(ROOT)), "settings": {
        **s, "limits_deg": args.limits, "seeds": args.seeds, "rsplan_repeat": args.rsplan_repeat,
        "ompl_planners": list(OMPL_PLANNERS), "ompl_joint_bounds_rad": [-2 * math.pi, 2 * math.pi],
        "path_sampling_s": 0.05}, "rsplan_warmup_s": warmup, "rows": rows, "runs": runs}
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(f"\nwritten: {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
