"""Work beside the rollout (sim.physics.beside): the control table piece by piece, and a run whose
later control rows, chunk measuring and plan cross-checks go to a second thread, are the ones
computed in line, bit for bit."""
from __future__ import annotations

import dataclasses
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from rsplan.planners.planar import plan
from rsplan.tasks.planar import load_task
from sim.physics import execute
from sim.physics.beside import SWITCH_S, Lane
from sim.physics.control import control_table, control_table_in_parts
from sim_helpers import paper_plan, paper_run

ROOT = Path(__file__).resolve().parents[3]


def _plant_and_plan(name):
    p = plan(load_task(ROOT / "tasks" / f"{name}.toml"), compute_spaces=False, with_cross_check=False)
    st = execute._settings(p, None, None, None, None, None, 0.01)
    return execute._plants(p, st)[1], p, st


@pytest.mark.parametrize("name", ["paper_3dof", "limits_detour", "servicer_5dof_reach", "ffsm_4dof_reach"])
def test_the_table_piece_by_piece_is_the_whole_tables(name):
    """2 segments, 7 (a detour), TOPP-RA's timing (kinks inside each segment), 1 (computed whole)."""
    plant, p, st = _plant_and_plan(name)
    whole = control_table(plant, p.trajectory, st.dt, st.nsteps, st.kp, st.kd)
    part, rows, rest = control_table_in_parts(plant, p.trajectory, st.dt, st.nsteps, st.kp, st.kd)
    segments = len(p.trajectory.segments)
    assert (rest is None) == (segments == 1)
    first = p.trajectory.segments[0]
    assert 0 < rows <= st.nsteps and (rows == st.nsteps) == (segments == 1)
    assert rows * st.dt >= first.profile.duration_s - st.dt  # the first segment's steps, no more
    assert np.array_equal(part.ctrl[:rows], whole.ctrl[:rows])
    if rest is not None:
        rest()
    for key in ("ctrl", "tau_ff", "grid", "Kp", "Kd"):
        assert getattr(part, key).tobytes() == getattr(whole, key).tobytes(), key


def test_a_run_with_work_beside_it_is_the_run_in_line():
    inline = paper_run()
    done = []
    with Lane() as lane:
        beside = execute.simulate(paper_plan(), lane=lane, on_stepping=lambda: done.append(lane.submit(lambda: 42)))
    assert done[0].result() == 42
    for name in ("t", "base_attitude", "theta", "theta_dot", "angular_momentum", "linear_momentum", "ee_pose",
                 "torque", "com", "body_quat", "theta_ref", "theta_dot_ref", "psi0_pred", "ee_ref"):
        assert getattr(beside, name).tobytes() == getattr(inline, name).tobytes(), name
    assert np.array_equal(execute.kept_steps(inline.record_every, inline.steps) * inline.timestep_s, inline.t)
    assert set(beside.step_max) == set(inline.step_max)
    for key, (v, t) in inline.step_max.items():
        assert np.array_equal(beside.step_max[key][0], v) and np.array_equal(beside.step_max[key][1], t), key


def test_the_lane_runs_in_order_hands_back_errors_and_restores_the_switch_interval():
    before = sys.getswitchinterval()
    seen = []
    with Lane() as lane:
        assert sys.getswitchinterval() == pytest.approx(min(before, SWITCH_S))  # kept in whole microseconds
        tickets = [lane.submit(lambda k=k: seen.append((k, threading.current_thread().name)) or k) for k in range(5)]
        bad = lane.submit(lambda: 1 / 0)
        after = lane.submit(lambda: "still running")
        assert [t.result() for t in tickets] == list(range(5))
        with pytest.raises(ZeroDivisionError):
            bad.result()
        assert after.result() == "still running"
    assert sys.getswitchinterval() == before
    assert [k for k, _ in seen] == list(range(5)) and {n for _, n in seen} == {"rsplan-lane"}
    lane.thread.join(timeout=10)  # closed with nothing left: its thread ends
    assert not lane.thread.is_alive()


def test_work_queued_when_the_lane_closes_still_runs():
    gate, done = threading.Event(), []
    with Lane() as lane:
        lane.submit(gate.wait)
        last = lane.submit(lambda: done.append(1))
    gate.set()
    last.result()
    lane.thread.join(timeout=10)
    assert done == [1] and not lane.thread.is_alive()


def test_lanes_open_on_two_threads_give_the_switch_interval_back():
    before = sys.getswitchinterval()
    inside, release = threading.Event(), threading.Event()

    def other():
        with Lane():
            inside.set()
            release.wait(10)

    t = threading.Thread(target=other)
    t.start()
    inside.wait(10)
    with Lane():  # opened after the other one, closed before it
        pass
    assert sys.getswitchinterval() == pytest.approx(min(before, SWITCH_S))  # the other lane is still open
    release.set()
    t.join(10)
    assert sys.getswitchinterval() == before


def test_a_closed_lane_takes_no_work():
    lane = Lane()
    with lane:
        lane.submit(lambda: None).result()
    with pytest.raises(RuntimeError, match="closed"):
        lane.submit(lambda: None)
    with pytest.raises(RuntimeError, match="opened once"):
        lane.__enter__()


def test_a_diverging_run_leaves_no_check_writing_its_tasks_shared_stages(tmp_path, monkeypatch):
    """rsplan verify reports a divergence and plans the task's next planner on the same shared
    stages: the run waits for its cross-checks before it raises, so nothing writes them after.
    The checks are slowed to 0.5 s so that they are still running when the first chunk diverges."""
    import rsplan.planners.planar as planner
    from rsplan.planners.shared import SharedStages
    from rsplan.tasks.planar import load_task
    from sim.errors import DivergenceError
    from sim.runs.planar import run
    from sim_helpers import write_task

    task = load_task(write_task(tmp_path))
    task = dataclasses.replace(task, sim=dataclasses.replace(task.sim, kp=1e9))  # past what a task file may say
    shared = SharedStages()
    check = planner.cross_check
    monkeypatch.setattr(planner, "cross_check", lambda *a, **k: (time.sleep(0.5), check(*a, **k))[1])
    with pytest.raises(DivergenceError):
        run(task, tmp_path / "out", record=False, shared=shared)
    written = dict(shared.values)
    assert any(isinstance(k, tuple) and k[0] == "cross_check" for k in written)  # done before the raise
    time.sleep(0.2)
    assert shared.values.keys() == written.keys()
