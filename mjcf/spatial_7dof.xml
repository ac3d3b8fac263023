<!--
  7-DOF spatial free-floating space manipulator on a light servicer. The joint layout is the
  European Robotic Arm's (ERA, ESA, on the ISS since 2021: a symmetric 7-joint arm, shoulder
  roll-yaw-pitch, elbow pitch, wrist pitch-yaw-roll, 11.3 m and 630 kg; ESA, "European Robotic
  Arm" fact sheet); the size and masses are a servicer's, not ERA's: a 2.9 m, 37 kg arm on a
  250 kg bus, so that the base turns visibly (the ISS under ERA hardly does). One joint more than
  the 6-D task space: a redundant arm with a one-dimensional null space. The masses and inertias
  are chosen, not taken from a flight article. This file is the single source of truth for
  masses, inertias and geometry: rsplan.spatial reads them from the compiled MjModel.

  Base ("base"): 250 kg, a 1.2 m x 1.0 m x 0.9 m bus: Ixx = 250 (1.0^2 + 0.9^2) / 12 = 37.71,
    Iyy = 250 (1.2^2 + 0.9^2) / 12 = 46.88, Izz = 250 (1.2^2 + 1.0^2) / 12 = 50.83 kg m^2, with the
    principal axes turned 10 deg about z (tanks and panels) and the centroid at (0.02, 0.01, -0.03).
    The arm is mounted on the +y face, at (0.3, 0.5, 0.2) m.
  Links (rods, Iyy = Izz ~ m L^2 / 12 about the centroid, centroids 5-20 mm off the link axes):
    link1 shoulder roll  0.15 m   4 kg  about the mount normal (its frame: -90 deg about x, so
                                        local z is the base's +y)
    link2 shoulder yaw   0.15 m   4 kg  about local x
    link3 upper arm      1.10 m  10 kg  pitch about local y (frame -90 deg about y: x along it)
    link4 forearm        1.00 m   8 kg  elbow pitch, parallel to joint 3
    link5 wrist pitch    0.15 m   3 kg  frame 90 deg about z: the hinge is about local x (the
                                        forearm's y) and the link runs along local -y
    link6 wrist yaw      0.15 m   3 kg  about local z
    link7 wrist roll     0.20 m   5 kg  about local -y (along the link); end_effector at the tip,
                                        turned 90 deg about x so the tool z points along the roll
  Arm 37 kg, system M = 287 kg (arm 12.9 %). The wrist is not spherical (ERA's is not either):
  0.15 m between the wrist hinges.
  Joints: hinges without damping, ranges +-175 deg, motors with ctrlrange +-1 and gear
  30 / 30 / 20 / 20 / 10 / 10 / 5 (torque limits in N m, chosen).
  Zero gravity, free-joint base. Geoms carry no mass (every body has an explicit <inertial>) and
  are the collision geometry (contype and conaffinity 1): the bus box and every link's cylinder
  or capsule. MuJoCo's parent-child filter leaves each body and its parent alone; no two other
  bodies overlap by construction (the wrist's 0.15 m offsets keep its housings apart when the
  wrist is straight), so nothing is <exclude>d. What MuJoCo tests (21 pairs): the bus against
  every link but the shoulder roll (mounted on it); every link against every link but its
  neighbours. Folded far enough, the arm meets itself or the bus (the shoulder yaw's housing
  meets the bus's face with joint 2 past about 147 deg; the wrist's links meet the forearm's end
  when the wrist bends back); at the "start" keyframe the least clearance is 0.085 m (the wrist
  straight: forearm / wrist yaw and wrist pitch / wrist roll).
-->
<mujoco model="spatial_7dof">
  <compiler angle="degree" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 0" timestep="0.001" integrator="RK4"/>

  <default>
    <joint type="hinge" damping="0" armature="0" frictionloss="0" range="-175 175"/>
    <geom contype="1" conaffinity="1" density="0"/>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="base_free"/>
      <inertial pos="0.02 0.01 -0.03" euler="0 0 10" mass="250" diaginertia="37.71 46.88 50.83"/>
      <geom name="base_box" type="box" size="0.6 0.5 0.45" rgba="0.75 0.75 0.8 1"/>
      <body name="shoulder_roll" pos="0.3 0.5 0.2" euler="-90 0 0">
        <joint name="joint1" axis="0 0 1"/>
        <inertial pos="0 0.01 0.075" mass="4" diaginertia="0.012 0.012 0.008"/>
        <geom type="cylinder" fromto="0 0 0 0 0 0.15" size="0.05" rgba="0.2 0.5 0.9 1"/>
        <body name="shoulder_yaw" pos="0 0 0.15">
          <joint name="joint2" axis="1 0 0"/>
          <inertial pos="0.005 0 0.07" mass="4" diaginertia="0.012 0.012 0.008"/>
          <geom type="cylinder" fromto="0 0 0 0 0 0.15" size="0.045" rgba="0.9 0.5 0.2 1"/>
          <body name="upper_arm" pos="0 0 0.15" euler="0 -90 0">
            <joint name="joint3" axis="0 1 0"/>
            <inertial pos="0.55 0 0.02" mass="10" diaginertia="0.02 1.01 1.01"/>
            <geom type="capsule" fromto="0 0 0 1.1 0 0" size="0.04" rgba="0.3 0.8 0.4 1"/>
            <body name="forearm" pos="1.1 0 0">
              <joint name="joint4" axis="0 1 0"/>
              <inertial pos="0.5 -0.015 0" mass="8" diaginertia="0.015 0.67 0.67"/>
              <geom type="capsule" fromto="0 0 0 1.0 0 0" size="0.035" rgba="0.8 0.8 0.2 1"/>
              <body name="wrist_pitch" pos="1.0 0 0" euler="0 0 90">
                <joint name="joint5" axis="1 0 0"/>
                <inertial pos="0 -0.07 0.005" mass="3" diaginertia="0.006 0.003 0.006"/>
                <geom type="capsule" fromto="0 0 0 0 -0.15 0" size="0.03" rgba="0.8 0.3 0.7 1"/>
                <body name="wrist_yaw" pos="0 -0.15 0">
                  <joint name="joint6" axis="0 0 1"/>
                  <inertial pos="0.005 -0.07 0" mass="3" diaginertia="0.006 0.003 0.006"/>
                  <geom type="capsule" fromto="0 0 0 0 -0.15 0" size="0.03" rgba="0.3 0.7 0.9 1"/>
                  <body name="wrist_roll" pos="0 -0.15 0">
                    <joint name="joint7" axis="0 -1 0"/>
                    <inertial pos="0 -0.09 0.01" mass="5" diaginertia="0.018 0.006 0.018"/>
                    <geom type="capsule" fromto="0 0 0 0 -0.2 0" size="0.035" rgba="0.9 0.9 0.3 1"/>
                    <site name="end_effector" pos="0 -0.2 0" euler="90 0 0" size="0.03" rgba="1 0 0 1"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="m1" joint="joint1" gear="30" ctrlrange="-1 1"/>
    <motor name="m2" joint="joint2" gear="30" ctrlrange="-1 1"/>
    <motor name="m3" joint="joint3" gear="20" ctrlrange="-1 1"/>
    <motor name="m4" joint="joint4" gear="20" ctrlrange="-1 1"/>
    <motor name="m5" joint="joint5" gear="10" ctrlrange="-1 1"/>
    <motor name="m6" joint="joint6" gear="10" ctrlrange="-1 1"/>
    <motor name="m7" joint="joint7" gear="5" ctrlrange="-1 1"/>
  </actuator>

  <keyframe>
    <!-- theta = [10, 20, 30, -60, 20, 30, 10] deg, base attitude identity, system centre of mass at the origin
         (base position computed from the masses above). -->
    <key name="start" qpos="-0.08191938850061763 -0.23348215035442885 -0.045221758237029286 1.0 0.0 0.0 0.0 0.17453292519943295 0.3490658503988659 0.5235987755982988 -1.0471975511965976 0.3490658503988659 0.5235987755982988 0.17453292519943295"/>
  </keyframe>
</mujoco>
