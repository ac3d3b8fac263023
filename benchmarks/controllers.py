"""Controller choice, by measurement: the two ways of driving the joints on the paper task.

- ``closed-loop``: computed torque evaluated in Python at every step from the measured state
  (MuJoCo's M and qfrc_bias, base rows left free), tau held over the step, mj_step in a loop;
- ``feedforward+PD`` (what sim.physics.execute uses): the same free-base inverse dynamics precomputed
  along the plan, PD inside the actuators (evaluated at every RK4 stage), mujoco.rollout.

Both on the same plant (sim.physics.plant), RK4 at 1 ms, kp = 100 /s^2, kd = 20 /s. Prints the joint
tracking error, the base attitude's difference from the prediction and the wall time (best of
``--repeat``).

Usage: python benchmarks/controllers.py [--repeat N]
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np


def closed_loop(p, kp=100.0, kd=20.0, dt=1e-3) -> dict:
    import mujoco

    from sim.physics.control import reference, set_gains
    from rsplan.core.rotation import yaw_of
    from sim.physics.plant import build_plant, initial_qpos

    wall0 = time.perf_counter()
    tr = p.trajectory
    plant = build_plant(p.task.model_path, p.kin.chain, integrator="RK4", timestep_s=dt)
    m = plant.model
    d = mujoco.MjData(m)
    set_gains(plant, np.zeros(plant.n), np.zeros(plant.n))  # pure torque actuators
    n = int(round(tr.duration_s / dt))
    ref = reference(tr, np.arange(n + 1) * dt)
    d.qpos[:] = initial_qpos(plant, d, p.task.start_joints, p.task.start_base_attitude)
    mujoco.mj_forward(m, d)
    b, j, jq = plant.base_dof, plant.joint_dof, plant.joint_qpos
    bs = slice(int(b[0]), int(b[-1]) + 1)
    js = slice(int(j[0]), int(j[-1]) + 1)
    M = np.zeros((m.nv, m.nv))
    err = 0.0
    yaw = np.empty(n + 1)
    yaw[0] = yaw_of(d.xquat[plant.base_body])
    for k in range(n):
        mujoco.mj_fullM(m, d, M)  # M and qfrc_bias of the state at the step's start
        c = d.qfrc_bias
        e = ref.theta[k] - d.qpos[jq]
        ed = ref.theta_dot[k] - d.qvel[js]
        qdd = ref.theta_dd[k] + kd * ed + kp * e
        X = np.linalg.solve(M[bs, bs], np.column_stack([M[bs, js], c[bs]]))
        d.ctrl[:] = (M[js, js] - M[bs, js].T @ X[:, :-1]) @ qdd + c[js] - M[bs, js].T @ X[:, -1]
        mujoco.mj_step(m, d)
        err = max(err, float(np.abs(d.qpos[jq] - ref.theta[k + 1]).max()))
        yaw[k + 1] = yaw_of(d.xquat[plant.base_body])
    wall = time.perf_counter() - wall0
    diff = np.abs(np.unwrap(yaw) - ref.psi0).max()
    return {"wall_s": wall, "joint_error_rad": err, "diff_from_predicted_deg": math.degrees(diff),
            "real_time_factor": n * dt / wall}


def feedforward_pd(p) -> dict:
    from sim.physics.execute import simulate
    from sim.physics.measure import measure

    r = simulate(p, integrator="RK4", timestep_s=1e-3)
    m = measure(r)
    return {"wall_s": r.wall_s, "joint_error_rad": m.joint_error_max,
            "diff_from_predicted_deg": math.degrees(m.diff_from_predicted_max),
            "real_time_factor": r.real_time_factor}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    from rsplan.tasks.examples import paper_task
    from rsplan.planners.planar import plan

    p = plan(paper_task(), compute_spaces=False)
    print("| controller | joint error max (rad) | max diff from prediction (deg) | wall (s) | real-time factor |")
    print("|---|---|---|---|---|")
    for name, fn in (("closed-loop computed torque, Python per step", closed_loop),
                     ("feedforward + PD in the actuators, rollout", feedforward_pd)):
        runs = [fn(p) for _ in range(args.repeat)]
        best = min(runs, key=lambda r: r["wall_s"])
        print(f"| {name} | {best['joint_error_rad']:.2e} | {best['diff_from_predicted_deg']:.2e} | "
              f"{best['wall_s']:.2f} | {best['real_time_factor']:.0f}x |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
