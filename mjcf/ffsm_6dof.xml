<!--
  6-DOF planar free-floating space manipulator: a 1.5 t platform with a six-joint planar arm
  (two booms, two forearm segments, a wrist and a short end-effector). Not from the paper;
  proportions chosen to be plausible for a larger servicer, with the reach kept inside the
  paper's 16 m x 16 m grid. Three joints more than the task space (x_e, y_e, Psi_e) needs: a
  redundant arm.
  This file is the single source of truth for masses, inertias and geometry: rsplan reads
  them from the compiled MjModel.

  Base: m0 = 1500 kg, a 2.6 m x 2.6 m x 2.0 m bus treated as a uniform box:
    Izz = m0 (2.6^2 + 2.6^2) / 12 = 1690 kg m^2, Ixx = Iyy = m0 (2.6^2 + 2.0^2) / 12 = 1345 kg m^2.
  Joint 1 sits 1.5 m from the base centroid along the base x axis (half the bus, 1.3 m, plus a
  0.2 m shoulder bracket).
  Links (uniform, centroid at mid-length, Izz = m L^2 / 12 about the centroid):
    link 1: L = 1.5 m, 12 kg, Izz = 2.25 kg m^2
    link 2: L = 1.5 m, 12 kg, Izz = 2.25 kg m^2
    link 3: L = 1.2 m,  9 kg, Izz = 1.08 kg m^2
    link 4: L = 1.2 m,  9 kg, Izz = 1.08 kg m^2
    link 5: L = 0.8 m,  6 kg, Izz = 0.32 kg m^2
    link 6: L = 0.4 m,  3 kg, Izz = 0.04 kg m^2   (end-effector; the site at its tip)
  System mass M = 1551 kg; the arm is 3.3 % of it.
  Virtual Manipulator (Eq. 1): b^_0 = 1.4507 m, l^_1..6 = 1.4565, 1.4681, 1.1826, 1.1896,
  0.7969, 0.3996 m; the middle links reach the full disc of radius 6.094 m (r_in = 0).
  The out-of-plane inertias only need to be physical (they do not enter planar motion): each
  link has Ixx = 0.02 kg m^2 and Iyy = Izz.

  Zero gravity, free-joint base, hinge joints about z without limits, no damping, no armature.
  Geoms carry no mass (every body has an explicit <inertial>) and are the collision geometry
  (contype and conaffinity 1; MuJoCo's parent-child filter leaves each link and its parent alone).

  Layering, as a planar testbed stacks its links (as mjcf/ffsm_3dof.xml does): the bus spans
  z = [-1.0, 1.0] m; the links' capsules lie in planes above it, each in its own, 0.02 m apart:
    link 1 at z = 1.10 m (radius 0.08: [1.02, 1.18])    link 2 at z = 1.28 m (0.08: [1.20, 1.36])
    link 3 at z = 1.45 m (radius 0.07: [1.38, 1.52])    link 4 at z = 1.61 m (0.07: [1.54, 1.68])
    link 5 at z = 1.76 m (radius 0.06: [1.70, 1.82])    link 6 at z = 1.89 m (0.05: [1.84, 1.94])
  No two of them, and no link and the bus, share a plane: no planar motion can bring them
  together, so every pair MuJoCo tests (the bus with links 2 to 6, and each link with every link
  but its neighbours: 15 pairs) is ruled out by its heights, 0.16 m apart at least (links 4 / 6),
  and the links pass over each other and over the bus. The masses stay in the joint plane z = 0:
  a mass off that plane would couple the arm's motion to the base's roll and pitch.
-->
<mujoco model="ffsm_6dof">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 0" timestep="0.001" integrator="RK4"/>

  <default>
    <joint damping="0" armature="0" frictionloss="0" limited="false"/>
    <geom contype="1" conaffinity="1" density="0"/>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="base_free"/>
      <inertial pos="0 0 0" mass="1500" diaginertia="1345 1345 1690"/>
      <geom name="base_box" type="box" size="1.3 1.3 1.0" rgba="0.75 0.75 0.8 1"/>
      <body name="link1" pos="1.5 0 0">
        <joint name="joint1" type="hinge" axis="0 0 1" pos="0 0 0"/>
        <inertial pos="0.75 0 0" mass="12" diaginertia="0.02 2.25 2.25"/>
        <geom name="link1_geom" type="capsule" fromto="0 0 1.1 1.5 0 1.1" size="0.08" rgba="0.2 0.5 0.9 1"/>
        <body name="link2" pos="1.5 0 0">
          <joint name="joint2" type="hinge" axis="0 0 1" pos="0 0 0"/>
          <inertial pos="0.75 0 0" mass="12" diaginertia="0.02 2.25 2.25"/>
          <geom name="link2_geom" type="capsule" fromto="0 0 1.28 1.5 0 1.28" size="0.08" rgba="0.9 0.5 0.2 1"/>
          <body name="link3" pos="1.5 0 0">
            <joint name="joint3" type="hinge" axis="0 0 1" pos="0 0 0"/>
            <inertial pos="0.6 0 0" mass="9" diaginertia="0.02 1.08 1.08"/>
            <geom name="link3_geom" type="capsule" fromto="0 0 1.45 1.2 0 1.45" size="0.07" rgba="0.3 0.8 0.4 1"/>
            <body name="link4" pos="1.2 0 0">
              <joint name="joint4" type="hinge" axis="0 0 1" pos="0 0 0"/>
              <inertial pos="0.6 0 0" mass="9" diaginertia="0.02 1.08 1.08"/>
              <geom name="link4_geom" type="capsule" fromto="0 0 1.61 1.2 0 1.61" size="0.07" rgba="0.8 0.8 0.2 1"/>
              <body name="link5" pos="1.2 0 0">
                <joint name="joint5" type="hinge" axis="0 0 1" pos="0 0 0"/>
                <inertial pos="0.4 0 0" mass="6" diaginertia="0.02 0.32 0.32"/>
                <geom name="link5_geom" type="capsule" fromto="0 0 1.76 0.8 0 1.76" size="0.06" rgba="0.8 0.3 0.7 1"/>
                <body name="link6" pos="0.8 0 0">
                  <joint name="joint6" type="hinge" axis="0 0 1" pos="0 0 0"/>
                  <inertial pos="0.2 0 0" mass="3" diaginertia="0.02 0.04 0.04"/>
                  <geom name="link6_geom" type="capsule" fromto="0 0 1.89 0.4 0 1.89" size="0.05" rgba="0.3 0.7 0.9 1"/>
                  <site name="end_effector" pos="0.4 0 0" size="0.1" rgba="1 0 0 1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <keyframe>
    <!-- theta = [20, 40, 30, -40, -40, -30] deg, Psi0 = 0, system centre of mass at the origin
         (base position computed from the masses above). -->
    <key name="start" qpos="-0.11630129204829201 -0.068338385755735434 0 1 0 0 0 0.3490658503988659 0.69813170079773179 0.52359877559829882 -0.69813170079773179 -0.69813170079773179 -0.52359877559829882"/>
  </keyframe>
</mujoco>
