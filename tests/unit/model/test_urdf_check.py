"""A URDF's values are checked before MuJoCo reads them (rsplan.model.urdf_check): each class of
bad value in the shipped URDF (mjcf/light_4dof.urdf) is one line naming the element, and the
shipped file itself passes."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from rsplan.core.errors import ModelError
from rsplan.model.robot import RobotSpec, load_robot
from rsplan.model.urdf_check import MAX_ELEMENTS, check_urdf

ROOT = Path(__file__).resolve().parents[3]
URDF = ROOT / "mjcf" / "light_4dof.urdf"
TEXT = URDF.read_text()
AXIS = '<joint name="shoulder" type="revolute">\n    <parent link="bus"/><child link="link1"/><origin xyz="0.4 0 0"/><axis xyz="0 0 1"/>'
LIMIT = '<limit lower="-3.14159" upper="3.14159" effort="8" velocity="1.0"/>'


def _write(tmp_path, text) -> Path:
    p = tmp_path / "r.urdf"
    p.write_text(text)
    return p


def test_the_shipped_urdf_passes():
    check_urdf(URDF)
    assert AXIS in TEXT and LIMIT in TEXT  # the strings the cases below edit


@pytest.mark.parametrize("old, new, words", [
    ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 nan"/>', "joint 'shoulder' <axis xyz>: expected 3 finite numbers"),
    ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', "the zero vector is no axis"),
    ('<axis xyz="0 0 1"/>', '<axis xyz="0 1"/>', "<axis xyz>: expected 3 finite numbers"),
    (LIMIT, '<limit lower="1" upper="-1" effort="8" velocity="1.0"/>', "<limit>: lower 1 is above upper -1"),
    (LIMIT, '<limit lower="-1" upper="1" effort="-1" velocity="1.0"/>', "<limit effort>: -1 is negative"),
    (LIMIT, '<limit lower="-1" upper="1" effort="8" velocity="-2"/>', "<limit velocity>: -2 is negative"),
    (LIMIT, '<limit lower="-1" upper="1" effort="8" velocity="nan"/>', "<limit velocity>: expected 1 finite numbers"),
    (LIMIT, '<limit lower="-1" upper="1" effort="8" velocity="fast"/>', "<limit velocity>: expected 1 finite numbers"),
    ('<joint name="shoulder" type="revolute">', '<joint type="revolute">', "URDF joint 1 (of type 'revolute') has no name"),
    ('<origin xyz="0.4 0 0"/><axis', '<origin xyz="1e300 0 0"/><axis', "xyz: 1e+300 m is farther than"),
    ('<origin xyz="0.4 0 0"/><axis', '<origin xyz="0.4 0 0" rpy="0 inf 0"/><axis', "rpy: expected 3 finite numbers"),
])
def test_each_bad_value_is_one_line_naming_the_element(tmp_path, old, new, words):
    assert old in TEXT
    p = _write(tmp_path, TEXT.replace(old, new, 1))
    with pytest.raises(ModelError) as ei:
        load_robot(p, RobotSpec(end_effector="link4", end_effector_offset_m=(0.5, 0, 0)))
    msg = str(ei.value)
    assert "\n" not in msg and words in msg and str(p) in msg, msg


def test_a_urdf_over_the_size_budget_is_refused_before_mujoco_compiles_it(tmp_path):
    links = "".join(f'<link name="l{i}"/>' for i in range(MAX_ELEMENTS + 1))
    p = _write(tmp_path, f'<robot name="big">{links}</robot>')
    with pytest.raises(ModelError, match=f"{MAX_ELEMENTS + 1} links and 0 joints, over the budget of {MAX_ELEMENTS}"):
        check_urdf(p)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_mesh_that_is_a_fifo_is_refused_not_read(tmp_path):
    os.mkfifo(tmp_path / "arm.stl")
    text = TEXT.replace('<geometry><cylinder radius="0.03" length="0.5"/></geometry>',
                        '<geometry><mesh filename="arm.stl"/></geometry>', 1)
    p = _write(tmp_path, text)
    with pytest.raises(ModelError, match="mesh 'arm.stl' is not a regular file"):
        check_urdf(p)
