"""sim.physics.clearance: a run with the plan's geom pairs turns contacts on for exactly those
pairs, measures each pair's distance at every physics step, and fails on a contact or a clearance
below the margin; a run without pairs is today's, bit for bit.

Expected values come from MuJoCo itself, evaluated apart from the code under test: the model
compiled from its file, ``mj_kinematics`` and ``mj_geomDistance`` at the states the run went
through (every step sampled), ``mj_collision`` on the executed model, and the plan's own
configurations (rsplan.model.collision.clearances).
"""
from __future__ import annotations

import dataclasses
import re

import mujoco
import numpy as np
import pytest

from clearance_helpers import CHAIN_MJCF, NEAR, THROUGH, chain_model, chain_plan, pairs_of, with_collision
from rsplan.core import rotation
from rsplan.model.collision import CollisionSet, GeomPair, chain_qpos, clearances
from sim.errors import SimError
from sim.physics.clearance import distance_cutoff
from sim.physics.execute import simulate
from sim.physics.measure import measure
from sim.physics.plant import build_plant
from sim.physics.verdict import judge
from sim.runs.planar import sim_block

NEW_KEYS = {"min_clearance_m", "clearance_m_by_pair", "contacts"}


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    plan = chain_plan(tmp_path_factory.mktemp("chain"))
    model = chain_model(plan)
    dt = plan.task.sim.timestep_s
    near = CollisionSet(pairs_of(model, NEAR), margin_m=0.05)
    through = CollisionSet(pairs_of(model, THROUGH), margin_m=0.05)
    return {"plan": plan, "model": model, "dt": dt, "near": near, "through": through,
            "none": simulate(with_collision(plan, None)),
            # every physics step a sample: the states the run went through, all of them
            "near_run": simulate(with_collision(plan, near), sample_interval_s=dt),
            "through_run": simulate(with_collision(plan, through), sample_interval_s=dt)}


def _file_model(plan):
    """The MJCF compiled by MuJoCo from its file, nothing of the sim's in it."""
    return mujoco.MjModel.from_xml_path(str(plan.task.model_path))


def _distances_at_states(model, result, labels) -> np.ndarray:
    """(k, npairs) mj_geomDistance of each pair at each sampled state of ``result`` (the free
    base's pose from the base frame sensors, the joints' angles), on ``model``."""
    d = mujoco.MjData(model)
    ids = [tuple(model.geom(n.strip()).id for n in label.split(" / ")) for label in labels]
    out = np.empty((len(result.t), len(ids)))
    for k in range(len(result.t)):
        d.qpos[:3], d.qpos[3:7], d.qpos[7:] = result.body_pos[k, 0], result.body_quat[k, 0], result.theta[k]
        mujoco.mj_kinematics(model, d)
        out[k] = [mujoco.mj_geomDistance(model, d, g1, g2, 50.0, None) for g1, g2 in ids]
    return out


def _planned_distances(plan, model, pairs, n=4001) -> tuple[np.ndarray, np.ndarray]:
    """(t, (n, npairs)) the pairs' distances along the plan: its joint angles and predicted base
    attitude, the system's centre of mass at the origin."""
    t = np.linspace(0.0, plan.trajectory.duration_s, n)
    theta, _, psi0 = plan.trajectory.evaluate(t)
    q = chain_qpos(model, plan.kin.chain.body_names, theta, rotation.from_yaw(psi0))
    return t, clearances(model, pairs, q, 50.0)


def test_the_plant_collides_the_declared_pairs_and_nothing_else(chain, tmp_path):
    """On a model whose every geom collides (contacts on, contype 1, an explicit <pair> of its
    own), the plant tests the declared pairs only."""
    plan = chain["plan"]
    text = CHAIN_MJCF.replace('<flag contact="disable"/>', "").replace('contype="0" conaffinity="0"',
                                                                       'contype="1" conaffinity="1" margin="0.01"')
    path = tmp_path / "colliding.xml"
    path.write_text(text.replace("</worldbody>", '</worldbody><contact><pair geom1="link1_geom" geom2="link3_geom"/>'
                                                 "</contact>"), encoding="utf-8")
    own = mujoco.MjModel.from_xml_path(str(path))
    assert own.npair == 1 and own.geom_contype.all() and not own.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    cs = CollisionSet(pairs_of(own, THROUGH), 0.05)
    plant = build_plant(path, plan.kin.chain, integrator="RK4", timestep_s=1e-3, collision=cs)
    m = plant.model
    assert not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert not m.geom_contype.any() and not m.geom_conaffinity.any()
    np.testing.assert_array_equal(m.geom_margin, own.geom_margin)  # the geoms' own margins are kept
    assert m.npair == 2 and not m.pair_margin.any() and not m.pair_gap.any()
    declared = {frozenset((m.geom(n).id for n in label.split(" / "))) for label in cs.labels}
    assert {frozenset((int(a), int(b))) for a, b in zip(m.pair_geom1, m.pair_geom2)} == declared
    gd = [i for i in range(m.nsensor) if m.sensor_type[i] == mujoco.mjtSensor.mjSENS_GEOMDIST]
    assert len(gd) == 2 and np.all(m.sensor_cutoff[gd] == distance_cutoff(m)) and distance_cutoff(m) > 16.0
    # A configuration where link2 is inside the bus and link3 crosses link1 and the bus: MuJoCo
    # reports contacts of the declared pair only.
    d = mujoco.MjData(m)
    d.qpos[7:] = np.radians([90.0, 150.0, 150.0])
    mujoco.mj_forward(m, d)
    raw = own
    rd = mujoco.MjData(raw)
    rd.qpos[:] = d.qpos
    mujoco.mj_kinematics(raw, rd)
    inside = [mujoco.mj_geomDistance(raw, rd, raw.geom(a).id, raw.geom(b).id, 10.0, None)
              for a, b in (("base_box", "link2_geom"), ("base_box", "link3_geom"), ("link1_geom", "link3_geom"))]
    assert max(inside) < 0  # three pairs overlap, one of them declared
    found = {frozenset((int(c.geom1), int(c.geom2))) for c in d.contact[:d.ncon]} if d.ncon else set()
    assert d.ncon >= 1 and found == {frozenset((m.geom("base_box").id, m.geom("link2_geom").id))}
    od = mujoco.MjData(own)  # the file by itself collides more than that
    od.qpos[:] = d.qpos
    mujoco.mj_forward(own, od)
    assert len({frozenset((int(c.geom1), int(c.geom2))) for c in od.contact[:od.ncon]}) >= 3


def test_a_plan_geom_the_executed_model_lacks_is_refused_with_its_pair(chain):
    plan = chain["plan"]
    bad = GeomPair(0, 9, "base_box", "antenna", "base", "base")
    with pytest.raises(SimError, match=r"collision pair base_box / antenna: the executed model has no geom 'antenna'"):
        build_plant(plan.task.model_path, plan.kin.chain, integrator="RK4", timestep_s=1e-3,
                    collision=CollisionSet((bad,), 0.01))


def test_the_per_step_minimum_is_mujocos_distance_at_the_same_states(chain):
    plan, r = chain["plan"], chain["near_run"]
    cl = r.clearance
    assert r.record_every == 1 and len(r.t) == r.steps + 1  # every state of the run, the final one too
    expected = _distances_at_states(_file_model(plan), r, cl.labels)
    np.testing.assert_allclose(cl.sample_m, expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(cl.min_m, expected.min(axis=0), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(cl.t_min_s, r.t[np.argmin(expected, axis=0)])
    k = int(np.argmin(expected.min(axis=0)))
    assert cl.closest == k and cl.labels[k] == "solar_array / link3_geom"
    # The closest points: on the two geoms' surfaces, as far apart as the clearance.
    a, b = cl.fromto[:3], cl.fromto[3:]
    assert abs(np.linalg.norm(b - a) - cl.min_clearance_m) < 1e-9
    # The known distance: the plan's own configurations give it, to the run's tracking error.
    t, planned = _planned_distances(plan, chain["model"], chain["near"].pairs)
    assert 0.1 < planned.min() < 0.25
    assert abs(cl.min_clearance_m - planned.min()) < 1e-5
    assert abs(cl.closest_t_s - t[np.argmin(planned.min(axis=1))]) < 0.01
    rep = measure(r).report()
    assert rep["min_clearance_m"] == {"value": cl.min_clearance_m, "pair": "solar_array / link3_geom",
                                      "t_s": cl.closest_t_s}
    assert set(rep["clearance_m_by_pair"]) == set(cl.labels)
    assert rep["contacts"]["steps"] == 0 and rep["contacts"]["first_t_s"] is None


def test_a_clearance_below_the_margin_fails_with_the_pair_value_limit_and_time(chain):
    plan, r = chain["plan"], chain["near_run"]
    v = judge(with_collision(plan, chain["near"]), measure(r))
    names = {c.figure: c for c in v.checks}
    assert names["contacts"].ok and names["clearance min"].ok
    assert not [f for f in v.failures if "clearance" in f or "contact" in f]
    cl = dataclasses.replace(r.clearance, margin_m=0.3)
    line = (f"clearance {cl.min_clearance_m:.4g} m of solar_array / link3_geom at t = {cl.closest_t_s:.3f} s "
            "below the margin 0.3 m")
    assert cl.failures() == [line]
    assert re.fullmatch(r"clearance 0\.\d+ m of solar_array / link3_geom at t = \d+\.\d{3} s below the margin 0\.3 m",
                        line)


def test_a_run_through_the_bus_fails_with_the_pair_named_and_a_contact_recorded(chain):
    plan, r, cs = chain["plan"], chain["through_run"], chain["through"]
    cl = r.clearance
    rep = measure(r).report()
    c = rep["contacts"]
    assert c["steps"] > 100 and c["pair"] == "base_box / link2_geom" and c["force_n_max"] > 100.0
    assert c["steps_by_pair"] == {"base_box / link2_geom": c["steps"]}
    # The first contact is where MuJoCo's distance at the run's own states first reaches zero,
    # and near where the plan's path enters the bus.
    expected = _distances_at_states(_file_model(plan), r, cl.labels)
    first = r.t[np.argmax(expected[:, 0] <= 0)]
    assert abs(c["first_t_s"] - first) <= r.timestep_s + 1e-12
    t, planned = _planned_distances(plan, chain["model"], cs.pairs)
    assert abs(c["first_t_s"] - t[np.argmax(planned[:, 0] <= 0)]) < 0.02
    # The contact is a force in the physics: the bus stops link2, which the plan moves on.
    assert np.abs(r.theta - r.theta_ref).max() > 0.1 > 1e-6 > np.abs(chain["none"].theta - chain["none"].theta_ref).max()
    assert cl.min_clearance_m > planned.min(axis=0)[0] + 0.1  # the link never gets as deep as planned
    v = judge(with_collision(plan, cs), measure(r))
    assert v.status == "fail"
    contact = [f for f in v.failures if f.startswith("contact of ")]
    assert len(contact) == 1 and re.match(r"contact of base_box / link2_geom at t = \d+\.\d{3} s: \d+ physics steps",
                                          contact[0])
    assert f"at t = {c['first_t_s']:.3f} s" in contact[0]
    below = [f for f in v.failures if f.startswith("clearance ")]
    assert below == [f"clearance {cl.min_clearance_m:.4g} m of base_box / link2_geom at t = {cl.closest_t_s:.3f} s "
                     "below the margin 0.05 m"]
    block = sim_block(r)["collision"]
    assert block["pairs"] == ["base_box / link2_geom", "solar_array / link3_geom"] and block["margin_m"] == 0.05


def _fields(result) -> dict:
    return {f.name: getattr(result, f.name) for f in dataclasses.fields(result) if f.name not in ("wall_s", "timings_s")}


def _same(a, b):
    assert set(a) == set(b)
    for k in a:
        if isinstance(a[k], np.ndarray):
            assert np.array_equal(a[k], b[k]), k
        else:
            assert repr(a[k]) == repr(b[k]), k


def _plain_block(result) -> dict:
    return {k: v for k, v in sim_block(result).items() if k not in ("wall_s", "real_time_factor", "timings_s")}


def test_without_pairs_the_plant_and_the_run_are_todays_bit_for_bit(chain):
    plan = chain["plan"]
    kw = dict(integrator="RK4", timestep_s=1e-3)

    def saved(collision=..., **extra):
        args = {} if collision is ... else {"collision": collision}
        model = build_plant(plan.task.model_path, plan.kin.chain, **kw, **args).model
        buf = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
        mujoco.mj_saveModel(model, None, buf)
        return buf.tobytes()

    old = saved()  # built as before plans carried a collision set
    off = CollisionSet(chain["near"].pairs, 0.05, enabled=False)
    assert saved(None) == old and saved(CollisionSet(())) == old and saved(off) == old
    base = chain["none"]
    assert base.clearance is None
    ref = measure(base).report()
    assert not NEW_KEYS & set(ref) and "collision" not in sim_block(base)
    for cs in (CollisionSet(()), off):
        r = simulate(with_collision(plan, cs))
        _same(_fields(r), _fields(base))
        assert measure(r).report() == ref and _plain_block(r) == _plain_block(base)
        v, v0 = judge(with_collision(plan, cs), measure(r)), judge(with_collision(plan, None), measure(base))
        assert v.checks == v0.checks
    # Pairs that never touch leave the motion as it was, bit for bit: arming contacts adds none.
    near = simulate(with_collision(plan, chain["near"]))
    for key in ("theta", "theta_dot", "base_attitude", "body_pos", "body_quat", "torque", "angular_momentum"):
        assert np.array_equal(getattr(near, key), getattr(base, key)), key


@pytest.fixture(scope="module")
def spatial():
    import rsplan
    from rsplan.model.robot import load_robot

    from sim_helpers import ROOT

    task = rsplan.load_task(ROOT / "tasks" / "spatial" / "spatial_6dof_reach.toml")
    return task, rsplan.plan(task), load_robot(task.model_path, task.robot).model


def test_a_spatial_run_measures_its_pairs_every_step_under_the_plans_names(spatial):
    from sim.physics.spatial import build_spatial_plant, execute, judge as spatial_judge, measured_of

    task, plan, model = spatial
    pairs = pairs_of(model, [["base_box", "hand/geom0"], ["base_box", "forearm/geom0"]])
    assert [p.label for p in pairs] == ["base_box / forearm/geom0", "base_box / hand/geom0"]  # unnamed geoms
    cs = CollisionSet(pairs, 0.02)
    sim = task.sim
    kw = dict(integrator=sim.integrator, timestep_s=sim.timestep_s, kp=sim.kp, kd=sim.kd, robot=task.robot)
    r0, r = execute(task.model_path, plan.trajectory, **kw), execute(task.model_path, plan.trajectory, collision=cs, **kw)
    assert r0.clearance is None and not NEW_KEYS & set(measured_of(r0, task))
    cl = r.clearance
    plant = build_spatial_plant(task.model_path, plan.chain, robot=task.robot, collision=cs)
    named = [tuple(plant.model.geom(int(g)).name for g in row) for row in plant.clearance.geoms]
    assert named[0][0] == "base_box" and all(n.startswith("rsplan_geom") for n in (named[0][1], named[1][1]))
    # At the samples: MuJoCo's distance with the geoms placed from the bodies' measured poses.
    d = mujoco.MjData(model)
    ids = [(p.geom1, p.geom2) for p in pairs]
    bodies = [model.body(b).id for b in plan.chain.body_names]
    for k in range(0, len(r.sample_t), 37):
        for i, b in enumerate(bodies):
            for g in np.flatnonzero(model.geom_bodyid == b):
                R = np.zeros(9)
                mujoco.mju_quat2Mat(R, rotation.mul(r.body_quat[k, i], model.geom_quat[g]))
                d.geom_xmat[g] = R
                d.geom_xpos[g] = r.body_pos[k, i] + rotation.rotate(r.body_quat[k, i], model.geom_pos[g])
        want = [mujoco.mj_geomDistance(model, d, g1, g2, 50.0, None) for g1, g2 in ids]
        np.testing.assert_allclose(cl.sample_m[k], want, rtol=0, atol=1e-9)
    assert np.all(cl.min_m <= cl.sample_m.min(axis=0)) and cl.min_clearance_m > 0.02
    me = measured_of(r, task)
    assert me["min_clearance_m"]["pair"] in cl.labels and me["contacts"]["steps"] == 0
    assert not [f for f in spatial_judge(plan, me, cl) if "clearance" in f or "contact" in f]
    tight = dataclasses.replace(cl, margin_m=1.0)
    assert spatial_judge(plan, me, tight)[-1].startswith(f"clearance {cl.min_clearance_m:.4g} m of {me['min_clearance_m']['pair']}")
