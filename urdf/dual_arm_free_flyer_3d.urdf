<?xml version="1.0"?>
<!--
  The paper's robot in space with arms of three joints: a 200 kg base (a thin disc,
  I_zz = 40 kg m^2 as Table II's I_v, I_xx = I_yy = 20 kg m^2) on a floating root, and two
  arms, each a shoulder yaw (about the base's z), a shoulder pitch and an elbow pitch (about
  the arm's horizontal axis, positive lifting the arm out of the base's plane), with the
  paper's links: l1 = 0.4 m, m1 = 15.68 kg, l2 = 0.3 m, m2 = 11.76 kg, their transverse
  moments Table II's I1 = 0.2153 and I2 = 0.0929 kg m^2 about each link's middle, the axial
  ones a hundredth of those. A small shoulder body (2 kg) carries the pitch joint.
  - base_joint is floating (Pinocchio's free flyer); the base link origin is its centre of
    mass; the shoulders sit at +r / -r on the base x-axis, r = 0.12 m, as the paper's;
  - the left arm is the mirror image of the right one: its frame is the base frame turned by
    pi about z and its yaw axis points along -z, so that equal joint angles give mirror
    images.
-->
<robot name="dual_arm_free_flyer_3d">
  <material name="base_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="right_upper_blue"><color rgba="0.12 0.35 0.85 1"/></material>
  <material name="right_fore_cyan"><color rgba="0.10 0.75 0.85 1"/></material>
  <material name="left_upper_red"><color rgba="0.85 0.15 0.15 1"/></material>
  <material name="left_fore_orange"><color rgba="0.95 0.55 0.10 1"/></material>
  <material name="shoulder_dark"><color rgba="0.25 0.25 0.28 1"/></material>
  <material name="tip_black"><color rgba="0.05 0.05 0.05 1"/></material>

  <link name="world"/>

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
  </joint>

  <!-- Right arm -->
  <link name="right_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="shoulder_dark"/>
    </visual>
  </link>
  <joint name="right_shoulder_yaw" type="revolute">
    <parent link="base"/>
    <child link="right_shoulder"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1000" velocity="10"/>
  </joint>
  <link name="right_upper_arm">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="15.68"/>
      <inertia ixx="0.002153" ixy="0" ixz="0" iyy="0.2153" iyz="0" izz="0.2153"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.04 0.04"/></geometry>
      <material name="right_upper_blue"/>
    </visual>
  </link>
  <joint name="right_shoulder_pitch" type="revolute">
    <parent link="right_shoulder"/>
    <child link="right_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="1000" velocity="10"/>
  </joint>
  <link name="right_forearm">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="11.76"/>
      <inertia ixx="0.000929" ixy="0" ixz="0" iyy="0.0929" iyz="0" izz="0.0929"/>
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
    <axis xyz="0 -1 0"/>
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

  <!-- Left arm -->
  <link name="left_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="shoulder_dark"/>
    </visual>
  </link>
  <joint name="left_shoulder_yaw" type="revolute">
    <parent link="base"/>
    <child link="left_shoulder"/>
    <origin xyz="-0.12 0 0" rpy="0 0 3.14159265358979"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1000" velocity="10"/>
  </joint>
  <link name="left_upper_arm">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="15.68"/>
      <inertia ixx="0.002153" ixy="0" ixz="0" iyy="0.2153" iyz="0" izz="0.2153"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.04 0.04"/></geometry>
      <material name="left_upper_red"/>
    </visual>
  </link>
  <joint name="left_shoulder_pitch" type="revolute">
    <parent link="left_shoulder"/>
    <child link="left_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="1000" velocity="10"/>
  </joint>
  <link name="left_forearm">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="11.76"/>
      <inertia ixx="0.000929" ixy="0" ixz="0" iyy="0.0929" iyz="0" izz="0.0929"/>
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
    <axis xyz="0 -1 0"/>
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
