"""The collision margin as a constraint of the hold planner (rsplan.hold.clearance), planar and spatial.

Each planning test is a hold task whose hold path, planned with ``[collision] enabled = false``,
comes within the margin (checked here by MuJoCo's mj_geomDistance on the plan's trajectory, with
the base where the plan predicts it), and which with the margin as a constraint is realizable
with a path that keeps it (the same independent check, and the plan's own certification). The
constraint's numbers are checked against mj_geomDistance with the base anywhere, and its
derivatives against central differences."""
from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

import rsplan
from rsplan.core import rotation
from rsplan.core.outcome import REASON_COLLISION, REASON_HOLD, REASON_OK, reason_kind
from rsplan.hold import clearance as hc
from rsplan.planners.collision_stage import collision_set
from rsplan.tasks.collision import CollisionSpec
from rsplan.tasks.planar import parse_task

ROOT = Path(__file__).resolve().parents[3]
MARGIN = 0.05


def _planar_task(text_extra: str, name: str = "paper_3dof_coplanar"):
    text = (ROOT / "tasks" / f"{name}.toml").read_text(encoding="utf-8")
    model = text.split('model = "')[1].split('"')[0]
    text = text.replace(f'model = "{model}"', f'model = "{(ROOT / "tasks" / model).resolve().as_posix()}"')
    return parse_task('planner = "hold"\n' + text + text_extra, "t.toml", ROOT)


def _independent_clearance(model, names, pairs, theta, quats) -> np.ndarray:
    """(k, npairs) mj_geomDistance of the named geom ``pairs`` with the chain's hinges at ``theta``
    (k, n) and the base at attitude ``quats`` (k, 4) (its position anywhere: 1 m off the origin)."""
    data = mujoco.MjData(model)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in names]
    jq = [int(model.jnt_qposadr[model.body_jntadr[b]]) for b in ids[1:]]
    q0 = int(model.jnt_qposadr[model.body_jntadr[ids[0]]])
    g = [(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, a), mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, b))
         for a, b in pairs]
    out = np.empty((len(theta), len(g)))
    for k, (th, q) in enumerate(zip(theta, quats)):
        data.qpos[:] = model.qpos0
        data.qpos[q0:q0 + 7] = [1.0, -0.5, 0.3, *q]
        data.qpos[jq] = th
        mujoco.mj_kinematics(model, data)
        out[k] = [mujoco.mj_geomDistance(model, data, a, b, 10.0, None) for a, b in g]
    return out


def _planar_clearance_along(p, pairs) -> float:
    tr = p.trajectory
    t = np.linspace(0.0, tr.duration_s, 4 * len(tr.t))
    theta, _, psi0 = tr.evaluate(t)
    return float(_independent_clearance(p.robot.model, p.kin.chain.body_names, pairs, theta,
                                        rotation.from_yaw(psi0)).min())


def test_the_planar_hold_path_keeps_the_margin_its_unconstrained_path_breaks():
    """The coplanar arm (link 1 in link 3's plane): the hold planner's path to the goal swings link 3
    across link 1; with the margin as a constraint it goes around, and the plan is realizable."""
    pair = [("link1_geom", "link3_geom")]
    free = rsplan.plan(_planar_task(f"\n[collision]\nmargin_m = {MARGIN}\nenabled = false\n"))
    assert free.realizable and free.hold is not None and free.collision_check is None
    assert _planar_clearance_along(free, pair) < -0.1  # crossing: 0.16 m deep
    held = rsplan.plan(_planar_task(f"\n[collision]\nmargin_m = {MARGIN}\n"))
    assert held.realizable and held.reason == REASON_OK and held.hold is not None
    assert held.collision_check.clear and held.collision_check.min_m >= MARGIN
    assert _planar_clearance_along(held, pair) >= MARGIN
    r = held.report()["hold"]
    assert r["clearance"]["pairs"] == ["link1_geom / link3_geom"] and r["clearance"]["margin_m"] == MARGIN
    assert r["attempts"][r["chosen"]]["below_margin"] is None


def test_a_goal_that_no_configuration_reaches_clear_is_refused_for_the_collision_naming_the_pair():
    p = rsplan.plan(_planar_task("\n[collision]\nmargin_m = 0.4\n"))
    assert not p.realizable and p.reason == REASON_COLLISION and reason_kind(p.reason) == "search"
    assert "every configuration of the goal" in p.detail and "base_box / link2_geom" in p.detail


def test_a_search_the_margin_stops_names_the_pair(monkeypatch):
    """A wall across joint 3 between the start and every goal (a made-up clearance): no path keeps it,
    and the refusal says the attempts ended within the margin of that pair."""
    from rsplan.hold import paths, stage
    from rsplan.planar.attitude import annulus
    from rsplan.planar.kinds import make_kinematics
    from rsplan.planners.planar import load_task_model, ranges_stage

    monkeypatch.setattr(paths, "ITERATION_BUDGET", 60)
    task = _planar_task("", "paper_3dof")
    kin = make_kinematics(load_task_model(task)[0])
    mid = math.radians(-22.5)  # the start's joint 3 is -30 deg, the goals' -15 and 85.7 deg
    wall = hc.HoldClearance(("wall / link3",), 0.0, np.array([[0.0, 0.0, 1.0]]),
                            lambda th: np.abs(th[:, [2]] - mid) - 0.05, (), 64)
    out, search, path = stage.hold_search(task, kin, ranges_stage(task, kin, annulus(kin)).practical, wall)
    # The attempt also ended outside the band or off the final attitude: the search cannot tell which
    # constraint made it fail, so the reason stays the hold planner's, with the pair named.
    assert path is None and out.reason == REASON_HOLD and reason_kind(out.reason) == "search"
    assert "ended within the collision margin (wall / link3)" in out.detail and search.attempts
    assert all(a.blocked == ("wall / link3", False) for a in search.attempts)


def test_the_refusal_is_the_collision_only_when_the_margin_alone_stopped_every_attempt():
    alone, detail = hc.refusal("the hold planner (2 optimisations)", [("a / b", True), ("a / b", True)], 0.05, "")
    assert alone and "keeps a / b outside the margin 0.05 m" in detail
    mixed, detail = hc.refusal("the hold planner (2 optimisations)", [("a / b", True), ("c / d", False)], 0.05, "")
    assert not mixed and "2 of 2 ended within the collision margin (a / b, c / d)" in detail
    none, detail = hc.refusal("the hold planner (1 optimisation)", [(None, False)], 0.05, "")
    assert not none and "margin" not in detail


def _unit_quats(k: int, seed: int) -> np.ndarray:
    q = np.random.default_rng(seed).standard_normal((k, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _random_theta(n: int, k: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (k, n))


@pytest.mark.parametrize("name", ["paper_3dof_coplanar", "paper_3dof_antenna"])
def test_the_planar_constraint_is_mujocos_distance_with_the_base_anywhere(name):
    """In the plane (link 1 / link 3 of the coplanar arm; the antenna against link 2, whose heights
    meet) and by mj_geomDistance (the antenna against link 3, which spans only part of link 3's
    heights): each equals MuJoCo's distance with the base turned and shifted anywhere."""
    task = _planar_task("\n[collision]\nmargin_m = 0.05\n", name)
    from rsplan.planners.planar import load_task_model

    chain, robot = load_task_model(task)
    cset = collision_set(robot.model, chain.body_names, task.collision, "t", planar=True)
    clr = hc.planar_clearance(robot.model, chain, cset)
    assert clr is not None and set(clr.labels) == set(cset.labels)
    theta = _random_theta(chain.n, 400)
    quats = _unit_quats(400, 1)
    pairs = [tuple(lab.split(" / ")) for lab in clr.labels]
    ref = _independent_clearance(robot.model, chain.body_names, pairs, theta, quats)
    cap = MARGIN + hc.CAP_M  # mj_geomDistance's distmax in the constraint; the plane's distances have none
    got = np.minimum(clr.at(theta), cap)
    apart = ref > 1e-6
    assert apart.mean() > 0.5
    assert np.abs(got[apart] - np.minimum(ref[apart], cap)).max() < 1e-6
    assert (got[~apart] <= 1e-9).all()  # overlapping reads as overlapping


def _spatial_bus():
    task = rsplan.load_task(ROOT / "tasks" / "spatial" / "spatial_6dof_through_bus.toml")
    from rsplan.planners.spatial import load_task_model

    chain, robot = load_task_model(task)
    cset = collision_set(robot.model, chain.body_names, CollisionSpec(margin_m=MARGIN), "t", planar=False)
    return chain, robot, cset


def test_the_spatial_constraint_is_mujocos_distance_with_the_base_anywhere():
    chain, robot, cset = _spatial_bus()
    clr = hc.spatial_clearance(robot.model, chain.body_names, cset)
    theta = _random_theta(chain.n, 150, seed=2) * 0.6
    quats = _unit_quats(150, 3)
    data = mujoco.MjData(robot.model)
    ref = np.empty((len(theta), len(cset.pairs)))
    for k, (th, q) in enumerate(zip(theta, quats)):  # by geom id: most geoms of this model have no name
        data.qpos[:7] = [0.4, 1.0, -2.0, *q]
        data.qpos[7:] = th
        mujoco.mj_kinematics(robot.model, data)
        ref[k] = [mujoco.mj_geomDistance(robot.model, data, p.geom1, p.geom2, 10.0, None) for p in cset.pairs]
    assert cset.pairs and np.abs(clr.at(theta) - np.minimum(ref, MARGIN + hc.CAP_M)).max() < 1e-9


def test_a_pair_with_a_body_fixed_to_the_world_is_left_to_the_final_check():
    xml = (ROOT / "mjcf" / "spatial_6dof_bus.xml").read_text(encoding="utf-8").replace(
        "<worldbody>", '<worldbody>\n    <geom name="target" type="sphere" pos="3 0 1" size="0.1"/>')
    model = mujoco.MjModel.from_xml_string(xml)
    chain, _, _ = _spatial_bus()
    cset = collision_set(model, chain.body_names, CollisionSpec(margin_m=MARGIN), "t", planar=False)
    clr = hc.spatial_clearance(model, chain.body_names, cset)
    world = [p.label for p in cset.pairs if "target" in p.label]
    assert world and [s for s, _ in clr.skipped] == world
    assert not set(world) & set(clr.labels) and all("fixed to the world" in why for _, why in clr.skipped)


def _rows_case(kind: str):
    if kind == "planar":
        from rsplan.planners.planar import load_task_model

        task = _planar_task("\n[collision]\nmargin_m = 0.05\n", "paper_3dof_antenna")
        chain, robot = load_task_model(task)
        cset = collision_set(robot.model, chain.body_names, task.collision, "t", planar=True)
        clr = hc.planar_clearance(robot.model, chain, cset)
        ts, tg = np.asarray(task.start_joints), np.radians([150.0, -60.0, 40.0])
    else:
        chain, robot, cset = _spatial_bus()
        clr = hc.spatial_clearance(robot.model, chain.body_names, cset)
        ts = np.radians([20.0, 76.0, -55.7, 30.0, 30.2, 15.0])
        tg = ts + np.radians([60.0, -20.0, 10.0, 5.0, 0.0, 0.0])
    b = 0.1 * np.random.default_rng(4).standard_normal(6 * len(ts))
    return clr, ts, tg, b


@pytest.mark.parametrize("kind", ["planar", "spatial"])
def test_the_distances_and_the_rows_derivatives_match_central_differences(kind):
    clr, ts, tg, b = _rows_case(kind)
    th = ts + np.outer(np.linspace(0, 1, 9), tg - ts)
    _, D = clr.with_gradient(th)
    h = 1e-5
    fd = np.stack([(clr.at(th + h * e) - clr.at(th - h * e)) / (2 * h) for e in np.eye(len(ts))], axis=-1)
    smooth = np.abs(fd - D).max(axis=-1) < 1e-3  # away from a switch of the closest features
    assert smooth.mean() > 0.9 and np.abs(fd - D)[smooth].max() < 2e-5
    rows = hc.Rows(clr, ts, tg, 6)
    J = rows.jacobian(b)
    fdr = np.stack([(rows.value(b + h * e) - rows.value(b - h * e)) / (2 * h) for e in np.eye(len(b))], axis=-1)
    assert J.shape == (hc.WINDOWS, len(b)) and np.abs(fdr - J).max() < 1e-3 * max(1.0, np.abs(J).max())


@pytest.mark.parametrize("kind", ["planar", "spatial"])
def test_each_row_lies_below_the_clearance_between_its_points(kind):
    """A window's row is at most the least clearance, less the margin, on the path between its
    points (the path sampled 16 times finer): the motion bound covers the chord, and the soft
    minimum lies below the least bound."""
    clr, ts, tg, b = _rows_case(kind)
    rows = hc.Rows(clr, ts, tg, 6)
    val = rows.value(b)
    from rsplan.hold.paths import joint_path

    fine = np.linspace(0.0, 1.0, 16 * clr.points + 1)
    d = clr.at(joint_path(ts, tg, b.reshape(6, -1), fine)[0]).min(axis=1) - clr.margin_m
    for w, v in zip(rows.windows, val):
        seg = d[16 * w[0]:16 * (w[-1] + 1) + 1]
        assert v <= seg.min() + 1e-9
    low, pair = rows.binding(b)
    assert low <= d.min() + 1e-9 and pair in clr.labels


def _boom_task(tmp_path: Path, enabled: bool):
    """The 6-DOF arm of mjcf/spatial_6dof_bus.xml from a stretched start, its joint 1 swung by 60 deg
    (the goal: where that straight joint path ends, base attitude included, so that without
    obstacles the hold planner's path is near it); a sphere fixed to the bus (the end of a boom,
    in this test's copy of the model) sits on the forearm's way, 0.12 m above its middle."""
    from rsplan.hold import spatial_paths as hp
    from rsplan.planners.spatial import load_task_model
    from rsplan.spatial.chain import frames

    start = np.radians([20.0, 76.0, -55.7, 30.0, 30.2, 15.0])
    goal = start + np.radians([60.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    src = (ROOT / "mjcf" / "spatial_6dof_bus.xml").read_text(encoding="utf-8")
    m = mujoco.MjModel.from_xml_string(src)
    d = mujoco.MjData(m)
    d.qpos[:7], d.qpos[7:] = [0, 0, 0, 1, 0, 0, 0], 0.5 * (start + goal)
    mujoco.mj_kinematics(m, d)
    c = d.geom_xpos[m.body_geomadr[m.body("forearm").id]] + [0.0, 0.0, 0.12]
    (tmp_path / "boom.xml").write_text(src.replace(
        '<geom name="base_box"', f'<geom name="boom" type="sphere" pos="{float(c[0])!r} {float(c[1])!r} {float(c[2])!r}" size="0.06"/>\n'
                                 '      <geom name="base_box"'), encoding="utf-8")
    def write(goal_keys: str) -> object:
        vec = lambda v: "[" + ", ".join(repr(float(x)) for x in v) + "]"
        (tmp_path / "t.toml").write_text(
            f'name = "boom"\nmodel = "boom.xml"\nplanner = "hold"\n[start]\njoints_deg = {vec(np.degrees(start))}\n'
            f'base_attitude_rpy_deg = [0.0, 0.0, 0.0]\n[goal]\n{goal_keys}[limits]\nbase_rotation_deg = 10.0\n'
            f'[timing]\nsegment_duration_s = 10.0\ninterval_s = 0.05\n'
            f'[collision]\nmargin_m = {MARGIN}\nenabled = {str(enabled).lower()}\n', encoding="utf-8")
        return rsplan.load_task(tmp_path / "t.toml"), vec

    task, vec = write('position_m = [0.0, 0.0, 0.0]\norientation = "free"\n')
    chain = load_task_model(task)[0]
    straight = hp.check_path(chain, start, goal, np.zeros((6, 6)), 0, task.start_quat, task.start_quat, False,
                             np.zeros(3))
    f = frames(chain, goal, straight.q_end)
    from scipy.spatial.transform import Rotation

    ee = rotation.from_xyzw(Rotation.from_matrix(np.asarray(f.ee_rot).reshape(3, 3)).as_quat())
    return write(f"position_m = {vec(np.asarray(f.ee_pos).reshape(3))}\norientation_rpy_deg = {vec(rotation.rpy_deg(ee))}\n"
                 f"base_attitude_quat = {vec(straight.q_end)}\n")[0]


def _spatial_clearance_along(p) -> float:
    tr = p.trajectory
    t = np.linspace(0.0, tr.duration_s, 4 * len(tr.t))
    theta, quat = tr.state(t)
    model = p.robot.model
    boom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "boom")
    arm = [g for g in range(model.ngeom) if model.geom_bodyid[g] not in (0, model.geom_bodyid[boom])]
    data = mujoco.MjData(model)
    least = np.inf
    for th, q in zip(theta, quat):
        data.qpos[:7] = [0.4, 1.0, -2.0, *q]
        data.qpos[7:] = th
        mujoco.mj_kinematics(model, data)
        least = min(least, min(mujoco.mj_geomDistance(model, data, boom, g, 10.0, None) for g in arm))
    return float(least)


def test_the_spatial_hold_path_keeps_the_margin_its_unconstrained_path_breaks(tmp_path):
    free = rsplan.plan(_boom_task(tmp_path, enabled=False))
    assert free.realizable and free.hold is not None and free.collision_check is None
    assert _spatial_clearance_along(free) < 0.0  # the forearm passes through the boom's end
    held = rsplan.plan(_boom_task(tmp_path, enabled=True))
    assert held.realizable and held.reason == REASON_OK and held.hold is not None
    assert held.collision_check.clear and held.collision_check.min_m >= MARGIN
    assert _spatial_clearance_along(held) >= MARGIN
    r = held.report()["hold"]
    assert "boom / forearm/geom0" in r["clearance"]["pairs"] and r["clearance"]["left_to_the_final_check"] == []
