<!--
  4-DOF planar free-floating space manipulator: a small servicing spacecraft with a
  four-joint planar arm (two long booms, a forearm and a short wrist). Not from the paper;
  proportions chosen to be plausible for a ~0.8 t servicer and kept close to the paper's
  3-DOF model, so that the paper's 16 m x 16 m grid still holds the whole workspace.
  This file is the single source of truth for masses, inertias and geometry: rsplan reads
  them from the compiled MjModel.

  Base: m0 = 800 kg, a 2.2 m x 2.2 m x 1.6 m bus treated as a uniform box:
    Izz = m0 (2.2^2 + 2.2^2) / 12 = 645.333 kg m^2, Ixx = Iyy = m0 (2.2^2 + 1.6^2) / 12 = 493.333 kg m^2.
  Joint 1 sits 1.3 m from the base centroid along the base x axis (half the bus, 1.1 m, plus a
  0.2 m shoulder bracket).
  Links (uniform booms, centroid at mid-length, Izz = m L^2 / 12 about the centroid):
    link 1: L = 2.0 m, 14 kg, Izz = 4.666667 kg m^2   (upper boom)
    link 2: L = 2.0 m, 14 kg, Izz = 4.666667 kg m^2   (lower boom)
    link 3: L = 1.2 m,  8 kg, Izz = 0.96 kg m^2       (forearm)
    link 4: L = 0.6 m,  5 kg, Izz = 0.15 kg m^2       (wrist and end-effector; the site at its tip)
  System mass M = 841 kg; the arm is 4.9 % of it (the paper's: 4.8 %).
  Virtual Manipulator (Eq. 1): b^_0 = 1.2366 m, l^_1..4 = 1.9191, 1.9524, 1.1872, 0.5982 m;
  the middle links reach the full disc of radius 5.059 m (r_in = 0).
  The out-of-plane inertias only need to be physical (they do not enter planar motion): each
  link has Ixx = 0.02 kg m^2 and Iyy = Izz.

  Zero gravity, free-joint base, hinge joints about z without limits, no damping, no armature.
  Geoms carry no mass (every body has an explicit <inertial>) and are the collision geometry
  (contype and conaffinity 1; MuJoCo's parent-child filter leaves each link and its parent alone).

  Layering, as a planar testbed stacks its links (as mjcf/ffsm_3dof.xml does): the bus spans
  z = [-0.8, 0.8] m; the links' capsules lie in planes above it, each in its own, 0.02 m apart:
    link 1 at z = 0.90 m (radius 0.08: [0.82, 0.98])    link 2 at z = 1.08 m (0.08: [1.00, 1.16])
    link 3 at z = 1.25 m (radius 0.07: [1.18, 1.32])    link 4 at z = 1.40 m (0.06: [1.34, 1.46])
  No two of them, and no link and the bus, share a plane: no planar motion can bring them
  together, so every pair MuJoCo tests (the bus with links 2, 3 and 4; links 1 / 3, 1 / 4 and
  2 / 4) is ruled out by its heights, 0.18 m apart at least (links 2 / 4), and the links pass
  over each other and over the bus. The masses stay in the joint plane z = 0: a mass off that
  plane would couple the arm's motion to the base's roll and pitch.
-->
<mujoco model="ffsm_4dof">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 0" timestep="0.001" integrator="RK4"/>

  <default>
    <joint damping="0" armature="0" frictionloss="0" limited="false"/>
    <geom contype="1" conaffinity="1" density="0"/>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="base_free"/>
      <inertial pos="0 0 0" mass="800" diaginertia="493.33333333333331 493.33333333333331 645.33333333333337"/>
      <geom name="base_box" type="box" size="1.1 1.1 0.8" rgba="0.75 0.75 0.8 1"/>
      <body name="link1" pos="1.3 0 0">
        <joint name="joint1" type="hinge" axis="0 0 1" pos="0 0 0"/>
        <inertial pos="1.0 0 0" mass="14" diaginertia="0.02 4.666666666666667 4.666666666666667"/>
        <geom name="link1_geom" type="capsule" fromto="0 0 0.9 2.0 0 0.9" size="0.08" rgba="0.2 0.5 0.9 1"/>
        <body name="link2" pos="2.0 0 0">
          <joint name="joint2" type="hinge" axis="0 0 1" pos="0 0 0"/>
          <inertial pos="1.0 0 0" mass="14" diaginertia="0.02 4.666666666666667 4.666666666666667"/>
          <geom name="link2_geom" type="capsule" fromto="0 0 1.08 2.0 0 1.08" size="0.08" rgba="0.9 0.5 0.2 1"/>
          <body name="link3" pos="2.0 0 0">
            <joint name="joint3" type="hinge" axis="0 0 1" pos="0 0 0"/>
            <inertial pos="0.6 0 0" mass="8" diaginertia="0.02 0.96 0.96"/>
            <geom name="link3_geom" type="capsule" fromto="0 0 1.25 1.2 0 1.25" size="0.07" rgba="0.3 0.8 0.4 1"/>
            <body name="link4" pos="1.2 0 0">
              <joint name="joint4" type="hinge" axis="0 0 1" pos="0 0 0"/>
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
