<!--
  The paper's 3-DOF planar free-floating manipulator (mjcf/ffsm_3dof.xml: masses, inertias,
  joints and layering as there) with an antenna on its bus: an upright cylinder of radius
  0.15 m at the bus's centre, from its top face (z = 0.5 m) up to z = 1.2 m, through the planes
  of links 2 (z = 0.78 m) and 3 (z = 0.96 m); link 1's plane (z = 0.60 m) too. It carries no mass
  of its own (the bus's inertial is the paper's). The paper's shortest path swings links 2 and
  3 across the bus's centre: on this model the planner removes the cells where a link would
  meet the antenna and routes around them (tasks/paper_3dof_antenna.toml).
-->
<mujoco model="ffsm_3dof_antenna">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 0" timestep="0.001" integrator="RK4"/>

  <default>
    <joint damping="0" armature="0" frictionloss="0" limited="false"/>
    <geom contype="1" conaffinity="1" density="0"/>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="base_free"/>
      <inertial pos="0 0 0" mass="600" diaginertia="900 900 900"/>
      <geom name="antenna" type="cylinder" pos="0 0 0.85" size="0.15 0.35" rgba="0.9 0.85 0.2 1"/>
      <geom name="base_box" type="box" size="1.2 1.2 0.5" rgba="0.75 0.75 0.8 1"/>
      <body name="link1" pos="1.5 0 0">
        <joint name="joint1" type="hinge" axis="0 0 1" pos="0 0 0"/>
        <inertial pos="1.0 0 0" mass="10" diaginertia="0.01 0.4166666666666667 0.4166666666666667"/>
        <geom name="link1_geom" type="capsule" fromto="0 0 0.6 2.0163934426229506 0 0.6" size="0.08" rgba="0.2 0.5 0.9 1"/>
        <body name="link2" pos="2.0163934426229506 0 0">
          <joint name="joint2" type="hinge" axis="0 0 1" pos="0 0 0"/>
          <inertial pos="1.0 0 0" mass="10" diaginertia="0.01 11.25 11.25"/>
          <geom name="link2_geom" type="capsule" fromto="0 0 0.78 1.9838709677419355 0 0.78" size="0.08" rgba="0.9 0.5 0.2 1"/>
          <body name="link3" pos="1.9838709677419355 0 0">
            <joint name="joint3" type="hinge" axis="0 0 1" pos="0 0 0"/>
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
