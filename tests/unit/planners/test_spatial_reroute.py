"""The spatial planner's lazy collision reroute (rsplan.planners.spatial: stage 5, ``_clear_route``):
a fewest-segment path that brings a geom pair within the margin is searched again around the cells
where the end-effector was when it did, and refused, naming the pair, when no detour is found.

The models are mjcf/spatial_6dof_bus.xml (the 6-DOF arm on its bus, collision geoms on) with one
obstacle body fixed to the bus, written here: it moves with the bus, as the bus turns. The reach
is the arm's start keyframe to a goal 0.9 m away, across the hand's axis, the end-effector's
attitude held; the obstacle is placed on the straight line's middle. The clearances the plan
claims are measured again here by MuJoCo's own mj_geomDistance on the trajectory's configurations.
"""
from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pytest

import rsplan
from rs_helpers import ROOT
from rsplan.core.outcome import REASON_COLLISION, REASON_OK
from rsplan.model.collision import chain_qpos
from rsplan.planners import spatial as sp
from rsplan.planners.shared import SharedStages

BUS = ROOT / "mjcf" / "spatial_6dof_bus.xml"
START_EE = np.array([0.48328951, 0.40389645, 2.77192545])  # the keyframe's end-effector, world, m
BASE_AT_START = np.array([-0.07572064239935386, -0.002196782042073509, -0.06893873738049797])  # keyframe base
GOAL = np.array([0.106, -0.184, 2.205])  # 0.90 m from the start, across the hand's axis
ARM = ("shoulder", "upper_arm", "forearm", "wrist1", "wrist2", "hand")


def _write(tmp_path, obstacle_xml: str, collision: str = "") -> object:
    """The bus model with ``obstacle_xml`` (a body in the bus's frame) and a reach task to GOAL."""
    xml = BUS.read_text().replace(
        '<geom name="base_box"',
        "<!-- an obstacle fixed to the bus (fused into it on reading; its geom keeps its name), written by "
        "tests/unit/planners/test_spatial_reroute.py -->\n      " + obstacle_xml + '\n      <geom name="base_box"')
    (tmp_path / "bus_obstacle.xml").write_text(xml)
    (tmp_path / "reach.toml").write_text(f'''name = "reach-past-an-obstacle"
model = "bus_obstacle.xml"
[start]
joints_deg = [20.0, 40.0, -70.0, 30.0, 25.0, 15.0]
base_attitude_rpy_deg = [0.0, 0.0, 0.0]
[goal]
position_m = {[float(x) for x in GOAL]}
orientation_rpy_deg = [-59.903, 25.3567, 95.6401]
[limits]
base_rotation_deg = 10.0
[grid]
cells = 32
[timing]
segment_duration_s = 10.0
interval_s = 0.05
{collision}''')
    return rsplan.load_task(tmp_path / "reach.toml")


def _ball(world_at_start, radius: float) -> str:
    """A sphere whose centre is ``world_at_start`` (world frame, at the start) in the bus's frame."""
    pos = np.asarray(world_at_start) - BASE_AT_START  # the base starts unrotated
    return (f'<body name="obstacle" pos="{pos[0]:.5f} {pos[1]:.5f} {pos[2]:.5f}">'
            f'<geom name="obstacle_ball" type="sphere" size="{radius}"/></body>')


MARGIN = 0.02
DETOUR = dict(obstacle_xml=_ball(START_EE + 0.5 * (GOAL - START_EE), 0.06),
              collision=f"[collision]\nmargin_m = {MARGIN}\n")


def _independent_clearance(task, plan) -> dict:
    """Least distance per (obstacle or bus geom, arm geom) over the trajectory, by mj_geomDistance
    on the MJCF compiled here (not rsplan's reading of it), at 8 configurations per sample interval."""
    model = mujoco.MjModel.from_xml_path(str(task.model_path))
    data = mujoco.MjData(model)
    tr = plan.trajectory
    t = np.linspace(0.0, tr.duration_s, int(round(tr.duration_s / task.interval_s)) * 8 + 1)
    theta, quat = tr.state(t)
    qpos = chain_qpos(model, ("base",) + ARM, theta, quat)
    body = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(b)): g for g, b in enumerate(model.geom_bodyid)}
    obstacles = {"obstacle_ball": mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "obstacle_ball"),
                 "base_box": mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "base_box")}
    out = {}
    for q in qpos:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for oname, og in obstacles.items():
            for link in ARM[1:] if oname == "base_box" else ARM:  # the shoulder stands on the bus's top
                d = mujoco.mj_geomDistance(model, data, og, body[link], 1.0, np.zeros(6))
                key = f"{oname} / {link}/geom0"
                out[key] = min(out.get(key, np.inf), d)
    return out


def test_a_reach_through_an_obstacle_is_rerouted_around_it_and_keeps_the_margin(tmp_path, monkeypatch):
    task = _write(tmp_path, **DETOUR)
    p = rsplan.plan(task)
    assert p.realizable and p.reason == REASON_OK, p.detail
    assert p.collision_reroutes >= 1 and len(p.waypoints) > 2  # a detour, not the straight line
    check = p.collision_check
    assert check.clear and check.certified and check.min_m >= MARGIN
    block = p.report()["collision"]
    assert block["reroutes"] == p.collision_reroutes and block["path"]["min_clearance_m"] == check.min_m
    measured = _independent_clearance(task, p)
    assert min(measured.values()) >= MARGIN, measured
    # denser than the plan's check: never above what it found (obstacle / shoulder is no pair: the
    # shoulder's parent is the bus the obstacle is welded to, MuJoCo's parent-child filter)
    assert set(check.by_pair) >= set(measured) - {"obstacle_ball / shoulder/geom0"}
    for label, d in measured.items():
        if label in check.by_pair:
            assert check.by_pair[label] - 2e-3 < d <= check.by_pair[label] + 1e-9, (label, d, check.by_pair[label])
    # the straight path is the one that collides: without the reroute it is refused
    monkeypatch.setattr(sp, "MAX_REROUTES", 0)
    straight = rsplan.plan(task)
    assert straight.reason == REASON_COLLISION and straight.collision_reroutes == 0
    assert "obstacle_ball / hand/geom0" in straight.detail and "the limit of 0 searches reached" in straight.detail
    assert len(straight.waypoints) == 2


def test_the_planners_of_a_task_share_the_reroute(tmp_path):
    """The reroute is part of stages 1-5: the attitude-aware plan after the paper one takes it, the
    check too (its trajectory is the very one checked), and plans as it does alone."""
    task = _write(tmp_path, **DETOUR)
    shared = SharedStages()
    together = [rsplan.plan(dataclasses.replace(task, planner=pl), shared=shared) for pl in ("paper", "attitude")]
    alone = rsplan.plan(dataclasses.replace(task, planner="attitude"))

    def untimed(p):
        r = p.report()
        r.pop("timings_s"), r.pop("stages_reused")
        return json.dumps(r, sort_keys=True, default=str)

    assert untimed(together[1]) == untimed(alone)
    assert together[1].collision_reroutes == together[0].collision_reroutes >= 1
    assert "collision" in together[1].stages_reused and "collision" not in together[1].timings_s
    assert together[1].collision_check is together[0].collision_check


def test_a_goal_inside_the_obstacle_has_no_detour_and_is_refused_naming_the_pair(tmp_path):
    # a ball of 0.3 m at the goal: however far the bus turns it (within 10 deg), the hand ends in it
    p = rsplan.plan(_write(tmp_path, _ball(GOAL, 0.3), f"[collision]\nmargin_m = {MARGIN}\n"))
    assert not p.realizable and p.reason == REASON_COLLISION and p.reason_kind == "search"
    assert p.trajectory is None and p.collision_reroutes == 0 and p.collision_check.min_m < 0
    assert "obstacle_ball / hand/geom0" in p.detail
    assert "not searched again: the cells around the end-effector where it collides take in the goal's cell" \
        in p.detail
    assert p.report()["collision"]["reroutes"] == 0


def test_a_plate_across_the_reach_is_searched_around_then_refused_saying_how_often(tmp_path):
    """A 4 m plate across the straight line's middle, its pair with the hand alone checked: the
    path is searched again around where the hand meets it; the detour found takes a joint past its
    range, and the plan is refused, naming the pair and how many times it was searched again."""
    d = (GOAL - START_EE) / np.linalg.norm(GOAL - START_EE)
    pos = START_EE + 0.5 * (GOAL - START_EE) - BASE_AT_START
    plate = (f'<body name="wall" pos="{pos[0]:.5f} {pos[1]:.5f} {pos[2]:.5f}" zaxis="{d[0]:.6f} {d[1]:.6f} {d[2]:.6f}">'
             '<geom name="wall_plate" type="box" size="2.0 2.0 0.02"/></body>')
    p = rsplan.plan(_write(tmp_path, plate, f'[collision]\nmargin_m = {MARGIN}\npairs = [["wall_plate", "hand"]]\n'))
    assert p.reason == REASON_COLLISION and p.reason_kind == "search" and p.trajectory is None
    assert p.collision.labels == ["wall_plate / hand/geom0"] and "wall_plate / hand/geom0" in p.detail
    assert p.collision_reroutes >= 1
    assert f"searched {p.collision_reroutes} more time(s) around the cells where it collided" in p.detail
    assert "a joint leaves its range on the path" in p.detail  # why the last search stopped
    assert p.report()["collision"]["reroutes"] == p.collision_reroutes


@pytest.mark.parametrize("planner", ["attitude", "paper"])
def test_the_suite_reach_through_the_bus_is_refused_the_goal_itself_colliding(planner):
    """tasks/spatial/spatial_6dof_through_bus.toml: on the elbow branch the path follows from the
    start, the upper arm is inside the bus at the goal itself (below the margin from t = 5.2 s to
    the end), so the cells to search around take in the goal's: refused, not searched again."""
    p = rsplan.plan(rsplan.load_task(ROOT / "tasks" / "spatial" / "spatial_6dof_through_bus.toml"), planner=planner)
    assert p.reason == REASON_COLLISION and p.collision_reroutes == 0
    assert "base_box / upper_arm/geom0" in p.detail and "take in the goal's cell" in p.detail
    assert p.collision_check.pair == "base_box / upper_arm/geom0" and p.collision_check.min_m < -0.1
    assert max(p.collision_check.below_t_s) == pytest.approx(10.0)  # still inside the bus at the goal


def test_blocked_cells_are_the_cells_and_their_26_neighbours_never_an_end():
    from rsplan.spatial.spaces import Grid3

    grid = Grid3(centre=(0.0, 0.0, 0.0), size=(1.0, 1.0, 1.0), cells=(10, 10, 10))
    mid = np.array([[0.05, 0.05, 0.05]])  # cell (5, 5, 5)
    cells, end = sp.blocked_cells(grid, mid, (np.array([-0.45, -0.45, -0.45]), np.array([0.45, 0.45, 0.45])))
    assert end is None and cells.sum() == 27
    assert cells.reshape(grid.shape)[4:7, 4:7, 4:7].all()
    corner = np.array([[-0.45, -0.45, -0.45]])  # cell (0, 0, 0): its neighbours inside the grid only
    cells, end = sp.blocked_cells(grid, corner, (np.array([0.45, 0.45, 0.45]), np.array([-0.25, -0.25, -0.25])))
    assert end is None and cells.sum() == 8
    _, end = sp.blocked_cells(grid, corner, (np.array([-0.35, -0.35, -0.35]), np.array([0.45, 0.45, 0.45])))
    assert end == "start"  # (1, 1, 1), a neighbour
    _, end = sp.blocked_cells(grid, mid, (np.array([-0.45, -0.45, -0.45]), np.array([0.15, 0.05, -0.05])))
    assert end == "goal"


def test_the_sampled_certificate_refuses_a_line_through_a_blocked_cell():
    """With sampled membership a line whose points all fall in PGRS cells passes at once; around
    blocked cells, one with a point in them does not (the exact shell test's branch is refused the
    same way, before its own test)."""
    from rsplan.spatial.spaces import Grid3

    grid = Grid3(centre=(0.0, 0.0, 0.0), size=(1.0, 1.0, 1.0), cells=(10, 10, 10))
    cert = sp._Certifier(None, grid, np.ones(grid.total, dtype=bool), np.zeros((0, 4)))
    a, b = np.array([-0.45, 0.05, 0.05]), np.array([0.45, 0.05, 0.05])
    assert cert.line(a, b)
    blocked, _ = sp.blocked_cells(grid, np.array([[0.05, 0.35, 0.35]]), (a, b))  # off the line
    cert.around(blocked)
    assert cert.line(a, b)
    blocked, _ = sp.blocked_cells(grid, np.array([[0.05, 0.15, 0.15]]), (a, b))  # (5, 6, 6): its neighbours take in the line
    cert.around(blocked)
    assert not cert.line(a, b) and not cert.line(a, np.array([0.0, 0.05, 0.05]))
    assert cert.line(a, np.array([-0.15, 0.05, 0.05]))  # short of the blocked cells, from x = -0.1 on
