<?xml version="1.0"?>
<!--
  One-translational-DOF space robot of the paper's Fig 1 (Section 2), used to
  check the impedance controller against Eq 1: a space vehicle of mass M_v on a
  prismatic free root (no attitude, motion along world x), and a robot link of
  mass M_p on a prismatic joint along the same axis; the tip frame sits on the link.
  Masses follow Table II (M_v = 200 kg); M_p = 15.68 kg (Table II, first link).
-->
<robot name="one_dof_space_robot">
  <material name="vehicle_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="link_blue"><color rgba="0.12 0.35 0.85 1"/></material>
  <link name="world"/>
  <link name="vehicle">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="200"/>
      <inertia ixx="20" ixy="0" ixz="0" iyy="20" iyz="0" izz="40"/>
    </inertial>
    <visual><geometry><box size="0.3 0.3 0.3"/></geometry><material name="vehicle_grey"/></visual>
  </link>
  <joint name="base_joint" type="prismatic">
    <parent link="world"/>
    <child link="vehicle"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1000" upper="1000" effort="0" velocity="100"/>
  </joint>
  <link name="link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="15.68"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <visual><geometry><box size="0.2 0.05 0.05"/></geometry><material name="link_blue"/></visual>
  </link>
  <joint name="slider" type="prismatic">
    <parent link="vehicle"/>
    <child link="link"/>
    <origin xyz="0.5 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1000" upper="1000" effort="1000" velocity="100"/>
  </joint>
  <link name="tip"/>
  <joint name="tip_joint" type="fixed">
    <parent link="link"/>
    <child link="tip"/>
    <origin xyz="0.1 0 0"/>
  </joint>
</robot>
