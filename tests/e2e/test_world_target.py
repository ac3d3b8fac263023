"""An obstacle fixed to the world (a target beside the chain), planar and spatial: read as the
world's geometry, kept clear by the plan and measured in MuJoCo with contacts on."""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

import rsplan
from rsplan.core import rotation
from rsplan.model.collision import chain_qpos
from rsplan.model.robot import load_robot

from tests.sim_helpers import ROOT

TARGET = ('<body name="target" pos="2.1 1.7 0.98"><geom name="target_box" type="box" size="0.15 0.15 0.05" '
          'contype="1" conaffinity="1" density="0"/></body>')


def _with_target(src: Path, dst: Path, body: str) -> Path:
    text = src.read_text()
    i = text.rindex("</worldbody>")
    dst.write_text(text[:i] + body + "\n" + text[i:])
    return dst


def _task(tmp_path: Path, model: Path, src: Path, extra: str = "") -> Path:
    lines = [f'model = "{model}"' if ln.startswith("model =") else ln for ln in src.read_text().splitlines()]
    out = tmp_path / src.name
    out.write_text("\n".join(lines) + "\n" + extra)
    return out


@pytest.fixture(scope="module")
def planar(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("target")
    model = _with_target(ROOT / "mjcf" / "ffsm_3dof.xml", tmp / "ffsm_3dof_target.xml", TARGET)
    src = ROOT / "tasks" / "paper_3dof.toml"
    (tmp / "off").mkdir()
    return model, _task(tmp, model, src), _task(tmp / "off", model, src, "\n[collision]\nenabled = false\n")


def _target_distance(model_path: Path, plan) -> float:
    """The least mj_geomDistance of the target's box and link 3 along the plan's samples, on the
    model as MuJoCo compiles the file (the target a body of its own), the base where the plan
    predicts it and the centre of mass at the origin."""
    m = mujoco.MjModel.from_xml_path(str(model_path))
    d = mujoco.MjData(m)
    tr = plan.trajectory
    qpos = chain_qpos(load_robot(model_path).model, tuple(plan.kin.chain.body_names), tr.theta, rotation.from_yaw(tr.psi0))
    g1, g2 = m.geom("target_box").id, m.geom("link3_geom").id
    fromto = np.zeros(6)
    best = np.inf
    for q in qpos:
        d.qpos[:] = q[: m.nq]
        mujoco.mj_kinematics(m, d)
        best = min(best, mujoco.mj_geomDistance(m, d, g1, g2, 5.0, fromto))
    return float(best)


def test_a_world_fixed_target_is_read_as_the_worlds_geometry(planar):
    model, _, _ = planar
    robot = load_robot(model)
    assert "target" not in [robot.model.body(i).name for i in range(robot.model.nbody)]
    assert int(robot.model.geom_bodyid[robot.model.geom("target_box").id]) == 0
    assert any("fused into 'world'" in c and "target" in c for c in robot.conversions)


def test_the_plan_keeps_clear_of_the_target_and_without_the_check_runs_into_it(planar):
    model, task, off = planar
    p = rsplan.plan(rsplan.load_task(task))
    assert p.realizable and p.collision_reroutes >= 1
    assert [x.label for x in p.collision.pairs] == ["target_box / link3_geom"]
    assert p.collision_check.clear and p.collision_check.min_m > 0.1
    assert _target_distance(model, p) == pytest.approx(p.collision_check.by_pair["target_box / link3_geom"], abs=1e-3)
    q = rsplan.plan(rsplan.load_task(off))
    assert q.realizable and _target_distance(model, q) < 0.0  # the shortest path runs into the box


def test_the_run_measures_the_targets_clearance_with_contacts_on(planar, tmp_path):
    from sim.api import run

    _, task, _ = planar
    report = run(rsplan.load_task(task), out=tmp_path, record=False).report()
    m = report["measured"]
    assert report["verdict"] == "pass", report["failures"]
    assert m["contacts"]["steps"] == 0 and m["min_clearance_m"]["pair"] == "target_box / link3_geom"
    assert m["min_clearance_m"]["value"] == pytest.approx(report["collision"]["path"]["min_clearance_m"], abs=1e-4)


def test_a_spatial_arm_checks_a_target_fixed_to_the_world(tmp_path):
    body = ('<body name="target" pos="0 2.5 0.5"><geom name="target_box" type="box" size="0.1 0.1 0.1" '
            'contype="1" conaffinity="1" density="0"/></body>')
    model = _with_target(ROOT / "mjcf" / "spatial_6dof.xml", tmp_path / "spatial_6dof_target.xml", body)
    src = ROOT / "tasks" / "spatial" / "spatial_6dof_reach.toml"
    p = rsplan.plan(rsplan.load_task(_task(tmp_path, model, src)))
    labels = [x.label for x in p.collision.pairs]
    assert p.realizable and "target_box / hand/geom0" in labels and "target_box / base_box" in labels
    assert p.collision_check.clear
