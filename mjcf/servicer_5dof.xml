<!--
  A microsatellite servicer with a planar five-joint arm: a light base, and names as a user's
  own model has them (the base body is "hub", the end-effector a site "gripper", the joints
  "j_shoulder" .. "j_tool"; rsplan finds them through the task's [robot] table).
  Not from a publication; proportions of a 40 kg-class servicer with a 2 m arm.
  This file is the single source of truth for masses, inertias, ranges and torque limits.

  Base ("hub"): 30 kg, a 0.6 m x 0.6 m x 0.5 m box: Izz = 30 (0.6^2 + 0.6^2) / 12 = 1.8 kg m^2,
    Ixx = Iyy = 30 (0.6^2 + 0.5^2) / 12 = 1.525 kg m^2. The shoulder is 0.35 m from its centre.
  Links (uniform rods, centroid at mid-length, Izz = m L^2 / 12):
    1: 0.5 m, 2.0 kg, 0.041667   2: 0.5 m, 2.0 kg, 0.041667   3: 0.4 m, 1.5 kg, 0.02
    4: 0.35 m, 1.2 kg, 0.01225   5: 0.3 m, 1.0 kg, 0.0075 (the tool; "gripper" at its tip)
  Arm 7.7 kg: the hub weighs 3.9 times the arm.
  Joints: hinges about z, ranges +-170 deg (joint stops); each driven by a motor with
  ctrlrange +-1 and gear 6 / 5 / 3 / 2 / 1 (torque limits 6 / 5 / 3 / 2 / 1 N m, which
  rsplan's timing law "limits" reads from ctrlrange x gear). No joint speed limit in MJCF: the
  task gives [timing] joint_speed_deg_s.
  Zero gravity, free-joint hub, no damping. Geoms carry no mass (every body has an explicit
  <inertial>) and are the collision geometry (contype and conaffinity 1; MuJoCo's parent-child
  filter leaves each link and its parent alone).

  Layering, as a planar testbed stacks its links: the hub spans z = [-0.25, 0.25] m; the links'
  capsules lie in planes above it, each in its own, 0.02 m apart:
    upper_arm at z = 0.30 m (radius 0.03: [0.27, 0.33])   fore_arm at z = 0.38 m (0.03: [0.35, 0.41])
    wrist_a at z = 0.455 m (radius 0.025: [0.43, 0.48])   wrist_b at z = 0.52 m (0.02: [0.50, 0.54])
    tool at z = 0.58 m (radius 0.02: [0.56, 0.60])
  No two of them, and no link and the hub, share a plane: no planar motion can bring them
  together, so every pair MuJoCo tests (the hub with the four outer links, and each link with
  every link but its neighbours: 10 pairs) is ruled out by its heights, 0.08 m apart at least
  (wrist_a / tool), and the links pass over each other and over the hub. The masses stay in the
  joint plane z = 0.
-->
<mujoco model="servicer_5dof">
  <compiler angle="degree" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 0" timestep="0.001" integrator="RK4"/>

  <default>
    <joint damping="0" armature="0" frictionloss="0" range="-170 170"/>
    <geom contype="1" conaffinity="1" density="0"/>
  </default>

  <worldbody>
    <body name="hub" pos="0 0 0">
      <freejoint name="hub_free"/>
      <inertial pos="0 0 0" mass="30" diaginertia="1.525 1.525 1.8"/>
      <geom name="hub_box" type="box" size="0.3 0.3 0.25" rgba="0.75 0.75 0.8 1"/>
      <body name="upper_arm" pos="0.35 0 0">
        <joint name="j_shoulder" type="hinge" axis="0 0 1"/>
        <inertial pos="0.25 0 0" mass="2.0" diaginertia="0.001 0.041667 0.041667"/>
        <geom type="capsule" fromto="0 0 0.3 0.5 0 0.3" size="0.03" rgba="0.2 0.5 0.9 1"/>
        <body name="fore_arm" pos="0.5 0 0">
          <joint name="j_elbow" type="hinge" axis="0 0 1"/>
          <inertial pos="0.25 0 0" mass="2.0" diaginertia="0.001 0.041667 0.041667"/>
          <geom type="capsule" fromto="0 0 0.38 0.5 0 0.38" size="0.03" rgba="0.9 0.5 0.2 1"/>
          <body name="wrist_a" pos="0.5 0 0">
            <joint name="j_wrist1" type="hinge" axis="0 0 1"/>
            <inertial pos="0.2 0 0" mass="1.5" diaginertia="0.001 0.02 0.02"/>
            <geom type="capsule" fromto="0 0 0.455 0.4 0 0.455" size="0.025" rgba="0.3 0.8 0.4 1"/>
            <body name="wrist_b" pos="0.4 0 0">
              <joint name="j_wrist2" type="hinge" axis="0 0 1"/>
              <inertial pos="0.175 0 0" mass="1.2" diaginertia="0.001 0.01225 0.01225"/>
              <geom type="capsule" fromto="0 0 0.52 0.35 0 0.52" size="0.02" rgba="0.8 0.3 0.7 1"/>
              <body name="tool" pos="0.35 0 0">
                <joint name="j_tool" type="hinge" axis="0 0 1"/>
                <inertial pos="0.15 0 0" mass="1.0" diaginertia="0.001 0.0075 0.0075"/>
                <geom type="capsule" fromto="0 0 0.58 0.3 0 0.58" size="0.02" rgba="0.9 0.9 0.3 1"/>
                <site name="gripper" pos="0.3 0 0" size="0.03" rgba="1 0 0 1"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="m_shoulder" joint="j_shoulder" gear="6" ctrlrange="-1 1"/>
    <motor name="m_elbow" joint="j_elbow" gear="5" ctrlrange="-1 1"/>
    <motor name="m_wrist1" joint="j_wrist1" gear="3" ctrlrange="-1 1"/>
    <motor name="m_wrist2" joint="j_wrist2" gear="2" ctrlrange="-1 1"/>
    <motor name="m_tool" joint="j_tool" gear="1" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
