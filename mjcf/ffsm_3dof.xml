<!--
  3-DOF planar free-floating space manipulator of Jia, Yuan & Chen (IEEE Access 2019),
  Tables 1-2. This file is the single source of truth for masses, inertias and geometry:
  rsplan reads them from the compiled MjModel.

  Base: m0 = 600 kg, I0 = 900 kg m^2 about z; joint 1 is 1.5 m from the base centroid along x.
  Links: 10 kg each; each centroid 1.0 m past its joint (a_i); the next joint 62/61 m past
  link 1's centroid and 61/62 m past link 2's (b_1, b_2); the end-effector 1.0 m past link 3's
  centroid (b_3). Link inertias about z: 5/12, 11.25 and 10/3 kg m^2, as printed in Table 2.
  The out-of-plane inertias are not given by the paper; they only need to be physical (they
  do not enter planar motion), so each link is given Ixx = 0.01 and Iyy = Izz.

  Zero gravity, free-joint base, hinge joints about z, no damping, no armature. Geoms carry no
  mass (every body has an explicit <inertial>) and are the collision geometry (contype and
  conaffinity 1; MuJoCo's parent-child filter leaves each link and its parent alone).

  Layering, as a planar testbed stacks its links: the bus spans z = [-0.5, 0.5] m; the arm is
  mounted on a boom at its edge (joint 1 is 1.5 m from the centroid, 0.3 m past the bus's face)
  and its links' capsules (radius 0.08 m) lie in planes above the bus, link 1 at z = 0.60 m,
  link 2 at 0.78 m and link 3 at 0.96 m, 0.02 m apart. No two of them, and no link and the
  bus, share a plane: no planar motion can bring them together (rsplan rules these pairs out
  by their heights), so the paper's path, which swings links 2 and 3 across the bus's
  footprint and link 3 across link 1, is collision-free. The masses stay in the joint plane
  z = 0, as the paper models them: a mass off that plane would couple the arm's motion to the
  base's roll and pitch.
-->
<mujoco model="ffsm_3dof">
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
