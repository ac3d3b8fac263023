<!--
  The paper's 3-DOF planar free-floating manipulator (mjcf/ffsm_3dof.xml: masses, inertias and
  joints as there) with links 1 and 3 in one plane: link 1's capsule lifted from z = 0.60 m to
  link 3's z = 0.96 m (link 2 stays at 0.78 m, the bus at [-0.5, 0.5] m). Link 3 can then meet
  link 1 (a self-collision: MuJoCo's parent-child filter leaves only adjacent links alone), as
  the paper's shortest path makes it do from t = 12.1 s to 26.9 s; the bus and link 2 stay out of
  every other link's plane.
-->
<mujoco model="ffsm_3dof_coplanar">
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
      <geom name="base_box" type="box" size="1.2 1.2 0.5" rgba="0.75 0.75 0.8 1"/>
      <body name="link1" pos="1.5 0 0">
        <joint name="joint1" type="hinge" axis="0 0 1" pos="0 0 0"/>
        <inertial pos="1.0 0 0" mass="10" diaginertia="0.01 0.4166666666666667 0.4166666666666667"/>
        <geom name="link1_geom" type="capsule" fromto="0 0 0.96 2.0163934426229506 0 0.96" size="0.08" rgba="0.2 0.5 0.9 1"/>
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
