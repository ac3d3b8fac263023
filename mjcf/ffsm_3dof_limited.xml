<!--
  The paper's 3-DOF planar free-floating space manipulator (mjcf/ffsm_3dof.xml: Jia, Yuan &
  Chen, IEEE Access 2019, Tables 1-2) with joint limits. Masses, inertias and
  geometry are those of ffsm_3dof.xml (see it for their sources); only the joints differ:
  they are limited joints, with ranges typical of a cable-wrapped space-arm joint (no
  continuous rotation):
    joint 1 (shoulder): [-170, 170] deg
    joint 2 (elbow):    [-150, 150] deg
    joint 3 (wrist):    [-150, 150] deg
  The collision geometry and its layering are ffsm_3dof.xml's (links above the bus, each in
  its own plane).
  rsplan reads the ranges from the compiled MjModel (jnt_limited, jnt_range) and plans within
  them (rsplan/planar/limits.py); MuJoCo enforces them as joint-limit constraints while the plan runs.
  The paper's own goal needs the shoulder at about 185 deg (its path also winds the wrist
  through -375 deg): on this model the paper goal is not realizable.

  Zero gravity, free-joint base, hinge joints about z, no damping, no armature. Geoms carry no
  mass (every body has an explicit <inertial>) and are the collision geometry.
-->
<mujoco model="ffsm_3dof_limited">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 0" timestep="0.001" integrator="RK4"/>

  <default>
    <joint damping="0" armature="0" frictionloss="0"/>
    <geom contype="1" conaffinity="1" density="0"/>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="base_free"/>
      <inertial pos="0 0 0" mass="600" diaginertia="900 900 900"/>
      <geom name="base_box" type="box" size="1.2 1.2 0.5" rgba="0.75 0.75 0.8 1"/>
      <body name="link1" pos="1.5 0 0">
        <joint name="joint1" type="hinge" axis="0 0 1" pos="0 0 0" limited="true" range="-2.9670597283903604 2.9670597283903604"/>
        <inertial pos="1.0 0 0" mass="10" diaginertia="0.01 0.4166666666666667 0.4166666666666667"/>
        <geom name="link1_geom" type="capsule" fromto="0 0 0.6 2.0163934426229506 0 0.6" size="0.08" rgba="0.2 0.5 0.9 1"/>
        <body name="link2" pos="2.0163934426229506 0 0">
          <joint name="joint2" type="hinge" axis="0 0 1" pos="0 0 0" limited="true" range="-2.6179938779914944 2.6179938779914944"/>
          <inertial pos="1.0 0 0" mass="10" diaginertia="0.01 11.25 11.25"/>
          <geom name="link2_geom" type="capsule" fromto="0 0 0.78 1.9838709677419355 0 0.78" size="0.08" rgba="0.9 0.5 0.2 1"/>
          <body name="link3" pos="1.9838709677419355 0 0">
            <joint name="joint3" type="hinge" axis="0 0 1" pos="0 0 0" limited="true" range="-2.6179938779914944 2.6179938779914944"/>
            <inertial pos="1.0 0 0" mass="10" diaginertia="0.01 3.3333333333333335 3.3333333333333335"/>
            <geom name="link3_geom" type="capsule" fromto="0 0 0.96 2.0 0 0.96" size="0.08" rgba="0.3 0.8 0.4 1"/>
            <site name="end_effector" pos="2.0 0 0" size="0.1" rgba="1 0 0 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <keyframe>
    <!-- theta = [30, 90, -30] deg, Psi0 = 0, system centre of mass at the origin
         (base position computed from the masses above; checked by tests/unit/model/test_mjcf.py). -->
    <key name="paper_start" qpos="-0.11692993350135147 -0.09683335717940197 0 1 0 0 0 0.5235987755982988 1.5707963267948966 -0.5235987755982988"/>
  </keyframe>
</mujoco>
