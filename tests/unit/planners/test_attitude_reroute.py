"""The attitude-aware search kept clear of collisions (rsplan.planners.planar: attitude_decision and
_clear_attitude): a path it finds that brings a geom pair within the margin is searched again
around the cells where the end-effector was when it did, and when no search keeps clear the hold
planner is tried and the refusal says that the attitude-aware paths collided.

The model is mjcf/ffsm_4dof.xml (four joints: no PGRS cell is pruned for collisions, so only the
lazy reroute keeps the search clear), written here with its collision geometry set by the test
itself (the file's may change): only the wrist link's capsule and one box fixed to the bus collide.
The task is ffsm_4dof_tight_limit.toml's reach under a tighter limit (+0.3 deg): the straight path
turns the base by 1.29 deg, so the attitude-aware search plans, and its first path (a dog-leg
above the straight line) sweeps the wrist through the box, which the straight path passes 0.52 m
away. The clearances the plan claims are measured again here by MuJoCo's mj_geomDistance on the
joint angles alone (the box moves with the bus, so only the arm's pose in the bus's frame counts).
"""
from __future__ import annotations

import dataclasses
import re

import mujoco
import numpy as np
import pytest

import rsplan
from rs_helpers import ROOT
from rsplan.core.outcome import REASON_BUDGET, REASON_COLLISION, REASON_OK
from rsplan.planar import attitude_search
from rsplan.planners import planar as pl

MODEL = ROOT / "mjcf" / "ffsm_4dof.xml"
BOX_AT = (2.60, 2.84, 0.0)  # in the bus's frame, m: where the first attitude-aware path's wrist passes
BOX_HALF = (0.05, 0.05, 0.1)
MARGIN = 0.02
PAIR = "obstacle_box / wrist_geom"


def _write_model(path, box_at=BOX_AT) -> None:
    """mjcf/ffsm_4dof.xml with only the wrist's capsule (0.06 m, along the link, in the joints'
    plane) and a box fixed to the bus as collision geometry; the file's own pairs and excludes
    dropped, contacts on."""
    spec = mujoco.MjSpec.from_file(str(MODEL))
    for el in list(spec.pairs) + list(spec.excludes):
        spec.delete(el)
    spec.option.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    for g in spec.geoms:
        g.contype, g.conaffinity = 0, 0
    wrist = [g for g in spec.geoms if g.parent.name == "link4"]
    assert len(wrist) == 1, "the wrist link carries one geom"
    g = wrist[0]
    g.name, g.type, g.contype, g.conaffinity = "wrist_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, 1, 1
    g.fromto, g.size = [0, 0, 0, 0.6, 0, 0], [0.06, 0, 0]
    box = spec.body("base").add_body(name="obstacle", pos=list(box_at))
    box.add_geom(name="obstacle_box", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(BOX_HALF), contype=1,
                 conaffinity=1, density=0)
    path.write_text(spec.to_xml())


def _task(folder, collision: str, box_at=BOX_AT):
    folder.mkdir(exist_ok=True)
    _write_model(folder / "ffsm_4dof_box.xml", box_at)
    (folder / "reach.toml").write_text(f'''name = "ffsm-4dof-past-a-box"
model = "ffsm_4dof_box.xml"
planner = "attitude"
[start]
joints_deg = [30.0, 60.0, -60.0, -30.0]
base_attitude_deg = 0.0
[goal]
pose = [3.0, 1.5, -45.0]
[limits]
base_attitude_deg = [-10.0, 0.3]
[timing]
redundancy = "pinv"
{collision}''')
    return rsplan.load_task(folder / "reach.toml")


def _clearance(task, traj) -> float:
    """Least mj_geomDistance of the box and the wrist over ``traj``, at 8 configurations per
    sample interval, on the MJCF compiled here: the base at the origin, unturned (the box is fixed
    to it), the joints at the trajectory's angles."""
    model = mujoco.MjModel.from_xml_path(str(task.model_path))
    data = mujoco.MjData(model)
    box, wrist = (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("obstacle_box", "wrist_geom"))
    hinges = [model.jnt_qposadr[j] for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    t = np.linspace(0.0, traj.duration_s, int(round(traj.duration_s / task.timing.interval_s)) * 8 + 1)
    theta, _, _ = traj.evaluate(t)
    out = np.inf
    for q in theta:
        data.qpos[:] = 0.0
        data.qpos[3] = 1.0
        data.qpos[hinges] = q
        mujoco.mj_kinematics(model, data)
        out = min(out, mujoco.mj_geomDistance(model, data, box, wrist, 1.0, np.zeros(6)))
    return float(out)


@pytest.fixture(scope="module")
def tasks(tmp_path_factory):
    root = tmp_path_factory.mktemp("attitude_reroute")
    return (_task(root / "checked", f"[collision]\nmargin_m = {MARGIN}\n"),
            _task(root / "unchecked", f"[collision]\nenabled = false\nmargin_m = {MARGIN}\n"))


@pytest.fixture(scope="module")
def kept_clear(tasks):
    return rsplan.plan(tasks[0])


def test_an_attitude_aware_path_into_an_obstacle_is_searched_again_and_keeps_the_margin(tasks, kept_clear):
    p = kept_clear
    assert p.realizable and p.reason == REASON_OK, p.detail
    assert list(p.collision.labels) == [PAIR]
    m = re.search(r"the attitude-aware path searched again (\d+) time\(s\) around the cells where the earlier "
                  r"one collided", p.detail)
    assert m and 1 <= int(m.group(1)) <= pl.MAX_ATTITUDE_REROUTES, p.detail
    assert p.collision_reroutes == 0  # the straight path is clear: the box lies on the attitude-aware one
    assert p.trajectory.inside(p.practical) and p.hold is None
    check = p.collision_check
    assert check.clear and check.certified and check.min_m >= MARGIN and check.pair == PAIR
    measured = _clearance(tasks[0], p.trajectory)
    assert measured >= MARGIN
    # denser than the plan's check: never above what it found, and close to it
    assert check.min_m - 2e-3 < measured <= check.min_m + 1e-9, (measured, check.min_m)
    assert p.report()["collision"]["path"]["min_clearance_m"] == check.min_m


def test_without_the_check_the_attitude_aware_path_runs_into_the_obstacle(tasks, kept_clear):
    p = rsplan.plan(tasks[1])
    assert p.realizable and p.collision_check is None and not p.collision.pairs
    assert "searched again" not in p.detail and p.trajectory.inside(p.practical)
    assert _clearance(tasks[1], p.trajectory) < MARGIN  # so the test above could fail
    assert not np.array_equal(p.waypoints, kept_clear.waypoints)


def test_an_attitude_aware_search_that_keeps_colliding_falls_back_to_the_hold_planner(tasks, monkeypatch):
    monkeypatch.setattr(pl, "MAX_ATTITUDE_REROUTES", 0)
    refused = rsplan.plan(dataclasses.replace(tasks[0], hold_fallback=False))
    assert not refused.realizable and refused.reason == REASON_COLLISION and refused.trajectory is None
    d = refused.detail
    assert "no collision-free path with the predicted base attitude inside [-10.0000, 0.3000] deg" in d, d
    assert "found only paths that collide (1 search(es), 0 of them around the cells" in d, d
    assert f"the last path found brings {PAIR} within the margin {MARGIN:g} m" in d, d
    assert "not searched again: the limit of 0 searches again reached" in d and "not a proof" in d, d
    # with the fallback: the hold planner is tried with the margin as its constraint (stubbed: with it,
    # it takes about 20 s here, and finds a path 0.27 m clear of the box)
    from rsplan.hold import stage
    from rsplan.hold.clearance import HoldClearance

    seen = []

    def hold_stage(task, kin, practical, start, clearance=None):
        seen.append(clearance)
        return pl.refused(REASON_COLLISION, "the hold planner's paths bring it within the margin too")

    monkeypatch.setattr(stage, "hold_stage", hold_stage)
    p = rsplan.plan(tasks[0])
    assert len(seen) == 1 and isinstance(seen[0], HoldClearance) and seen[0].margin_m == MARGIN
    assert p.reason == REASON_COLLISION and "found only paths that collide" in p.detail, p.detail
    assert "searches again reached), and the hold planner's paths bring it within the margin too" in p.detail


def test_a_search_that_returns_the_same_path_or_gives_up_is_not_searched_again(tasks, monkeypatch):
    real = attitude_search.attitude_route
    first = []

    def same(*args, **kw):  # the first path, whatever cells are removed
        first.append(first[0] if first else real(*args, **kw))
        return first[-1]

    monkeypatch.setattr(attitude_search, "attitude_route", same)
    p = rsplan.plan(dataclasses.replace(tasks[0], hold_fallback=False))
    assert len(first) == 2 and p.reason == REASON_COLLISION
    assert "(2 search(es), 1 of them around the cells" in p.detail and "the same path again" in p.detail, p.detail

    calls = []

    def gives_up(*args, **kw):  # the second search runs out of its budget
        calls.append(1)
        if len(calls) > 1:
            raise attitude_search.SearchBudgetExceeded(123)
        return real(*args, **kw)

    monkeypatch.setattr(attitude_search, "attitude_route", gives_up)
    p = rsplan.plan(tasks[0])
    assert p.reason == REASON_BUDGET and len(calls) == 2, p.detail
    assert p.detail.startswith("the attitude-aware search gave up after 123 states (on its search 2, around the "
                               "cells where the earlier paths collided); no verdict"), p.detail


def test_the_shortest_path_of_four_joints_is_searched_again_around_the_obstacle(tmp_path):
    """The shortest PGRS path's lazy reroute (_clear_route) for a chain whose cells are not pruned:
    the straight cut of a search again keeps out of the cells removed (else it is the same
    straight line, 40 times). The box here stands where the straight path's wrist passes."""
    task = dataclasses.replace(_task(tmp_path, f"[collision]\nmargin_m = {MARGIN}\n", (3.62, 3.0, 0.0)),
                               planner="paper")
    p = rsplan.plan(task)
    assert p.realizable and 1 <= p.collision_reroutes <= 3 and len(p.waypoints) > 2, p.detail
    assert p.collision_check.clear and p.collision_check.min_m >= MARGIN
    assert _clearance(task, p.trajectory) >= MARGIN
