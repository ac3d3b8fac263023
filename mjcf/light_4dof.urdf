<?xml version="1.0"?>
<!-- A small satellite with a planar four-joint arm: a light base, as real servicers have.

     Proportions (chosen to match a 50 kg-class servicer with a 2 m arm; no published model):
     bus 40 kg, 0.8 x 0.8 x 0.4 m box, yaw inertia 4.27 kg m^2 (a solid box: m (a^2 + b^2) / 12);
     four links of 0.5 m, 2.5 kg each (10 kg of arm: the bus weighs 4 times the arm), thin rods
     with their centroid at mid-length (inertia m l^2 / 12 = 0.052 kg m^2 about the joint axis);
     shoulder 0.4 m from the bus centre, on its face; all joints about z (planar).
     Joint limits as a URDF gives them: revolute joints with +-pi ranges, speeds 1.0 / 1.2 /
     1.5 / 2.0 rad/s and efforts 8 / 6 / 4 / 2 N m from the shoulder out. The end-effector is
     the tip of link4 (the task names it: [robot] end_effector = "link4" with an offset of
     0.5 m along the link); the base is the root link, "bus". -->
<robot name="light_4dof">
  <link name="bus">
    <inertial><origin xyz="0 0 0"/><mass value="40"/>
      <inertia ixx="2.6667" ixy="0" ixz="0" iyy="2.6667" iyz="0" izz="4.2667"/></inertial>
    <visual><geometry><box size="0.8 0.8 0.4"/></geometry></visual>
  </link>
  <link name="link1">
    <inertial><origin xyz="0.25 0 0"/><mass value="2.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.052083" iyz="0" izz="0.052083"/></inertial>
    <visual><origin xyz="0.25 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></visual>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.25 0 0"/><mass value="2.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.052083" iyz="0" izz="0.052083"/></inertial>
    <visual><origin xyz="0.25 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></visual>
  </link>
  <link name="link3">
    <inertial><origin xyz="0.25 0 0"/><mass value="2.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.052083" iyz="0" izz="0.052083"/></inertial>
    <visual><origin xyz="0.25 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></visual>
  </link>
  <link name="link4">
    <inertial><origin xyz="0.25 0 0"/><mass value="2.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.052083" iyz="0" izz="0.052083"/></inertial>
    <visual><origin xyz="0.25 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></visual>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="bus"/><child link="link1"/><origin xyz="0.4 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="8" velocity="1.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="6" velocity="1.2"/>
  </joint>
  <joint name="wrist1" type="revolute">
    <parent link="link2"/><child link="link3"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="4" velocity="1.5"/>
  </joint>
  <joint name="wrist2" type="revolute">
    <parent link="link3"/><child link="link4"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="2" velocity="2.0"/>
  </joint>
</robot>
