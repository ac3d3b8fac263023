"""The [collision] table: its keys at their edges, each bad value one line naming the key, and
names the model does not have refused when the model is read."""
from __future__ import annotations

from pathlib import Path

import pytest

from rsplan.core.errors import TaskError
from rsplan.tasks.collision import CollisionSpec
from rsplan.tasks.planar import parse_task
from rsplan.tasks.spatial import parse_spatial_task

ROOT = Path(__file__).resolve().parents[3]
PLANAR = (ROOT / "tasks" / "paper_3dof_antenna.toml").read_text().split("[expect]")[0]
SPATIAL = (ROOT / "tasks" / "spatial" / "spatial_6dof_through_bus.toml").read_text().split("[expect]")[0]


def _planar(extra: str):
    return parse_task(PLANAR + extra, "t.toml", ROOT / "tasks")


def _spatial(extra: str):
    return parse_spatial_task(SPATIAL + extra, "s.toml", ROOT / "tasks" / "spatial")


def test_defaults_and_values():
    assert _planar("").collision == CollisionSpec()
    spec = _planar('[collision]\nmargin_m = 0.05\nexclude = [["link1_geom", "link3_geom"]]\n'
                   'pairs = [["antenna", "link2"]]\nenabled = true\n').collision
    assert spec == CollisionSpec(0.05, (("antenna", "link2"),), (("link1_geom", "link3_geom"),), True)
    assert _spatial("[collision]\nmargin_m = 0.1\n").collision.margin_m == 0.1


@pytest.mark.parametrize("body, key", [
    ("margin_m = -0.01", "collision.margin_m"), ("margin_m = nan", "collision.margin_m"),
    ("margin_m = 1e300", "collision.margin_m"), ('margin_m = "5 cm"', "collision.margin_m"),
    ('pairs = [["a"]]', "collision.pairs"), ('pairs = "a, b"', "collision.pairs"),
    ('pairs = [["a", 3]]', "collision.pairs"), ('exclude = [["", "b"]]', "collision.exclude"),
    ("enabled = 1", "collision.enabled"), ("tolerance = 0.1", "collision.tolerance"),
])
@pytest.mark.parametrize("parse", [_planar, _spatial])
def test_bad_values_name_their_key(parse, body, key):
    with pytest.raises(TaskError, match=key.replace(".", r"\.")) as e:
        parse(f"[collision]\n{body}\n")
    assert "\n" not in str(e.value)


def test_names_the_model_lacks_are_refused_when_it_is_read():
    import rsplan

    for extra in ('[collision]\npairs = [["nothing", "link3_geom"]]\n', '[collision]\nexclude = [["ghost", "link2"]]\n'):
        task = _planar(extra)
        with pytest.raises(TaskError, match="collision: (pairs|exclude): no geom or body named"):
            rsplan.plan(task)


def test_enabled_false_checks_nothing_and_a_pair_narrows():
    import rsplan

    off = rsplan.plan(_planar("[collision]\nenabled = false\n"))
    assert off.collision.pairs == () and off.report()["collision"]["enabled"] is False
    one = _planar('[collision]\npairs = [["antenna", "link3_geom"]]\n')
    from rsplan.model.robot import load_robot
    from rsplan.planar.chain import chain_from_mjmodel
    from rsplan.planners.collision_stage import collision_set

    robot = load_robot(one.model_path, one.robot)
    chain = chain_from_mjmodel(robot.model, robot.base, robot.site)
    cs = collision_set(robot.model, chain.body_names, one.collision, one.source, planar=True)
    assert [p.label for p in cs.pairs] == ["antenna / link3_geom"]


def test_an_obstacle_attached_to_the_arm_is_refused(tmp_path):
    """A body fixed to a link is fused into it on reading: named as an obstacle, one line says so."""
    import rsplan
    from rsplan.core.errors import ModelError

    xml = (ROOT / "mjcf" / "ffsm_3dof_antenna.xml").read_text().replace(
        '<site name="end_effector"', '<body name="camera" pos="1.0 0 0.96"><geom name="camera_box" type="box" '
        'size="0.1 0.1 0.1"/></body><site name="end_effector"')
    (tmp_path / "m.xml").write_text(xml)
    text = PLANAR.replace('model = "../mjcf/ffsm_3dof_antenna.xml"', f'model = "{tmp_path / "m.xml"}"')
    task = parse_task(text + '[collision]\npairs = [["camera", "antenna"]]\n', "t.toml", tmp_path)
    with pytest.raises(ModelError, match="'camera' is fixed to 'link3', a link of the arm"):
        rsplan.plan(task)
