"""Published arms as their makers publish them (tasks/arms/, benchmarks/arms.py): a task of each
arm runs in MuJoCo as its file's [expect] says, with the UR5e's and the Panda's joint damping
compensated; the ``limits`` law times a UR5e path by its joint limits (TOPP-RA): the same base
attitude as the quintic's, shorter, and MuJoCo's joint rates and torques within the limits; a
``limits`` task without a speed limit is one line and exit 2."""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rsplan
import sim

ROOT = Path(__file__).resolve().parents[2]
ARMS = ROOT / "tasks" / "arms"


@pytest.mark.parametrize("name", ["ur5e_bus500_reach60_held_5deg", "panda_bus500_reach30_held_5deg",
                                  "iiwa14_bus500_reach30_free_5deg", "panda_bus60_reach30_held_5deg"])
def test_an_arm_task_runs_as_its_file_expects(name, tmp_path):
    task = rsplan.load_task(ARMS / f"{name}.toml")
    run = sim.run(task, out=tmp_path, record=False)
    rep = run.report()
    assert run.verdict == task.expect["verdict"], rep["failures"]
    if "reason" in task.expect:
        assert rep["reason"] == task.expect["reason"]
    assert any("fused" in c for c in rep["model_conversions"])  # the arm's fixed base link, fused into the bus
    if run.verdict == "pass":
        m = rep["measured"]
        assert m["base_rotation_diff_from_predicted_deg_max"] < 1e-4 and m["ee_position_error_m_max"] < 1e-5
        if name.startswith(("ur5e", "panda")):  # published with joint damping: named, and compensated
            assert rep["sim"]["joint_passive"]["damping_nms_per_rad"]
        if rep["planner_choice"]["path"] == "joint path holding the base (hold planner)":
            _hold_figures_hold(rep)  # the default planner held the base where the straight path could not


def _hold_figures_hold(rep: dict) -> None:
    """What a hold path must show in MuJoCo: measured = predicted to 1e-6 deg, momentum below 1e-6 SI."""
    m = rep["measured"]
    assert rep["path"]["kind"] == "joint path holding the base"
    assert rep["planner_choice"]["path"] == "joint path holding the base (hold planner)"
    assert m["base_rotation_diff_from_predicted_deg_max"] < 1e-6
    assert m["linear_momentum_max"] < 1e-6 and m["angular_momentum_max"] < 1e-6
    assert m["base_rotation_deg_max"] <= rep["limits"]["base_rotation_deg"]


def test_the_hold_planner_turns_the_bus_by_arm_motion_alone_in_mujoco(tmp_path):
    """The UR5e turns its 60 kg bus by 10 deg about z and brings the end-effector back to its start pose."""
    task = rsplan.load_task(ARMS / "ur5e_bus60_turn10deg.toml")
    p = rsplan.plan(task)
    run = sim.run(p, out=tmp_path, record=False)
    rep = run.report()
    assert run.verdict == "pass", rep["failures"]
    _hold_figures_hold(rep)
    m = rep["measured"]
    assert m["final_base_attitude_error_deg"] < 1e-4  # measured in MuJoCo, against the goal's attitude
    assert abs(m["final_base_attitude_rpy_deg"][2] - 10.0) < 1e-4 and m["final_base_rotation_deg"] > 9.99
    assert rep["hold"]["ee_final_error_m"] < 1e-6 and rep["hold"]["distribution"]["reorientable"]
    assert m["ee_position_error_m_max"] < 1e-6
    tr = p.trajectory
    assert np.linalg.norm(tr.ee_pos[-1] - task.goal_position) < 1e-6 and np.linalg.norm(task.goal_position - tr.ee_pos[0]) < 1e-6


def _limits_task(tmp_path, extra: str) -> Path:
    text = (ARMS / "ur5e_bus500_reach30_held_5deg.toml").read_text().replace('model = "../../mjcf/',
                                                                               f'model = "{ROOT}/mjcf/')
    text = text.split("[expect]")[0].replace('redundancy = "auto"', 'redundancy = "auto"\nlaw = "limits"\n' + extra)
    path = tmp_path / "ur5e_limits.toml"
    path.write_text(text)
    return path


def test_the_limits_law_times_a_spatial_path_by_the_joint_limits(tmp_path):
    quintic = rsplan.plan(rsplan.load_task(ARMS / "ur5e_bus500_reach30_held_5deg.toml"))
    task = rsplan.load_task(_limits_task(tmp_path, "joint_speed_deg_s = 30.0"))
    p = rsplan.plan(task)
    assert p.realizable, p.detail
    tq, tl = quintic.trajectory, p.trajectory
    assert tl.duration_s < 0.5 * tq.duration_s
    # the same joint path, travelled faster: the same peak base rotation and the same end state
    assert abs(tl.rotation_deg.max() - tq.rotation_deg.max()) < 1e-4  # (sampled at other times)
    assert np.abs(tl.theta[-1] - tq.theta[-1]).max() < 1e-7 and np.abs(tl.quat[-1] - tq.quat[-1]).max() < 1e-9
    rep = p.report()
    assert rep["timing"]["law"] == "limits" and rep["timing"]["binding"] == {"speed": 1}
    assert rep["timing"]["joint_limits"]["joint_torque_nm"] == [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]  # from the MJCF
    run = sim.run(p, out=tmp_path, record=False)
    m = run.report()["measured"]
    assert run.verdict == "pass", run.report()["failures"]
    assert max(m["joint_rate_deg_s_max"]) <= 30.0 * 1.01 and max(m["joint_rate_deg_s_max"]) > 29.0  # it binds
    assert all(t <= lim for t, lim in zip(m["joint_torque_nm_max"], [150.0] * 3 + [28.0] * 3))


def test_a_spatial_run_is_judged_against_the_joint_limits(tmp_path):
    """The quintic path at 10 s, judged against a speed limit it exceeds: the run fails and says which joint."""
    import dataclasses

    task = rsplan.load_task(_limits_task(tmp_path, "joint_speed_deg_s = 0.5"))
    p = rsplan.plan(dataclasses.replace(task, law="quintic"))
    run = sim.run(p, out=tmp_path, record=False)
    assert run.verdict == "fail"
    assert any("rate max" in f and "exceeds its limit 0.5000 deg/s" in f for f in run.report()["failures"])


def test_a_limits_task_without_a_speed_limit_is_one_line_and_exit_2(tmp_path):
    path = _limits_task(tmp_path, "")
    out = subprocess.run([sys.executable, "-m", "sim", "plan", str(path)], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 2
    lines = [line for line in out.stderr.splitlines() if line.startswith("rsplan: error:")]  # (status lines indented)
    assert len(lines) == 1 and "needs a speed limit for every joint" in lines[0] and "joint_speed_deg_s" in lines[0]
    assert "Traceback" not in out.stderr and not list(tmp_path.glob("*.json"))


def _six_urdf() -> str:
    """A 6-joint spatial arm as a URDF (a fixed tool link, joint damping, <limit velocity effort>)."""
    links = ["base_link", "l1", "l2", "l3", "l4", "l5", "l6", "tool0"]
    axes = ["0 0 1", "0 1 0", "0 1 0", "1 0 0", "0 1 0", "1 0 0"]
    origins = ["0 0 0.3", "0 0 0.1", "0 0 0.4", "0.3 0 0", "0.1 0 0", "0.1 0 0", "0.05 0 0"]
    masses = [100, 4, 6, 3, 1.5, 1, 0.5, 0.2]
    x = ['<?xml version="1.0"?>', '<robot name="six">']
    for n, m in zip(links, masses):
        i = 10 if n == "base_link" else m * 0.01
        x.append(f'<link name="{n}"><inertial><origin xyz="0 0 0"/><mass value="{m}"/>'
                 f'<inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial></link>')
    for k in range(6):
        x.append(f'<joint name="j{k + 1}" type="revolute"><parent link="{links[k]}"/><child link="{links[k + 1]}"/>'
                 f'<origin xyz="{origins[k]}"/><axis xyz="{axes[k]}"/>'
                 '<limit lower="-3" upper="3" effort="100" velocity="1.5"/><dynamics damping="0.5"/></joint>')
    x.append(f'<joint name="tool" type="fixed"><parent link="l6"/><child link="tool0"/><origin xyz="{origins[6]}"/></joint>')
    return "\n".join(x + ["</robot>"])


def test_a_spatial_urdf_is_read_as_published_and_timed_by_its_own_limits(tmp_path):
    """A URDF (gravity on, a fixed base link to float, a fixed tool link, damping, velocity and
    effort limits): converted and listed, planned with law = "limits" from the URDF's own limits,
    and run in MuJoCo within them."""
    (tmp_path / "six.urdf").write_text(_six_urdf())
    (tmp_path / "six.toml").write_text('name = "six-urdf"\nmodel = "six.urdf"\n\n[robot]\nbase_body = "base_link"\n'
                                       'end_effector = "tool0"\n\n[start]\njoints_deg = [10.0, 20.0, -40.0, 10.0, 30.0, 5.0]\n\n'
                                       '[goal]\nposition_m = [0.55, 0.2, 0.75]\norientation = "free"\n\n[limits]\n'
                                       'base_rotation_deg = 5.0\n\n[grid]\ncells = 16\nsamples = 10000\n\n'
                                       '[timing]\nlaw = "limits"\n')
    run = sim.run(rsplan.load_task(tmp_path / "six.toml"), out=tmp_path / "out", record=False)
    rep = run.report()
    assert run.verdict == "pass", rep["failures"]
    conv = " | ".join(rep["model_conversions"])
    for what in ("URDF read by MuJoCo's importer", "free joint added to the base body 'base_link'",
                 "gravity set to zero", "fused into 'l6'"):
        assert what in conv
    lim = rep["timing"]["joint_limits"]
    assert lim["sources"]["speed"] == "the URDF's <limit velocity>" and lim["joint_torque_nm"] == [100.0] * 6
    assert max(rep["measured"]["joint_rate_deg_s_max"]) <= math.degrees(1.5) * 1.01
    assert rep["sim"]["joint_passive"]["damping_nms_per_rad"] == {f"j{k}": 0.5 for k in range(1, 7)}
