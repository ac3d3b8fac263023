<!--
  The UR5e of ur5e.xml (as published, see that file) mounted on a 60 kg bus: a 0.8 m cube of
  uniform density (I = m (a^2 + a^2) / 12 = 6.4 kg m^2 about each axis), its free joint the
  free-floating base, the arm's base link "base" on the middle of its +z face. The arm file is
  attached unchanged (MJCF <attach>, its names prefixed "arm_"); this file adds only the bus, zero
  gravity and no contacts (the geoms are visual). rsplan fuses the arm's fixed base link into the
  bus (its mass and inertia added exactly) and lists it in the report's model_conversions.
-->
<mujoco model="ur5e on a 60 kg bus">
  <compiler angle="radian"/>
  <option gravity="0 0 0">
    <flag contact="disable"/>
  </option>
  <asset>
    <model name="ur5e" file="ur5e.xml"/>
  </asset>
  <worldbody>
    <body name="bus">
      <freejoint name="bus_free"/>
      <inertial mass="60" pos="0 0 0" diaginertia="6.4 6.4 6.4"/>
      <geom type="box" size="0.4 0.4 0.4" contype="0" conaffinity="0" mass="0" rgba="0.8 0.75 0.5 1"/>
      <frame pos="0 0 0.4">
        <attach model="ur5e" body="base" prefix="arm_"/>
      </frame>
    </body>
  </worldbody>
</mujoco>
