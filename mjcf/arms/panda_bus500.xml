<!--
  The Panda of panda.xml (as published, see that file) mounted on a 500 kg bus: a 1.5 m cube of
  uniform density (I = m (a^2 + a^2) / 12 = 187.5 kg m^2 about each axis), its free joint the
  free-floating base, the arm's base link "link0" on the middle of its +z face. The arm file is
  attached unchanged (MJCF <attach>, its names prefixed "arm_"); this file adds only the bus, zero
  gravity and no contacts (the geoms are visual). rsplan fuses the arm's fixed base link into the
  bus (its mass and inertia added exactly) and lists it in the report's model_conversions.
-->
<mujoco model="panda on a 500 kg bus">
  <compiler angle="radian"/>
  <option gravity="0 0 0">
    <flag contact="disable"/>
  </option>
  <asset>
    <model name="panda" file="panda.xml"/>
  </asset>
  <worldbody>
    <body name="bus">
      <freejoint name="bus_free"/>
      <inertial mass="500" pos="0 0 0" diaginertia="187.5 187.5 187.5"/>
      <geom type="box" size="0.75 0.75 0.75" contype="0" conaffinity="0" mass="0" rgba="0.8 0.75 0.5 1"/>
      <frame pos="0 0 0.75">
        <attach model="panda" body="link0" prefix="arm_"/>
      </frame>
    </body>
  </worldbody>
</mujoco>
