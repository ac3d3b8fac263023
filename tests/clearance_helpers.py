"""A small planar chain for the clearance tests (sim.physics.clearance): the paper's three links and
bus, every geom in one plane, and a solar array (a box) on the bus beside the arm's sweep.

The geoms are visual (contype 0) so that the planner sees no collision geometry and plans the
plain straight path; the tests then declare the pairs themselves (rsplan.model.collision's own
pair rules on the model as if every geom collided) and attach them to the plan, as a planner
would. Along that path link2 and link3 fold over the bus, through ``base_box``, and link3
passes about 0.16 m from ``solar_array``.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

CHAIN_MJCF = """<mujoco model="chain3">
  <!-- The paper arm (masses, inertias, link lengths) with every geom at z = 0: the links, the bus
       and the solar array share one plane, so the bus and the array are in the arm's way. -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 0" timestep="0.001" integrator="RK4"><flag contact="disable"/></option>
  <default>
    <joint damping="0" armature="0" limited="false"/>
    <geom contype="0" conaffinity="0" density="0"/>
  </default>
  <worldbody>
    <body name="base">
      <freejoint name="base_free"/>
      <inertial pos="0 0 0" mass="600" diaginertia="900 900 900"/>
      <geom name="base_box" type="box" size="1.2 1.2 0.5"/>
      <geom name="solar_array" type="box" pos="1.0 -3.0 0" size="0.2 0.2 0.3"/>
      <body name="link1" pos="1.5 0 0">
        <joint name="joint1" type="hinge" axis="0 0 1"/>
        <inertial pos="1.0 0 0" mass="10" diaginertia="0.01 0.4166666666666667 0.4166666666666667"/>
        <geom name="link1_geom" type="capsule" fromto="0 0 0 2.0163934426229506 0 0" size="0.08"/>
        <body name="link2" pos="2.0163934426229506 0 0">
          <joint name="joint2" type="hinge" axis="0 0 1"/>
          <inertial pos="1.0 0 0" mass="10" diaginertia="0.01 11.25 11.25"/>
          <geom name="link2_geom" type="capsule" fromto="0 0 0 1.9838709677419355 0 0" size="0.08"/>
          <body name="link3" pos="1.9838709677419355 0 0">
            <joint name="joint3" type="hinge" axis="0 0 1"/>
            <inertial pos="1.0 0 0" mass="10" diaginertia="0.01 3.3333333333333335 3.3333333333333335"/>
            <geom name="link3_geom" type="capsule" fromto="0 0 0 2.0 0 0" size="0.08"/>
            <site name="end_effector" pos="2.0 0 0" size="0.1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""

CHAIN_TASK = """name = "chain3"
model = "chain3.xml"
planner = "paper"

[start]
joints_deg = [30.0, 90.0, -30.0]
base_attitude_deg = 0.0

[goal]
pose = [0.0, -4.0, -90.0]

[limits]
base_attitude_deg = [-20.0, 20.0]

[grid]
size = [16.0, 16.0, 401.0704]
cells = [40, 40, 40]

[timing]
segment_duration_s = 4.0
interval_s = 0.05
"""

NEAR = [["solar_array", "link3_geom"], ["solar_array", "link2_geom"]]  # never touch along the path
THROUGH = [["base_box", "link2_geom"], ["solar_array", "link3_geom"]]  # link2 goes through the bus


def chain_plan(folder: Path):
    """The plan of the chain task written into ``folder`` (its MJCF beside it)."""
    import rsplan

    folder = Path(folder)
    (folder / "chain3.xml").write_text(CHAIN_MJCF, encoding="utf-8")
    (folder / "chain3.toml").write_text(CHAIN_TASK, encoding="utf-8")
    return rsplan.plan(rsplan.load_task(folder / "chain3.toml"))


def chain_model(plan):
    """The compiled planning model of ``plan`` (what the pairs' geom ids refer to)."""
    from rsplan.model.robot import load_robot

    return load_robot(plan.task.model_path, plan.task.robot).model


def pairs_of(model, names):
    """The GeomPairs of ``names`` ([a, b] geom or body names), by the model's own pair rules as if
    every geom collided."""
    from rsplan.model.collision import all_colliding, collision_pairs

    return collision_pairs(all_colliding(model), pairs=names)


def with_collision(plan, collision):
    """``plan`` carrying ``collision`` (a CollisionSet or None) as a planner attaches it."""
    return dataclasses.replace(plan, collision=collision)
