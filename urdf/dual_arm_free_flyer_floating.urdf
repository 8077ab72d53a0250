<?xml version="1.0"?>
<!--
  Two-DOF dual-arm planar free-floating space robot of Kumar et al.,
  "Docking Operation by Two DOF Dual Arm Planar Cooperative Space Robot".
  Numbers from Table II; reading of the gaps from readings, section 1:
  - base_joint is floating (a free flyer: the base's pose in space), no
    attitude control; otherwise this file is dual_arm_free_flyer.urdf, whose
    planar run it reproduces (tests/test_space.py);
  - the base link origin is the base centre of mass (X_CM, Y_CM of Eq 3);
  - shoulders at +r / -r on the base x-axis, r = 0.12 m;
  - the left arm is the mirror image of the right one: its frame is the base
    frame turned by pi about z and its joint axes point along -z, so Eqs 4 and 6
    hold with theta3 -> -theta3, theta4 -> -theta4;
  - each link's centre of mass is at its middle; Izz is Table II's inertia
    about that centre (Ixx, Iyy only need to be physically consistent, the
    motion is planar).
-->
<robot name="dual_arm_free_flyer">
  <material name="base_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="right_upper_blue"><color rgba="0.12 0.35 0.85 1"/></material>
  <material name="right_fore_cyan"><color rgba="0.10 0.75 0.85 1"/></material>
  <material name="left_upper_red"><color rgba="0.85 0.15 0.15 1"/></material>
  <material name="left_fore_orange"><color rgba="0.95 0.55 0.10 1"/></material>
  <material name="tip_black"><color rgba="0.05 0.05 0.05 1"/></material>

  <link name="world"/>

  <!-- Space vehicle: M_v = 200 kg, I_v = 40 kg m^2 (Table II), radius r = 0.12 m. -->
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="200"/>
      <inertia ixx="20" ixy="0" ixz="0" iyy="20" iyz="0" izz="40"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.06"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>
  <joint name="base_joint" type="floating">
    <parent link="world"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- Right arm: link 1 (l1 = 0.4 m, m1 = 15.68 kg, I1 = 0.2153 kg m^2),
       link 2 (l2 = 0.3 m, m2 = 11.76 kg, I2 = 0.0929 kg m^2). -->
  <link name="right_upper_arm">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="15.68"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.2153" iyz="0" izz="0.2153"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.04 0.04"/></geometry>
      <material name="right_upper_blue"/>
    </visual>
  </link>
  <joint name="right_shoulder" type="revolute">
    <parent link="base"/>
    <child link="right_upper_arm"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1000" velocity="10"/>
  </joint>
  <link name="right_forearm">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="11.76"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0929" iyz="0" izz="0.0929"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.035 0.035"/></geometry>
      <material name="right_fore_cyan"/>
    </visual>
  </link>
  <joint name="right_elbow" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_forearm"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1000" velocity="10"/>
  </joint>
  <link name="right_tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="tip_black"/>
    </visual>
  </link>
  <joint name="right_tip_joint" type="fixed">
    <parent link="right_forearm"/>
    <child link="right_tip"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>

  <!-- Left arm: mirror image of the right arm (l3, l4, m3, m4, I3, I4 of Table II). -->
  <link name="left_upper_arm">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="15.68"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.2153" iyz="0" izz="0.2153"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.04 0.04"/></geometry>
      <material name="left_upper_red"/>
    </visual>
  </link>
  <joint name="left_shoulder" type="revolute">
    <parent link="base"/>
    <child link="left_upper_arm"/>
    <origin xyz="-0.12 0 0" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1000" velocity="10"/>
  </joint>
  <link name="left_forearm">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="11.76"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0929" iyz="0" izz="0.0929"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.035 0.035"/></geometry>
      <material name="left_fore_orange"/>
    </visual>
  </link>
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_forearm"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1000" velocity="10"/>
  </joint>
  <link name="left_tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="tip_black"/>
    </visual>
  </link>
  <joint name="left_tip_joint" type="fixed">
    <parent link="left_forearm"/>
    <child link="left_tip"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
</robot>
