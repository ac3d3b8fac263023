"""Benchmark: three ways to keep a free-floating bus's rotation within its limit while a 6/7-joint
arm moves its end-effector to a goal, side by side on the same spatial tasks: the reaction null
space, rsplan's hold planner, and OMPL's kinodynamic planners.

    python benchmarks/spatial_hold.py [--seeds 3] [--time-limit 10] [--quick] [--ompl-python PY]

OMPL is not a dependency of rsplan. The OMPL runs are subprocesses of ``--ompl-python``: by default
the current interpreter if it imports ompl, else /tmp/ompl_helper/venv/bin/python where that
exists (a Python 3.11 venv with ``pip install ompl numpy scipy "mujoco==4.0.1" numba`` and
``pip install -e . --no-deps``); with neither, the OMPL rows are "not available".

Tasks (tasks/arms/, written by benchmarks/arms.py), three groups:

* the light-bus (60 kg) 0.3 m reaches at 5 deg, end-effector attitude held and free (6 tasks);
* the heavy-bus (500 kg) 0.6 m reach, attitude held, at 0.5 deg (3 tasks);
* the 10 deg turn of the light bus about z, the end-effector back at its start pose (3 tasks; the
  goal includes the base attitude, task.goal_base_quat).

Methods, per task:

* null space: rsplan's straight-line Cartesian path (planner "paper") with joint rates by
  redundancy "min_base_rotation", the reaction null space, where the arm has joints to spare
  (a 6-joint arm with the attitude held has none: redundancy "pinv" there, and the row says so).
  Solved = the plan is realizable and its predicted base rotation (and per-axis attitude, where the
  task limits it) within the task's limits. It cannot aim the base: no run on the turn tasks.
* rsplan hold: planner "hold". Solved = plan.realizable.
* OMPL RRT and KPIECE1 (control-based, OMPL 2.0's Python bindings; their SST has no constructor
  there), --seeds runs each, one at a time, each in a fresh process (OMPL's seed can be set once a
  process). State: the joint angles theta (n), within the model's joint ranges, and the base
  attitude as the rotation vector r of its rotation from the start (q = exp(r) q_start), each
  component in [-L, L]; validity: |r| <= L (the task's base_rotation_deg) and the per-axis roll /
  pitch / yaw limits where the task has them. Controls: joint rates in [-max_rate, max_rate].
  Propagation at zero momentum: theta' = u, base body rate omega = J_b(theta) u (J_b of
  rsplan.spatial.chain.spatial_jacobians at the identity base attitude: the body-frame map),
  q' = 1/2 q (x) [0, omega]; per sub-step of at most --substep s, exact in theta and q <- q exp(h
  omega_bar) with omega_bar the 3-point Gauss-Legendre mean of omega (checked against an
  rtol 1e-10 integration of the same ODE with rsplan's numpy kinematics at start-up). Goal region:
  end-effector within --goal-tol-m of the goal position, its attitude within --goal-tol-deg of the
  goal's where held, and on a turn task the base attitude within --goal-tol-deg of the goal's.
  KPIECE1 projects onto the end-effector position (and, on a turn task, the base rotation about z).
  Solved = an exact solution within --time-limit s of planner time.

Measured per run: planning time (rsplan: wall time around rsplan.plan after one untimed warm-up
plan; its stage times ``plan.timings_s`` are kept too), peak base rotation from the start (deg),
end-effector path length (sum of |delta p_e| along the path; OMPL's controls re-integrated at
0.05 s or finer), final errors: end-effector position (m), attitude (deg, held tasks), base
attitude (deg, turn tasks). Rows give medians over solved runs; a row with none gives them over
what came back (OMPL's approximate solution, its closest approach; rsplan's refused path where
there is one), marked "closest" / "refused".

Prints a markdown table and writes benchmarks/spatial_hold.json (machine, versions, settings,
rows, every run).
"""
from __future__ import annotations

import argparse
import dataclasses
import importlib.metadata as md
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import rsplan
from rsplan.core import rotation
from rsplan.core.compiled import jit
from rsplan.core.errors import RsplanError
from rsplan.planners.spatial import attitude_figures, limit_problems, load_task_model
from rsplan.spatial import kernel
from rsplan.spatial.chain import frames, quat_to_mat, spatial_jacobians
from rsplan.spatial.path import rotation_angle_deg

OUT = ROOT / "benchmarks" / "spatial_hold.json"
ARMS = ("ur5e", "panda", "iiwa14")
GROUPS = {  # group -> task files (tasks/arms/)
    "bus60 reach 0.3 m, 5 deg": [f"{a}_bus60_reach30_{o}_5deg" for a in ARMS for o in ("held", "free")],
    "bus500 reach 0.6 m, 0.5 deg": [f"{a}_bus500_reach60_held_0.5deg" for a in ARMS],
    "bus60 turn 10 deg": [f"{a}_bus60_turn10deg" for a in ARMS],
}
QUICK = ("panda_bus60_reach30_held_5deg", "panda_bus500_reach60_held_0.5deg", "panda_bus60_turn10deg")
OMPL_PLANNERS = ("RRT", "KPIECE1")
METHODS = ("null space", "rsplan hold") + tuple(f"OMPL {p}" for p in OMPL_PLANNERS)
HELPER_PYTHON = Path("/tmp/ompl_helper/venv/bin/python")
SAMPLE_S = 0.05  # the OMPL paths' re-integration for the metrics
GL3 = np.array([[0.5 - math.sqrt(15) / 10, 5 / 18], [0.5, 8 / 18], [0.5 + math.sqrt(15) / 10, 5 / 18]])
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def task_path(name: str) -> Path:
    return ROOT / "tasks" / "arms" / f"{name}.toml"


# --- compiled kinematics for the propagator (checked against rsplan) -----------------------------


@jit
def _qmul(a, b):
    return np.array([a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                     a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                     a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                     a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]])


@jit
def _qexp(v):
    a = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    k = math.sin(a / 2) / a if a > 1e-8 else 0.5 - a * a / 48
    return np.array([math.cos(a / 2), v[0] * k, v[1] * k, v[2] * k])


@jit
def _qlog(q):
    w, x, y, z = q[0], q[1], q[2], q[3]
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    a = 2.0 * math.atan2(s, w)
    k = a / s if s > 1e-12 else 2.0 / w
    return np.array([x * k, y * k, z * k])


@jit
def _fk(theta, masses, centroids, body_pos, body_rot, joint_pos, joint_axis, joint_ref, site_pos, site_rot):
    """End-effector (position (3,), attitude (3, 3)) relative to the system's centre of mass at the
    identity base attitude (rsplan.spatial.chain.frames, operation for operation)."""
    n = theta.shape[0]
    R = np.eye(3)
    origin = -centroids[0]
    M = masses[0]
    com = np.zeros(3)  # base centroid at 0 for now
    for k in range(1, n + 1):
        R_pre = R @ body_rot[k]
        anchor = origin + R @ body_pos[k] + R_pre @ joint_pos[k - 1]
        ax = joint_axis[k - 1]
        K = np.zeros((3, 3))
        K[0, 1], K[0, 2], K[1, 0], K[1, 2], K[2, 0], K[2, 1] = -ax[2], ax[1], ax[2], -ax[0], -ax[1], ax[0]
        ang = theta[k - 1] - joint_ref[k - 1]
        R = R_pre @ (np.eye(3) + math.sin(ang) * K + (1.0 - math.cos(ang)) * (K @ K))
        origin = anchor - R @ joint_pos[k - 1]
        com += masses[k] * (origin + R @ centroids[k])
        M += masses[k]
    com /= M
    return origin + R @ site_pos - com, R @ site_rot


@jit
def _ee(theta, r, q0, masses, centroids, body_pos, body_rot, joint_pos, joint_axis, joint_ref, site_pos, site_rot):
    """End-effector (position, attitude) at joint angles theta, base attitude exp(r) q0."""
    p, Re = _fk(theta, masses, centroids, body_pos, body_rot, joint_pos, joint_axis, joint_ref, site_pos, site_rot)
    R0 = kernel.quat_mat(_qmul(_qexp(r), q0))
    return R0 @ p, R0 @ Re


@jit
def _omega(theta, u, masses, inertias, centroids, body_pos, body_rot, joint_pos, joint_axis, joint_ref, site_pos):
    """Base body angular velocity J_b(theta) u."""
    q = np.array([1.0, 0.0, 0.0, 0.0])
    Jb = kernel.jacobians(theta, q, masses, inertias, centroids, body_pos, body_rot, joint_pos, joint_axis,
                          joint_ref, site_pos)[1]
    return Jb @ u


@jit
def _step(theta, r, u, dt, substep, q0, masses, inertias, centroids, body_pos, body_rot, joint_pos, joint_axis,
          joint_ref, site_pos):
    """(theta, r) after rates u for dt: theta exact, q = exp(r) q0 advanced by q <- q exp(h omega_bar)
    per sub-step h (omega_bar: 3-point Gauss-Legendre mean of the body rate over the sub-step)."""
    m = max(1, math.ceil(dt / substep - 1e-9))
    h = dt / m
    q = _qmul(_qexp(r), q0)
    th = theta.copy()
    for _ in range(m):
        wbar = np.zeros(3)
        for i in range(3):
            wbar += GL3[i, 1] * _omega(th + u * (GL3[i, 0] * h), u, masses, inertias, centroids, body_pos,
                                       body_rot, joint_pos, joint_axis, joint_ref, site_pos)
        q = _qmul(q, _qexp(wbar * h))
        q = q / math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        th = th + u * h
    q0c = np.array([q0[0], -q0[1], -q0[2], -q0[3]])
    return th, _qlog(_qmul(q, q0c))


def rot_angle(Ra, Rb) -> float:
    """The angle of the rotation Ra^T Rb, rad (atan2 form: exact near 0)."""
    E = Ra.T @ Rb
    s = math.sqrt((E[2, 1] - E[1, 2]) ** 2 + (E[0, 2] - E[2, 0]) ** 2 + (E[1, 0] - E[0, 1]) ** 2) / 2
    return math.atan2(s, (np.trace(E) - 1) / 2)


class Fast:
    """One propagation step and the end-effector pose at one state, compiled, for a chain."""

    def __init__(self, chain, q0):
        self.chain, self.n = chain, chain.n
        c = kernel.constants(chain)
        self.cj = c[:9]  # masses, inertias, centroids, body_pos, body_rot, joint_pos, joint_axis, joint_ref, site_pos
        self.cf = (c[0], c[2], c[3], c[4], c[5], c[6], c[7], c[8], np.ascontiguousarray(chain.site_rot, dtype=float))
        self.q0 = np.asarray(q0, dtype=float)
        self._check()

    def quat(self, r):
        return rotation.mul(rotation.exp(np.asarray(r, dtype=float)), self.q0)

    def ee(self, theta, r):
        """(p_e, R_e) at joint angles theta and base rotation vector r (from the start)."""
        return _ee(np.asarray(theta, dtype=float), np.asarray(r, dtype=float), self.q0, *self.cf)

    def step(self, theta, r, u, dt, substep):
        return _step(np.asarray(theta, dtype=float), np.asarray(r, dtype=float), np.asarray(u, dtype=float),
                     float(dt), float(substep), self.q0, *self.cj)

    def _check(self):
        rng = np.random.default_rng(0)
        lo, hi = self._sample_box()
        for _ in range(10):
            th, r = rng.uniform(lo, hi), rng.uniform(-0.3, 0.3, 3)
            f = frames(self.chain, th, self.quat(r))
            p, Re = self.ee(th, r)
            assert np.allclose(p, f.ee_pos, atol=1e-12) and np.allclose(Re, f.ee_rot, atol=1e-12), \
                "compiled forward kinematics disagree with rsplan"
            u = rng.uniform(-1, 1, self.n)
            w = _omega(th, u, *self.cj)
            Jb = spatial_jacobians(self.chain, th, self.quat(r)).Jb  # inertial-frame map at that attitude
            assert np.allclose(quat_to_mat(self.quat(r)) @ w, Jb @ u, atol=1e-10), "compiled J_b disagrees with rsplan"

    def _sample_box(self):
        rg = np.asarray(self.chain.joint_ranges, dtype=float)
        return np.where(np.isfinite(rg[:, 0]), rg[:, 0], -math.pi), np.where(np.isfinite(rg[:, 1]), rg[:, 1], math.pi)

    def check_propagation(self, seed: int = 1, duration: float = 2.0, substep: float = 0.05) -> float:
        """Largest difference (rad, joints and base rotation vector) between :meth:`step` and an
        rtol-1e-10 integration of the same ODE with rsplan's numpy kinematics, over ``duration`` s
        at one random control from a random state."""
        from scipy.integrate import solve_ivp

        rng = np.random.default_rng(seed)
        lo, hi = self._sample_box()
        th0 = rng.uniform(lo + 0.3 * (hi - lo), hi - 0.3 * (hi - lo))
        u = rng.uniform(-0.4, 0.4, self.n)
        q_init = self.quat(np.zeros(3))

        def rhs(t, y):
            q = y[self.n:] / np.linalg.norm(y[self.n:])
            w = spatial_jacobians(self.chain, y[:self.n], IDENTITY).Jb @ u  # body frame
            return np.concatenate([u, 0.5 * rotation.mul(q, np.concatenate([[0.0], w]))])

        sol = solve_ivp(rhs, (0, duration), np.concatenate([th0, q_init]), method="DOP853", rtol=1e-10, atol=1e-12)
        q_ref = sol.y[self.n:, -1] / np.linalg.norm(sol.y[self.n:, -1])
        r_ref = rotation.log(rotation.mul(q_ref, rotation.conj(self.q0)))
        th, r = self.step(th0, np.zeros(3), u, duration, substep)
        return float(max(np.max(np.abs(th - sol.y[:self.n, -1])), np.max(np.abs(r - r_ref))))


# --- errors and metrics --------------------------------------------------------------------------


def final_errors(task, chain, theta, quat) -> dict:
    """End-effector position (m), attitude (deg, held), base attitude (deg, turn) errors at the end."""
    f = frames(chain, theta, quat)
    out = {"final_ee_pos_err_m": float(np.linalg.norm(f.ee_pos - task.goal_position))}
    if task.goal_quat is not None:
        out["final_ee_att_err_deg"] = math.degrees(rot_angle(quat_to_mat(task.goal_quat), f.ee_rot))
    if task.goal_base_quat is not None:
        out["final_base_att_err_deg"] = float(rotation_angle_deg(quat, task.goal_base_quat))
    return out


def path_metrics(task, chain, theta, quat, ee_pos) -> dict:
    """Peak base rotation from the start, EE path length and the final errors of a sampled path."""
    rot = rotation_angle_deg(quat, quat[0])
    out = {"peak_base_rotation_deg": float(rot.max()),
           "ee_path_length_m": float(np.sum(np.linalg.norm(np.diff(ee_pos, axis=0), axis=1)))}
    out.update(final_errors(task, chain, theta[-1], quat[-1]))
    problems = limit_problems(task, attitude_figures(quat))
    out["within_limits"] = not problems
    if problems:
        out["limit_problems"] = problems
    return out


# --- OMPL (the worker side: a fresh process per run) ---------------------------------------------


def ompl_version(python: str | None) -> str | None:
    """OMPL's version under ``python`` (None without one that imports it)."""
    if python is None:
        return None
    if os.path.abspath(python) == os.path.abspath(sys.executable):  # not resolve(): venvs link one binary
        try:
            from ompl import base, control  # noqa: F401
        except ImportError:
            return None
        return md.version("ompl")
    try:
        code = "import importlib.metadata as m; from ompl import base, control; print(m.version('ompl'))"
        out = subprocess.run([python, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def default_ompl_python() -> str | None:
    if ompl_version(sys.executable):
        return sys.executable
    if HELPER_PYTHON.exists():
        return str(HELPER_PYTHON)
    return None


def _ompl_problem(fast: Fast, task, s: dict):
    """SimpleSetup of the kinodynamic problem: state (theta, r), joint-rate controls."""
    from ompl import base as ob
    from ompl import control as oc
    n, L = fast.n, float(task.rotation_limit)
    turn = task.goal_base_quat is not None
    space = ob.RealVectorStateSpace(n + 3)
    b = ob.RealVectorBounds(n + 3)
    lo = np.where(np.isfinite(fast.chain.joint_ranges[:, 0]), fast.chain.joint_ranges[:, 0], -2 * math.pi)
    hi = np.where(np.isfinite(fast.chain.joint_ranges[:, 1]), fast.chain.joint_ranges[:, 1], 2 * math.pi)
    for i in range(n):
        b.setLow(i, float(lo[i]))
        b.setHigh(i, float(hi[i]))
    for i in range(n, n + 3):
        b.setLow(i, -L)
        b.setHigh(i, L)
    space.setBounds(b)
    cspace = oc.RealVectorControlSpace(space, n)
    cb = ob.RealVectorBounds(n)
    cb.setLow(-s["max_rate_rad_s"])
    cb.setHigh(s["max_rate_rad_s"])
    cspace.setBounds(cb)
    si = oc.SpaceInformation(space, cspace)
    axis_limits = [(i, lohi) for i, ax in enumerate(("roll", "pitch", "yaw")) if (lohi := task.axis_limits.get(ax))]

    def valid(st):
        r = (st[n], st[n + 1], st[n + 2])
        if math.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2) > L or not si.satisfiesBounds(st):
            return False
        if axis_limits:
            rpy = np.radians(rotation.rpy_deg(fast.quat(r)))
            return all(lohi[0] <= rpy[i] <= lohi[1] for i, lohi in axis_limits)
        return True

    si.setStateValidityChecker(valid)
    substep = s["substep_s"]

    def propagate(start, control, duration, result):
        theta, r = fast.step([start[i] for i in range(n)], [start[n], start[n + 1], start[n + 2]],
                             [control[i] for i in range(n)], duration, substep)
        for i in range(n):
            result[i] = theta[i]
        for i in range(3):
            result[n + i] = r[i]

    si.setStatePropagator(propagate)
    si.setPropagationStepSize(s["step_s"])
    si.setMinMaxControlDuration(1, s["max_steps"])
    tol_m, tol_rad = s["goal_tol_m"], math.radians(s["goal_tol_deg"])
    goal_p = np.asarray(task.goal_position, dtype=float)
    goal_R = None if task.goal_quat is None else quat_to_mat(task.goal_quat)
    goal_base = None if not turn else task.goal_base_quat

    def goal_distance(st) -> float:
        theta, r = [st[i] for i in range(n)], [st[n], st[n + 1], st[n + 2]]
        p, Re = fast.ee(theta, r)
        d = float(np.linalg.norm(p - goal_p)) / tol_m
        if goal_R is not None:
            d = max(d, rot_angle(goal_R, Re) / tol_rad)
        if goal_base is not None:
            d = max(d, math.radians(float(rotation_angle_deg(fast.quat(r), goal_base))) / tol_rad)
        return d

    class Goal(ob.GoalRegion):
        """Within the tolerances: distance in tolerance units, threshold 1."""

        def distanceGoal(self, st):
            return goal_distance(st)

    dims = 4 if turn else 3

    class Projection(ob.ProjectionEvaluator):
        """End-effector position (m); on a turn task also the base rotation about z (rad)."""

        def getDimension(self):
            return dims

        def project(self, st, out):
            p, _ = fast.ee([st[i] for i in range(n)], [st[n], st[n + 1], st[n + 2]])
            out[0], out[1], out[2] = float(p[0]), float(p[1]), float(p[2])
            if turn:
                out[3] = st[n + 2]

    proj = Projection(space)
    pb = ob.RealVectorBounds(dims)
    pb.setLow(-3.0)
    pb.setHigh(3.0)
    proj.setBounds(pb)
    proj.inferCellSizes()  # sizes the cell vector; the 2.0 bindings refuse setCellSizes before
    for i in range(3):
        proj.setCellSizes(i, s["kpiece_cell_m"])
    if turn:
        proj.setCellSizes(3, math.radians(s["kpiece_cell_deg"]))
    space.registerDefaultProjection(proj)
    ss = oc.SimpleSetup(si)
    start = space.allocState()
    for i in range(n):
        start[i] = float(task.start_joints[i])
    for i in range(3):
        start[n + i] = 0.0
    ss.setStartState(start)
    goal = Goal(si)
    goal.setThreshold(1.0)
    ss.setGoal(goal)
    return ss, si, (goal, proj, propagate, valid)  # keep the Python objects alive while OMPL holds them


def _rollout(fast: Fast, path, substep: float):
    """The solution's controls re-integrated at SAMPLE_S or finer: (theta (k, n), quat (k, 4), drift)."""
    n = fast.n
    st = path.getState(0)
    theta, r = np.array([st[i] for i in range(n)]), np.array([st[n + i] for i in range(3)])
    ths, rs = [theta], [r]
    for k, dur in enumerate(path.getControlDurations()):
        c = path.getControl(k)
        u = [c[i] for i in range(n)]
        m = max(1, math.ceil(dur / SAMPLE_S - 1e-9))
        for _ in range(m):
            theta, r = fast.step(theta, r, u, dur / m, substep)
            ths.append(theta)
            rs.append(r)
    last = path.getState(path.getStateCount() - 1)
    drift = float(max(abs(a - b) for a, b in zip(list(theta) + list(r), [last[i] for i in range(n + 3)])))
    return np.array(ths), fast.quat(np.array(rs)), drift


def ompl_run(spec: dict) -> dict:
    """One OMPL run (in a fresh process: the seed only takes in a new one)."""
    from ompl import base as ob
    from ompl import control as oc
    from ompl import util as ou
    ou.setLogLevel(ou.LOG_ERROR)
    ou.RNG.setSeed(int(spec["seed"]))
    s = spec["settings"]
    t_load = time.perf_counter()
    task = rsplan.load_task(task_path(spec["task"]))
    chain, _ = load_task_model(task)
    fast = Fast(chain, task.start_quat)
    ss, si, _keep = _ompl_problem(fast, task, s)
    ss.setPlanner(getattr(oc, spec["planner"])(si))
    setup_s = time.perf_counter() - t_load
    t0 = time.perf_counter()
    status = ss.solve(s["time_limit_s"])
    wall = time.perf_counter() - t0
    out = {"method": f"OMPL {spec['planner']}", "task": spec["task"], "seed": spec["seed"], "status": status.asString(),
           "solved": bool(ss.haveExactSolutionPath()), "time_s": wall, "setup_s": setup_s}
    data = ob.PlannerData(si)
    ss.getPlannerData(data)
    out["tree_states"] = int(data.numVertices())
    if ss.haveSolutionPath():
        path = ss.getSolutionPath()
        theta, quat, drift = _rollout(fast, path, s["substep_s"])
        ee = frames(chain, theta, quat).ee_pos
        out.update(path_metrics(task, chain, theta, quat, ee), duration_s=float(sum(path.getControlDurations())),
                   controls=int(path.getControlCount()), rollout_drift=drift)
    return out


def worker(spec_json: str) -> int:
    try:
        out = ompl_run(json.loads(spec_json))
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which records it
        out = {"error": f"{type(exc).__name__}: {exc}"}
    print("RESULT " + json.dumps(out), flush=True)
    return 0


def ompl_runs(tasks, seeds: int, s: dict, python: str, log) -> list[dict]:
    """Every OMPL run, one at a time, each in a fresh process of ``python``."""
    runs = []
    for name in tasks:
        for planner in OMPL_PLANNERS:
            for seed in range(1, seeds + 1):
                spec = {"task": name, "planner": planner, "seed": seed, "settings": s}
                t0 = time.perf_counter()
                try:
                    p = subprocess.run([python, str(Path(__file__).resolve()), "--worker", json.dumps(spec)],
                                       capture_output=True, text=True, timeout=s["time_limit_s"] + 300, check=False)
                    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
                    r = json.loads(lines[-1][7:]) if lines else {"error": f"rc {p.returncode}: {p.stderr[-2000:]}"}
                except subprocess.TimeoutExpired:
                    r = {"error": "the worker process timed out"}
                r.setdefault("method", f"OMPL {planner}")
                r.setdefault("task", name)
                r.setdefault("seed", seed)
                r.setdefault("solved", False)
                r["process_s"] = time.perf_counter() - t0
                runs.append(r)
                log(f"  OMPL {planner:8s} {name} seed {seed}: "
                    + (r["error"] if "error" in r else
                       f"{r['status']}, {r['time_s']:.1f} s, {r['tree_states']} states"
                       + (f", EE {r['final_ee_pos_err_m'] * 100:.2f} cm, peak {r['peak_base_rotation_deg']:.3f} deg"
                          if "final_ee_pos_err_m" in r else "")))
    return runs


# --- rsplan --------------------------------------------------------------------------------------


def rsplan_run(name: str, method: str) -> dict:
    """One rsplan plan of task ``name`` by ``method`` ("null space" or "rsplan hold")."""
    task = rsplan.load_task(task_path(name))
    chain, _ = load_task_model(task)
    held = task.goal_quat is not None
    out = {"method": method, "task": name, "seed": None, "joints": chain.n,
           "orientation": "held" if held else "free"}
    if method == "null space":
        if task.goal_base_quat is not None:
            return out | {"available": False, "solved": False, "note": "cannot aim the base"}
        spare = chain.n - (6 if held else 3)
        mode = "min_base_rotation" if spare > 0 else "pinv"
        out["redundancy"] = mode
        if spare <= 0:
            out["note"] = f"{chain.n} joints, attitude held: no null space, pinv"
        t = dataclasses.replace(task, planner="paper", redundancy=mode)
    else:
        t = dataclasses.replace(task, planner="hold")
    t0 = time.perf_counter()
    try:
        p = rsplan.plan(t)
    except RsplanError as exc:
        return out | {"available": True, "solved": False, "time_s": time.perf_counter() - t0,
                      "reason": f"{type(exc).__name__}: {exc}"}
    wall = time.perf_counter() - t0
    out |= {"available": True, "time_s": wall, "stage_times_s": dict(p.timings_s),
            "stage_time_sum_s": float(sum(p.timings_s.values())), "realizable": bool(p.realizable),
            "reason": p.reason, "choice": p.choice}
    tr = p.trajectory
    if tr is not None:
        out.update(path_metrics(task, chain, tr.theta, tr.quat, tr.ee_pos), duration_s=float(tr.duration_s),
                   peak_joint_rate_rad_s=float(np.max(np.abs(tr.theta_dot))),
                   predicted_base_rotation_deg_max=float(p.predicted()["base_rotation_deg_max"]))
        if hasattr(tr, "path") and hasattr(tr.path, "ee_final_error_m"):
            out["hold_path_ee_final_error_m"] = float(tr.path.ee_final_error_m)
    if method == "null space":
        out["solved"] = bool(p.realizable and tr is not None
                             and not limit_problems(task, attitude_figures(tr.quat)))
        if p.realizable and tr is not None and not out["solved"]:
            out["reason"] = "; ".join(limit_problems(task, attitude_figures(tr.quat)))
    else:
        out["solved"] = bool(p.realizable)
    return out


# --- report --------------------------------------------------------------------------------------

METRICS = ("peak_base_rotation_deg", "ee_path_length_m", "final_ee_pos_err_m", "final_ee_att_err_deg",
           "final_base_att_err_deg")


def summarize(runs: list[dict]) -> dict:
    """One row: solved count, time median (min-max) over all runs (a failed OMPL run takes its
    whole time limit), metric medians over the solved runs (else over what came back: "closest"
    for OMPL's approximate solutions, "refused" for rsplan's path outside the limits)."""
    r0 = runs[0]
    row = {"task": r0["task"], "method": r0["method"], "available": r0.get("available", True)}
    if "note" in r0:
        row["note"] = r0["note"]
    if not row["available"]:
        return row | {"runs": 0, "solved": 0}
    ok = [r for r in runs if r["solved"]]
    times = [r["time_s"] for r in runs if "time_s" in r]
    row |= {"runs": len(runs), "solved": len(ok),
            "time_s_median": float(np.median(times)) if times else None,
            "time_s_min": min(times) if times else None, "time_s_max": max(times) if times else None}
    basis = ok or [r for r in runs if "final_ee_pos_err_m" in r]
    row["metrics_over"] = "solved" if ok else (("closest" if r0["method"].startswith("OMPL") else "refused")
                                               if basis else "none")
    for k in METRICS:
        vals = [r[k] for r in basis if k in r]
        row[k] = float(np.median(vals)) if vals else None
    if not ok:
        reasons = sorted({r.get("reason") or r.get("error") or r.get("status", "") for r in runs} - {""})
        if r0["method"].startswith("OMPL"):
            reasons = [f"no exact solution ({', '.join(reasons)})"
                       + ("; metrics: its closest approach" if basis else "")]
        if reasons:
            row["note"] = "; ".join(filter(None, [row.get("note"), *reasons]))
    if r0["method"].startswith("OMPL") and ok:
        over = [r for r in ok if not r.get("within_limits", True)]
        if over:
            row["note"] = (row.get("note", "") + f" {len(over)} solved path(s) exceed the limit between the "
                           "propagation steps").strip()
    return row


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


def table(rows: list[dict]) -> str:
    head = ("| task | method | solved | time s median (min-max) | peak base rot deg | EE path m | "
            "final EE pos err m | final EE att err deg | final base att err deg | note |")
    lines = [head, "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if not r["available"]:
            lines.append(f"| {r['task']} | {r['method']} | not available | | | | | | | {r.get('note', '')} |")
            continue
        tag = {"closest": " (closest)", "refused": " (refused)"}.get(r["metrics_over"], "")
        t = "-" if r["time_s_median"] is None else (
            f"{r['time_s_median']:.2f}" if r["runs"] == 1 else
            f"{r['time_s_median']:.2f} ({r['time_s_min']:.2f}-{r['time_s_max']:.2f})")
        lines.append(
            f"| {r['task']} | {r['method']} | {r['solved']}/{r['runs']} | {t} | "
            f"{_fmt(r['peak_base_rotation_deg'], '.3f')}{tag} | {_fmt(r['ee_path_length_m'], '.3f')} | "
            f"{_fmt(r['final_ee_pos_err_m'], '.2e')} | {_fmt(r['final_ee_att_err_deg'], '.3g')} | "
            f"{_fmt(r['final_base_att_err_deg'], '.3g')} | {r.get('note', '')} |")
    return "\n".join(lines)


def machine(ompl: str | None) -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import mujoco
    import numba
    import scipy
    return {"cpu": cpu, "cores": os.cpu_count(), "load_average_at_start": list(os.getloadavg()),
            "python": platform.python_version(), "platform": platform.platform(),
            "versions": {"rsplan": rsplan.__version__, "ompl": ompl, "numpy": np.__version__, "scipy": scipy.__version__,
                         "numba": numba.__version__, "mujoco": mujoco.__version__}}


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="OMPL runs per planner and task (seeds 1..N)")
    ap.add_argument("--time-limit", type=float, default=10.0,
                    help="OMPL planner time per run, s (10: the whole run within ~25 min on 2 cores)")
    ap.add_argument("--quick", action="store_true", help="one task per group, 1 seed, 10 s")
    ap.add_argument("--tasks", nargs="+", help="task names (tasks/arms/NAME.toml) instead of the groups")
    ap.add_argument("--ompl-python", help="python that imports ompl (default: this one if it does, else "
                                          f"{HELPER_PYTHON} if it exists)")
    ap.add_argument("--no-ompl", action="store_true", help="leave the OMPL rows out")
    ap.add_argument("--max-rate", type=float, default=0.4,
                    help="OMPL joint-rate bound, rad/s (about the hold planner's peak joint rates)")
    ap.add_argument("--step", type=float, default=0.1, help="OMPL propagation step, s")
    ap.add_argument("--max-steps", type=int, default=20, help="OMPL control duration, at most this many steps")
    ap.add_argument("--substep", type=float, default=0.1, help="the propagator's integration sub-step, s")
    ap.add_argument("--goal-tol-m", type=float, default=0.01)
    ap.add_argument("--goal-tol-deg", type=float, default=2.0)
    ap.add_argument("--kpiece-cell", type=float, default=0.05, help="KPIECE1 projection cell, m")
    ap.add_argument("--kpiece-cell-deg", type=float, default=1.0, help="KPIECE1 cell of the base rotation (turn), deg")
    ap.add_argument("--reuse-ompl", type=Path, metavar="JSON",
                    help="take the OMPL runs from an earlier JSON of this script (they do not depend on rsplan's "
                         "planners; its settings, tasks and OMPL version must be this run's) and run rsplan's anew")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.quick:
        args.seeds, args.time_limit = 1, 10.0
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.worker:
        return worker(args.worker)
    t_start = time.perf_counter()
    s = {"time_limit_s": args.time_limit, "max_rate_rad_s": args.max_rate, "step_s": args.step,
         "max_steps": args.max_steps, "substep_s": args.substep, "goal_tol_m": args.goal_tol_m,
         "goal_tol_deg": args.goal_tol_deg, "kpiece_cell_m": args.kpiece_cell, "kpiece_cell_deg": args.kpiece_cell_deg}
    log = lambda msg: print(msg, flush=True)
    python = None if args.no_ompl else (args.ompl_python or default_ompl_python())
    ompl = ompl_version(python)
    info = machine(ompl)
    info["ompl_python"] = python if ompl else None
    log(f"{info['cpu']}, {info['cores']} cores; versions {info['versions']}; OMPL python {info['ompl_python']}")
    if args.tasks:
        tasks = list(args.tasks)
    elif args.quick:
        tasks = list(QUICK)
    else:
        tasks = [t for group in GROUPS.values() for t in group]
    group_of = {t: g for g, ts in GROUPS.items() for t in ts}

    # the propagator against rsplan's numpy kinematics, once per model
    checks = {}
    for name in tasks:
        task = rsplan.load_task(task_path(name))
        model = str(task.model_path)
        if model not in checks:
            chain, _ = load_task_model(task)
            fast = Fast(chain, task.start_quat)
            checks[model] = {"task": name, "max_abs_diff_rad_2s": fast.check_propagation(substep=args.substep)}
            log(f"propagator check {Path(model).name}: {checks[model]['max_abs_diff_rad_2s']:.2e} rad over 2 s")

    t0 = time.perf_counter()
    w = rsplan.load_task(task_path(tasks[0]))
    if w.goal_base_quat is None:
        rsplan.plan(dataclasses.replace(w, planner="paper", redundancy="pinv"))  # load the compiled kernels, untimed
    warmup = time.perf_counter() - t0
    runs = []
    for name in tasks:
        for method in ("null space", "rsplan hold"):
            r = rsplan_run(name, method)
            runs.append(r)
            log(f"  {method:11s} {name}: " + (r.get("note", "not available") if not r["available"] else
                f"{'solved' if r['solved'] else 'not solved'} ({r.get('reason', '')}), {r['time_s']:.2f} s"
                + (f", peak {r['peak_base_rotation_deg']:.3f} deg" if "peak_base_rotation_deg" in r else "")))
    if ompl is None:
        note = ("left out (--no-ompl)" if args.no_ompl else
                "OMPL is not available (no python that imports ompl; see the module docstring)")
        log(f"OMPL: {note}")
        for name in tasks:
            for planner in OMPL_PLANNERS:
                runs.append({"method": f"OMPL {planner}", "task": name, "available": False, "solved": False,
                             "note": note})
    elif args.reuse_ompl is not None:
        old = json.loads(args.reuse_ompl.read_text())
        same = (old["settings"].get("tasks") == tasks and old["settings"].get("seeds") == args.seeds
                and all(old["settings"].get(k) == v for k, v in s.items())
                and old["machine"]["versions"].get("ompl") == info["versions"].get("ompl"))
        if not same:
            raise SystemExit(f"--reuse-ompl: {args.reuse_ompl} was run with other settings, tasks or OMPL version")
        runs += [r for r in old["runs"] if r["method"].startswith("OMPL")]
        info["ompl_runs_from"] = {"file": str(args.reuse_ompl), "machine": old["machine"],
                                  "load_average_at_end": old.get("load_average_at_end")}
        log(f"OMPL: {sum(r['method'].startswith('OMPL') for r in runs)} runs taken from {args.reuse_ompl}")
    else:
        runs += ompl_runs(tasks, args.seeds, s, python, log)
    rows = [summarize([r for r in runs if r["task"] == name and r["method"] == m]) | {"group": group_of.get(name)}
            for name in tasks for m in METHODS if any(r["task"] == name and r["method"] == m for r in runs)]
    print()
    print(table(rows))
    total = time.perf_counter() - t_start
    out = {"machine": info, "settings": {
        **s, "seeds": args.seeds, "quick": args.quick, "tasks": tasks, "groups": GROUPS,
        "ompl_planners": list(OMPL_PLANNERS), "ompl_state": "theta (joint ranges of the model) + base rotation "
        "vector from the start (each component in [-L, L], |r| <= L)", "path_sampling_s": SAMPLE_S,
        "rsplan_timing": "wall time around rsplan.plan, after one untimed warm-up plan"},
        "load_average_at_end": list(os.getloadavg()), "propagator_checks": checks, "rsplan_warmup_s": warmup, "total_s": total, "rows": rows, "runs": runs}
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(f"\nwritten: {args.out} (total {total:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
