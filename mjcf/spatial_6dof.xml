<!--
  6-DOF spatial free-floating space manipulator on a heavy base, in the proportions of ETS-VII
  (NASDA's Engineering Test Satellite VII, 1997: a chaser satellite of about 2.5 t carrying a
  2 m, six-joint arm; M. Oda, "Summary of NASDA's ETS-VII robot satellite mission", J. Robotics
  and Mechatronics 12(4):417-424, 2000; K. Yoshida, "Engineering Test Satellite VII flight
  experiments for space robot dynamics and control", IJRR 22(5):321-335, 2003).
  Only the proportions are ETS-VII's (base mass, arm length, six joints, an arm of about 5 % of
  the system mass); the joint layout, the link masses and inertias below are chosen, not the
  flight hardware's. This file is the single source of truth for masses, inertias and geometry:
  rsplan.spatial reads them from the compiled MjModel.

  Base: m0 = 2400 kg, a 2.0 m x 2.0 m x 2.2 m bus treated as a uniform box:
    Ixx = Iyy = m0 (2.0^2 + 2.2^2) / 12 = 1768 kg m^2, Izz = m0 (2.0^2 + 2.0^2) / 12 = 1600 kg m^2;
    the centroid sits off the bus's geometric centre, at (0.03, -0.02, -0.05) m (propellant and
    equipment are not symmetric). The shoulder is on the top face (+z), at (0.7, 0.3, 1.1) m.
  Arm (a PUMA-like 6R layout: shoulder roll, shoulder pitch, elbow pitch, and a spherical wrist
  pitch-yaw-roll whose three axes meet in the wrist centre W):
    link1 shoulder   0.20 m  25 kg  roll about the base z axis (the mount normal)
    link2 upper arm  0.90 m  35 kg  pitch; its frame is turned -90 deg about y (x along the link)
    link3 forearm    0.80 m  28 kg  pitch (parallel to joint 2)
    link4 wrist 1    0       12 kg  pitch; its frame is turned 90 deg about x, so the hinge is
                                    about local +z, which is the forearm's -y (a reversed sign)
    link5 wrist 2    0       10 kg  yaw, about local y, at W
    link6 hand       0.35 m  30 kg  roll about the hand's own x axis; end_effector at its tip,
                                    turned so the tool z axis points along the roll axis
  Arm 140 kg, system M = 2540 kg (arm 5.5 %). Reach from the shoulder pitch: 0.9 + 0.8 + 0.35 =
  2.05 m. Links are slender rods, Iyy = Izz ~ m L^2 / 12 about the centroid; the centroids sit
  1-2 cm off the link axes (harness, motors on one side), so the off-axis terms are exercised.
  Joints: hinges without damping, ranges +-170 deg (joint stops), each driven by a motor with
  ctrlrange +-1 and gear 60 / 60 / 40 / 20 / 20 / 10 (torque limits in N m, chosen).
  Zero gravity, free-joint base. Geoms carry no mass (every body has an explicit <inertial>) and
  are the collision geometry (contype and conaffinity 1): the bus box, the shoulder, the upper
  arm, the forearm and the wrist. MuJoCo's parent-child filter leaves each body and its parent
  alone. The wrist's three bodies and the forearm's end overlap by construction (the joints'
  housings nest in the wrist centre W: forearm / wrist 2, wrist 1 / hand and forearm / hand touch
  at every configuration), so those pairs are <exclude>d. What MuJoCo tests (12 pairs): the upper
  arm, the forearm and the wrist's three bodies against the bus; the shoulder against the
  forearm and the wrist; the upper arm against the wrist. At the "start" keyframe the least
  clearance is the upper arm's over the bus's top face, 0.13 m.
-->
<mujoco model="spatial_6dof">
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
