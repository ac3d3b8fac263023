<!--
  The 6-DOF arm on its 2.5 t satellite of mjcf/spatial_6dof.xml, under its own name: masses,
  inertias, joints and collision geometry as there, the same file but for the model's name
  (tests/unit/model/test_mjcf_collision_geometry.py checks it). Its geoms are the collision
  geometry (contype and conaffinity 1): the bus box, the shoulder, the upper arm, the forearm
  and the wrist. The wrist's three bodies and the
  forearm's end overlap by construction (the joints' housings nest: forearm / wrist 2, wrist 1
  / hand and forearm / hand touch at every configuration), so those pairs are excluded here, as
  MuJoCo's own <exclude> says; MuJoCo's parent-child filter leaves each body and its parent
  alone. What can collide: the upper arm, the forearm and the wrist against the bus, the
  forearm and the wrist against the shoulder, and the wrist against the upper arm.
-->
<mujoco model="spatial_6dof_bus">
  <compiler angle="degree" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 0" timestep="0.001" integrator="RK4"/>

  <default>
    <joint type="hinge" damping="0" armature="0" frictionloss="0" range="-170 170"/>
    <geom contype="1" conaffinity="1" density="0"/>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="base_free"/>
      <inertial pos="0.03 -0.02 -0.05" mass="2400" diaginertia="1768 1768 1600"/>
      <geom name="base_box" type="box" size="1.0 1.0 1.1" rgba="0.75 0.75 0.8 1"/>
      <body name="shoulder" pos="0.7 0.3 1.1">
        <joint name="joint1" axis="0 0 1"/>
        <inertial pos="0 0.01 0.1" mass="25" diaginertia="0.3 0.3 0.2"/>
        <geom type="cylinder" fromto="0 0 0 0 0 0.2" size="0.1" rgba="0.2 0.5 0.9 1"/>
        <body name="upper_arm" pos="0 0 0.2" euler="0 -90 0">
          <joint name="joint2" axis="0 1 0"/>
          <inertial pos="0.45 0.02 0" mass="35" diaginertia="0.15 2.4 2.4"/>
          <geom type="capsule" fromto="0 0 0 0.9 0 0" size="0.07" rgba="0.9 0.5 0.2 1"/>
          <body name="forearm" pos="0.9 0 0">
            <joint name="joint3" axis="0 1 0"/>
            <inertial pos="0.38 0 -0.015" mass="28" diaginertia="0.1 1.5 1.5"/>
            <geom type="capsule" fromto="0 0 0 0.8 0 0" size="0.06" rgba="0.3 0.8 0.4 1"/>
            <body name="wrist1" pos="0.8 0 0" euler="90 0 0">
              <joint name="joint4" axis="0 0 1"/>
              <inertial pos="0.03 0 0.01" mass="12" diaginertia="0.05 0.06 0.04"/>
              <geom type="sphere" size="0.08" rgba="0.8 0.8 0.2 1"/>
              <body name="wrist2" pos="0 0 0">
                <joint name="joint5" axis="0 1 0"/>
                <inertial pos="0.05 0.01 0" mass="10" diaginertia="0.04 0.05 0.05"/>
                <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.05" rgba="0.8 0.3 0.7 1"/>
                <body name="hand" pos="0 0 0">
                  <joint name="joint6" axis="1 0 0"/>
                  <inertial pos="0.2 0.01 0.01" mass="30" diaginertia="0.2 0.4 0.4"/>
                  <geom type="capsule" fromto="0.1 0 0 0.35 0 0" size="0.06" rgba="0.3 0.7 0.9 1"/>
                  <site name="end_effector" pos="0.35 0 0" euler="0 90 0" size="0.05" rgba="1 0 0 1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="forearm" body2="wrist2"/>
    <exclude body1="wrist1" body2="hand"/>
    <exclude body1="forearm" body2="hand"/>
  </contact>

  <actuator>
    <motor name="m1" joint="joint1" gear="60" ctrlrange="-1 1"/>
    <motor name="m2" joint="joint2" gear="60" ctrlrange="-1 1"/>
    <motor name="m3" joint="joint3" gear="40" ctrlrange="-1 1"/>
    <motor name="m4" joint="joint4" gear="20" ctrlrange="-1 1"/>
    <motor name="m5" joint="joint5" gear="20" ctrlrange="-1 1"/>
    <motor name="m6" joint="joint6" gear="10" ctrlrange="-1 1"/>
  </actuator>

  <keyframe>
    <!-- theta = [20, 40, -70, 30, 25, 15] deg, base attitude identity, system centre of mass at the origin
         (base position computed from the masses above). -->
    <key name="start" qpos="-0.07572064239935386 -0.002196782042073509 -0.06893873738049797 1.0 0.0 0.0 0.0 0.3490658503988659 0.6981317007977318 -1.2217304763960306 0.5235987755982988 0.4363323129985824 0.2617993877991494"/>
  </keyframe>
</mujoco>
