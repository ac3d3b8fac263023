"""The control table computed a piece at a time beside the stepping is the table of the whole grid,
bit for bit, and a run stepped with it is the run stepped in one chunk."""
from __future__ import annotations

import numpy as np
import pytest

from rsplan.core.splines import Hermite, not_a_knot
from rsplan.planners.planar import plan
from rsplan.tasks.planar import load_task

from sim.physics import control, execute
from sim.physics.plant import build_plant

from tests.sim_helpers import ROOT

TASKS = ROOT / "tasks"


def _whole_grid(plant, traj, dt, nsteps, kp, kd):
    """The table as one computation over the whole feedforward grid (the module docstring's
    formulas, written out independently of the piecewise code)."""
    grid, pieces = control._grid(traj)
    ref = control.reference(traj, grid)
    tau = control.feedforward(plant, ref)
    Kp, Kd = control.torque_gains(plant, traj.theta[0], kp, kd)
    tq = np.minimum((np.arange(nsteps) + 0.5) * dt, traj.duration_s)
    herm = Hermite(grid, ref.theta, ref.theta_dot)
    starts = np.array([p[0] for p in pieces])
    which = np.clip(np.searchsorted(starts, tq, side="right") - 1, 0, len(pieces) - 1)
    tau_q = np.empty((nsteps, plant.n))
    for i, piece in enumerate(pieces):
        sel = which == i
        if np.any(sel):
            tau_q[sel] = not_a_knot(piece, tau[np.searchsorted(grid, piece)])(tq[sel])
    return tau_q + Kp * herm(tq) + Kd * herm(tq, 1), grid, tau


@pytest.fixture(scope="module", params=["paper_3dof.toml", "paper_3dof_coplanar.toml"])
def planned(request):
    p = plan(load_task(TASKS / request.param))
    st = execute._settings(p, None, None, None, None, None, execute.DEFAULT_SAMPLE_INTERVAL_S)
    plant = build_plant(p.task.model_path, p.kin.chain, integrator=st.integrator, timestep_s=st.dt,
                        robot=p.task.robot, collision=p.collision)
    return p, st, plant


def test_pieces_are_the_whole_grid_bit_for_bit(planned):
    p, st, plant = planned
    assert len(p.trajectory.segments) >= 2  # more than one piece, or nothing is tested
    ctrl, grid, tau = _whole_grid(plant, p.trajectory, st.dt, st.nsteps, st.kp, st.kd)
    table = control.control_table(plant, p.trajectory, st.dt, st.nsteps, st.kp, st.kd)
    assert np.array_equal(table.ctrl, ctrl) and np.array_equal(table.grid, grid) and np.array_equal(table.tau_ff, tau)


def test_beside_gives_the_same_rows_and_waits_for_them(planned):
    p, st, plant = planned
    Kp, Kd = control.torque_gains(plant, p.trajectory.theta[0], st.kp, st.kd)
    rows = control.ControlRows(plant, p.trajectory, st.dt, st.nsteps, Kp, Kd, beside=True)
    first = rows.upto(1)[0].copy()  # waits for the first piece only
    table = rows.table()
    rows.stop()
    ref = control.ControlRows(plant, p.trajectory, st.dt, st.nsteps, Kp, Kd).table()
    assert np.array_equal(table.ctrl, ref.ctrl) and np.array_equal(first, ref.ctrl[0])
    assert rows.seconds > 0


def test_a_stopped_table_says_so(planned):
    p, st, plant = planned
    Kp, Kd = control.torque_gains(plant, p.trajectory.theta[0], st.kp, st.kd)
    rows = control.ControlRows(plant, p.trajectory, st.dt, st.nsteps, Kp, Kd, beside=True)
    rows.stop()
    if rows._ready < st.nsteps:  # stopped before the last piece
        with pytest.raises(RuntimeError, match="stopped"):
            rows.upto(st.nsteps)


def test_pipelined_run_is_the_run_in_one_chunk(planned):
    p, st, _ = planned
    a = execute.simulate(p)  # chunks rolled out beside the measuring, rows beside the stepping
    b = execute.simulate(p, chunk_steps=st.nsteps)  # one chunk: nothing overlaps the rollout
    assert np.array_equal(a.theta, b.theta) and np.array_equal(a.base_attitude, b.base_attitude)
    assert set(a.step_max) == set(b.step_max)
    for k in a.step_max:
        assert all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(a.step_max[k], b.step_max[k])), k


def test_one_core_runs_the_same_calls_inline(planned, monkeypatch):
    p, st, _ = planned
    a = execute.simulate(p)
    monkeypatch.setattr(execute, "spare_core", lambda: False)
    b = execute.simulate(p)
    assert np.array_equal(a.theta, b.theta) and np.array_equal(a.torque, b.torque)
    assert b.timings_s["control"] > 0
