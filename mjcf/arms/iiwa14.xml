<!--
  KUKA LBR iiwa 14, as published in MuJoCo Menagerie (google-deepmind/mujoco_menagerie,
  kuka_iiwa_14/iiwa14.xml at commit 28ffb48b5c1d409a37fbfbb01c023c12e61cdefd; BSD-3-Clause,
  derived there from Drake's iiwa14 URDF). Kept exactly as published: the body tree, body positions
  and orientations, every inertial, the joints (axes, ranges; no damping or armature in this
  model), the actuators and the attachment site on link7. Removed: the mesh assets and mesh geoms
  (some of the primitive sphere collision geoms are kept, visual only), the materials, the light and the
  simulation option (integrator). The base link "base" is fixed to the world, as every published
  arm is: mount it on a bus (iiwa14_bus*.xml) to make it free-floating. The published file sets no
  torque limit on its position actuators; the KUKA data sheet's (320 / 320 / 176 / 176 / 110 / 40
  / 40 N m) are not in the model, so none is known to rsplan unless a task gives one.
-->
<mujoco model="iiwa14">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="iiwa">
      <joint axis="0 0 1"/>
      <general gaintype="fixed" biastype="affine" gainprm="2000" biasprm="0 -2000 -200"/>
      <geom type="sphere" contype="0" conaffinity="0" mass="0" rgba="1 0.42 0.04 1"/>
      <default class="joint1">
        <joint range="-2.96706 2.96706"/>
        <general ctrlrange="-2.96706 2.96706"/>
        <default class="joint2">
          <joint range="-2.0944 2.0944"/>
          <general ctrlrange="-2.0944 2.0944"/>
        </default>
      </default>
      <default class="joint3">
        <joint range="-3.05433 3.05433"/>
        <general ctrlrange="-3.05433 3.05433"/>
      </default>
      <site size="0.001" rgba="1 0 0 1" group="4"/>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="iiwa">
      <inertial mass="5" pos="-0.1 0 0.07" diaginertia="0.05 0.06 0.03"/>
      <geom size="0.12" pos="0 0 0.03"/>
      <geom size="0.1" pos="0 0 0.14"/>
      <body name="link1" pos="0 0 0.1575">
        <inertial mass="5.76" pos="0 -0.03 0.12" diaginertia="0.0333 0.033 0.0123"/>
        <joint name="joint1" class="joint1"/>
        <geom size="0.08" pos="0 0 -0.0005"/>
        <geom size="0.07" pos="0.01 -0.045 0.1025"/>
        <body name="link2" pos="0 0 0.2025" quat="0 0 1 1">
          <inertial mass="6.35" pos="0.0003 0.059 0.042" diaginertia="0.0305 0.0304 0.011"/>
          <joint name="joint2" class="joint2"/>
          <geom size="0.095" pos="0 0 -0.01"/>
          <geom size="0.065" pos="0 0.09 0.04"/>
          <geom size="0.075" pos="0 0.18 0"/>
          <body name="link3" pos="0 0.2045 0" quat="0 0 1 1">
            <inertial mass="3.5" pos="0 0.03 0.13" diaginertia="0.025 0.0238 0.0076"/>
            <joint name="joint3" class="joint1"/>
            <geom size="0.075" pos="0 0 0.0355"/>
            <geom size="0.055" pos="0.01 0.048 0.1255"/>
            <geom size="0.075" pos="0 0 0.2155"/>
            <body name="link4" pos="0 0 0.2155" quat="1 1 0 0">
              <inertial mass="3.5" pos="0 0.067 0.034" diaginertia="0.017 0.0164 0.006"/>
              <joint name="joint4" class="joint2"/>
              <geom size="0.078" pos="0 0.01 0.046"/>
              <geom size="0.065" pos="0 0.12 0.034"/>
              <geom size="0.075" pos="0 0.184 0"/>
              <body name="link5" pos="0 0.1845 0" quat="0 0 1 1">
                <inertial mass="3.5" pos="0.0001 0.021 0.076" diaginertia="0.01 0.0087 0.00449"/>
                <joint name="joint5" class="joint1"/>
                <geom size="0.075" pos="0 0 0.0335"/>
                <geom size="0.04" pos="0 0.06 0.1155"/>
                <geom size="0.035" pos="0 0.065 0.1855"/>
                <body name="link6" pos="0 0 0.2155" quat="1 1 0 0">
                  <inertial mass="1.8" pos="0 0.0006 0.0004" diaginertia="0.0049 0.0047 0.0036"/>
                  <joint name="joint6" class="joint2"/>
                  <geom size="0.08"/>
                  <body name="link7" pos="0 0.081 0" quat="0 0 1 1">
                    <inertial mass="1.2" pos="0 0 0.02" diaginertia="0.001 0.001 0.001"/>
                    <joint name="joint7" class="joint3"/>
                    <geom size="0.06" pos="0 0 0.001"/>
                    <site pos="0 0 0.045" name="attachment_site"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="base" body2="link1"/>
  </contact>

  <actuator>
    <general name="actuator1" joint="joint1" class="joint1"/>
    <general name="actuator2" joint="joint2" class="joint2"/>
    <general name="actuator3" joint="joint3" class="joint1"/>
    <general name="actuator4" joint="joint4" class="joint2"/>
    <general name="actuator5" joint="joint5" class="joint1"/>
    <general name="actuator6" joint="joint6" class="joint2"/>
    <general name="actuator7" joint="joint7" class="joint3"/>
  </actuator>
</mujoco>
