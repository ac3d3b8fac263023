<!--
  The 4-DOF servicer of mjcf/ffsm_4dof.xml with joint limits. Masses, inertias and
  geometry are those of ffsm_4dof.xml (see it for the proportions); only the joints differ:
  they are limited joints, with ranges typical of a cable-wrapped space-arm joint:
    joint 1 (shoulder): [-170, 170] deg
    joint 2 (elbow):    [-150, 150] deg
    joint 3 (forearm):  [-140, 140] deg
    joint 4 (wrist):    [-120, 120] deg
  rsplan reads the ranges from the compiled MjModel and, the chain being redundant, holds the
  integrated trajectory inside them (rsplan/planar/limits.py); MuJoCo enforces them as joint-limit
  constraints while the plan runs.

  Zero gravity, free-joint base, hinge joints about z, no damping, no armature. Geoms carry no
  mass (every body has an explicit <inertial>) and are the collision geometry (contype and
  conaffinity 1), layered as in ffsm_4dof.xml: the bus spans z = [-0.8, 0.8] m, link 1's capsule
  lies at z = 0.90 m, link 2's at 1.08 m, link 3's at 1.25 m and link 4's at 1.40 m, each in its
  own plane, 0.02 m apart; every pair MuJoCo tests (the bus with links 2, 3 and 4; links 1 / 3,
  1 / 4 and 2 / 4) is ruled out by its heights, 0.18 m apart at least.
-->
<mujoco model="ffsm_4dof_limited">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 0" timestep="0.001" integrator="RK4"/>

  <default>
    <joint damping="0" armature="0" frictionloss="0"/>
    <geom contype="1" conaffinity="1" density="0"/>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="base_free"/>
      <inertial pos="0 0 0" mass="800" diaginertia="493.33333333333331 493.33333333333331 645.33333333333337"/>
      <geom name="base_box" type="box" size="1.1 1.1 0.8" rgba="0.75 0.75 0.8 1"/>
      <body name="link1" pos="1.3 0 0">
        <joint name="joint1" type="hinge" axis="0 0 1" pos="0 0 0" limited="true" range="-2.9670597283903604 2.9670597283903604"/>
        <inertial pos="1.0 0 0" mass="14" diaginertia="0.02 4.666666666666667 4.666666666666667"/>
        <geom name="link1_geom" type="capsule" fromto="0 0 0.9 2.0 0 0.9" size="0.08" rgba="0.2 0.5 0.9 1"/>
        <body name="link2" pos="2.0 0 0">
          <joint name="joint2" type="hinge" axis="0 0 1" pos="0 0 0" limited="true" range="-2.6179938779914944 2.6179938779914944"/>
          <inertial pos="1.0 0 0" mass="14" diaginertia="0.02 4.666666666666667 4.666666666666667"/>
          <geom name="link2_geom" type="capsule" fromto="0 0 1.08 2.0 0 1.08" size="0.08" rgba="0.9 0.5 0.2 1"/>
          <body name="link3" pos="2.0 0 0">
            <joint name="joint3" type="hinge" axis="0 0 1" pos="0 0 0" limited="true" range="-2.443460952792061 2.443460952792061"/>
            <inertial pos="0.6 0 0" mass="8" diaginertia="0.02 0.96 0.96"/>
            <geom name="link3_geom" type="capsule" fromto="0 0 1.25 1.2 0 1.25" size="0.07" rgba="0.3 0.8 0.4 1"/>
            <body name="link4" pos="1.2 0 0">
              <joint name="joint4" type="hinge" axis="0 0 1" pos="0 0 0" limited="true" range="-2.0943951023931953 2.0943951023931953"/>
              <inertial pos="0.3 0 0" mass="5" diaginertia="0.02 0.15 0.15"/>
              <geom name="link4_geom" type="capsule" fromto="0 0 1.4 0.6 0 1.4" size="0.06" rgba="0.8 0.3 0.7 1"/>
              <site name="end_effector" pos="0.6 0 0" size="0.1" rgba="1 0 0 1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <keyframe>
    <!-- theta = [30, 60, -60, -30] deg, Psi0 = 0, system centre of mass at the origin
         (base position computed from the masses above). -->
    <key name="start" qpos="-0.14630535293485583 -0.094411414982164085 0 1 0 0 0 0.52359877559829882 1.0471975511965976 -1.0471975511965976 -0.52359877559829882"/>
  </keyframe>
</mujoco>
