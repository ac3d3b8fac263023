"""Models as users have them (rsplan.model.robot): MJCF or URDF, with the task's [robot] names.

A URDF is read by MuJoCo's importer and made a free-floating planar system (free joint on the
base, zero gravity, contacts off), each change listed; its chain must be the one an equivalent
MJCF written by hand gives. Bad names and bad files are one line.
"""
from __future__ import annotations

import numpy as np
import pytest

from rs_helpers import ROOT
from rsplan.planar.kinds import make_kinematics
from rsplan.core.errors import ModelError, TaskError
from rsplan.planar.chain import chain_from_mjmodel
from rsplan.model.robot import EE_SITE, RobotSpec, load_robot, urdf_speed_limits
from rsplan.tasks.planar import parse_task

URDF = ROOT / "mjcf" / "light_4dof.urdf"
TIP = RobotSpec(end_effector="link4", end_effector_offset_m=(0.5, 0.0, 0.0))

# The same robot written by hand in MJCF, from the URDF's numbers (inertias as the URDF gives
# them: principal axes along the link).
MJCF = """<mujoco><compiler angle="radian"/><option gravity="0 0 0"><flag contact="disable"/></option><worldbody>
<body name="bus"><freejoint/><inertial pos="0 0 0" mass="40" diaginertia="2.6667 2.6667 4.2667"/>
 <body name="link1" pos="0.4 0 0"><joint name="shoulder" axis="0 0 1" range="-3.14159 3.14159"/>
  <inertial pos="0.25 0 0" mass="2.5" diaginertia="0.0005 0.052083 0.052083"/>
  <body name="link2" pos="0.5 0 0"><joint name="elbow" axis="0 0 1" range="-3.14159 3.14159"/>
   <inertial pos="0.25 0 0" mass="2.5" diaginertia="0.0005 0.052083 0.052083"/>
   <body name="link3" pos="0.5 0 0"><joint name="wrist1" axis="0 0 1" range="-3.14159 3.14159"/>
    <inertial pos="0.25 0 0" mass="2.5" diaginertia="0.0005 0.052083 0.052083"/>
    <body name="link4" pos="0.5 0 0"><joint name="wrist2" axis="0 0 1" range="-3.14159 3.14159"/>
     <inertial pos="0.25 0 0" mass="2.5" diaginertia="0.0005 0.052083 0.052083"/>
     <site name="tip" pos="0.5 0 0"/>
</body></body></body></body></body></worldbody></mujoco>"""


def test_a_urdf_becomes_a_free_floating_planar_system_and_says_how():
    r = load_robot(URDF, TIP)
    m = r.model
    assert r.base == "bus" and r.site == EE_SITE
    assert r.conversions == ("URDF read by MuJoCo's importer", "free joint added to the base body 'bus'",
                             "gravity set to zero", "contacts switched off",
                             f"site '{EE_SITE}' added on body 'link4' at [0.5, 0.0, 0.0] m (the end-effector)")
    assert np.all(m.opt.gravity == 0) and m.jnt_type[0] == 0  # free joint first
    assert m.body("bus").mass[0] == pytest.approx(40.0)  # the root link is a body, not the world
    assert m.ngeom == 5  # the visuals are kept (one box, four cylinders)
    assert [float(m.jnt_actfrcrange[m.joint(j).id][1]) for j in ("shoulder", "elbow", "wrist1", "wrist2")] == \
        [8.0, 6.0, 4.0, 2.0]  # <limit effort>
    assert r.joint_speed_limits == {"shoulder": 1.0, "elbow": 1.2, "wrist1": 1.5, "wrist2": 2.0}


def test_the_urdf_chain_is_the_hand_written_mjcf_chain(tmp_path):
    (tmp_path / "same.xml").write_text(MJCF)
    a = chain_from_mjmodel(load_robot(URDF, TIP).model, "bus", EE_SITE)
    b_robot = load_robot(tmp_path / "same.xml", RobotSpec(end_effector="tip"))
    assert b_robot.base == "bus" and b_robot.conversions == ()
    b = chain_from_mjmodel(b_robot.model, "bus", "tip")
    for key in ("masses", "inertias", "a", "b", "beta", "signs", "joint_ranges"):
        np.testing.assert_allclose(getattr(a, key), getattr(b, key), atol=1e-9, err_msg=key)
    np.testing.assert_allclose(make_kinematics(a).vm.vectors, make_kinematics(b).vm.vectors, atol=1e-12)


def test_urdf_speed_limits_skip_joints_without_one(tmp_path):
    p = tmp_path / "r.urdf"
    p.write_text('<robot name="r"><joint name="a"><limit velocity="2.5"/></joint><joint name="b"><limit effort="1"/>'
                 '</joint><joint name="c"/></robot>')
    assert urdf_speed_limits(p) == {"a": 2.5}


@pytest.mark.parametrize("robot, words", [
    (RobotSpec(base_body="hub"), ["[robot] base_body", "no body named 'hub'"]),
    (RobotSpec(end_effector="claw"), ["[robot] end_effector", "no site or body named 'claw'"]),
    (RobotSpec(), ["no site named 'end_effector'", "[robot] end_effector"]),
])
def test_bad_names_are_one_line(robot, words):
    with pytest.raises(ModelError) as ei:
        load_robot(URDF, robot)
    assert "\n" not in str(ei.value) and all(w in str(ei.value) for w in words), str(ei.value)


def test_an_offset_goes_with_a_body_not_a_site(tmp_path):
    (tmp_path / "same.xml").write_text(MJCF)
    with pytest.raises(ModelError, match="'tip' is a site; an offset goes with a body"):
        load_robot(tmp_path / "same.xml", RobotSpec(end_effector="tip", end_effector_offset_m=(0.1, 0, 0)))


def test_a_urdf_mujoco_cannot_read_is_one_line(tmp_path):
    p = tmp_path / "bad.urdf"
    p.write_text("<robot name='x'><link name='a'><inertial><mass value='oops'/></inertial></link></robot>")
    with pytest.raises(ModelError) as ei:
        load_robot(p)
    assert "URDF cannot be read" in str(ei.value) and "\n" not in str(ei.value)


TASK = f'''name = "t"
model = "{URDF.as_posix()}"
[start]
joints_deg = [30.0, 60.0, -30.0, -30.0]
base_attitude_deg = 0.0
[goal]
pose = [-0.966, -0.065, 173.0]
[limits]
base_attitude_deg = [-30.0, 30.0]
'''


@pytest.mark.parametrize("table, key, words", [
    ('[robot]\nend_effector_offset_m = [0.5, 0.0, 0.0]\n', "robot.end_effector_offset_m", ["needs [robot] end_effector"]),
    ('[robot]\nend_effector = "link4"\nend_effector_offset_m = [0.5, 0.0]\n', "robot.end_effector_offset_m",
     ["expected 3 values"]),
    ('[robot]\nbase_body = 3\n', "robot.base_body", ["name of a body"]),
    ('[robot]\nend_effector = ""\n', "robot.end_effector", ["name of a body or a site"]),
    ('[robot]\nbase = "bus"\n', "robot.base", ["unknown key"]),
])
def test_bad_robot_tables_are_one_line(tmp_path, table, key, words):
    with pytest.raises(TaskError) as ei:
        parse_task(TASK + table, "t.toml", tmp_path)
    msg = str(ei.value)
    assert f": {key}: " in msg and all(w in msg for w in words), msg


def test_planner_plant_and_recording_read_the_same_converted_model(tmp_path):
    """A URDF task is planned, executed in MuJoCo (the plant converts the file the same way:
    its chain must match the plan's) and its report lists the conversions."""
    from rsplan.planners.planar import plan
    from rsplan.reports.planar import plan_report
    from sim.physics.plant import build_plant

    text = TASK + '[robot]\nend_effector = "link4"\nend_effector_offset_m = [0.5, 0.0, 0.0]\n'
    text = text.replace("[-0.966, -0.065, 173.0]", "[1.2, 1.0, 40.0]")
    text += "[grid]\nsize = [5.0, 5.0, 360.0]\ncells = [32, 32, 32]\nbase_step_deg = 2.0\n"
    p = plan(parse_task(text, "t.toml", tmp_path), with_cross_check=False)
    rep = plan_report(p)
    assert rep["model_conversions"][1] == "free joint added to the base body 'bus'"
    assert rep["robot"] == {"base_body": "bus", "end_effector_site": EE_SITE}
    plant = build_plant(URDF, p.kin.chain, integrator="RK4", timestep_s=1e-3, robot=p.task.robot)
    for key in ("masses", "inertias", "a", "b", "beta", "joint_ranges"):
        np.testing.assert_array_equal(getattr(plant.chain, key), getattr(p.kin.chain, key))
    assert plant.model.body(plant.base_body).name == "bus" and plant.model.opt.gravity.tolist() == [0, 0, 0]
