<?xml version="1.0"?>
<!-- Written by scripts/make_kuka_kr6_r900.py, which documents every number: edit it, not this file.
     KUKA KR 6 R900 sixx (KR AGILUS): a 6 kg class 6-R arm of 0.9 m reach with a
     roll-bend-roll wrist (A4, A5, A6 meet at the wrist centre). Kinematics, ranges
     and speeds from KUKA's specification (via ROS-Industrial kuka_kr6_support);
     52 kg in all, split over the links by us; effort limits derived from the 6 kg
     maximum payload: [370, 455, 145, 20, 20, 10] N m.
     Flange: the frame tool0 (KUKA's $FLANGE, z out of the flange).
     Units: m, kg, kg m^2, rad, rad/s, N m, N m s/rad. -->
<robot name="kuka_kr6_r900" xmlns:drake="http://drake.mit.edu">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="16.5"/>
      <inertia ixx="0.1958" ixy="0" ixz="0" iyy="0.1958" iyz="0" izz="0.2816"/>
    </inertial>
    <visual>
        <origin xyz="0 0 0.1" rpy="0 0 0"/>
        <geometry><box size="0.32 0.32 0.2"/></geometry>
        <material name="base_link"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision>
        <origin xyz="0 0 0.1" rpy="0 0 0"/>
        <geometry><box size="0.32 0.32 0.2"/></geometry>
    </collision>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="13"/>
      <inertia ixx="0.0957667" ixy="0" ixz="0" iyy="0.111042" iyz="0" izz="0.120142"/>
    </inertial>
    <visual>
        <origin xyz="0 0 -0.1" rpy="0 0 0"/>
        <geometry><box size="0.25 0.22 0.2"/></geometry>
        <material name="link_1"><color rgba="1.0 0.4 0.0 1"/></material>
    </visual>
    <collision>
        <origin xyz="0 0 -0.1" rpy="0 0 0"/>
        <geometry><box size="0.25 0.22 0.2"/></geometry>
    </collision>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0.2275 0 0" rpy="0 0 0"/>
      <mass value="9"/>
      <inertia ixx="0.0222" ixy="0" ixz="0" iyy="0.241575" iyz="0" izz="0.234375"/>
    </inertial>
    <visual>
        <origin xyz="0.2275 0 0" rpy="0 0 0"/>
        <geometry><box size="0.55 0.1 0.14"/></geometry>
        <material name="link_2"><color rgba="1.0 0.4 0.0 1"/></material>
    </visual>
    <collision>
        <origin xyz="0.2275 0 0" rpy="0 0 0"/>
        <geometry><box size="0.55 0.1 0.14"/></geometry>
    </collision>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0.1025 0 0.035" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.01755" ixy="0" ixz="0" iyy="0.177175" iyz="0" izz="0.178675"/>
    </inertial>
    <visual>
        <origin xyz="-0.06 0 0.035" rpy="0 0 0"/>
        <geometry><box size="0.14 0.16 0.14"/></geometry>
        <material name="link_3"><color rgba="1.0 0.4 0.0 1"/></material>
    </visual>
    <collision>
        <origin xyz="-0.06 0 0.035" rpy="0 0 0"/>
        <geometry><box size="0.14 0.16 0.14"/></geometry>
    </collision>
    <visual>
        <origin xyz="0.2 0 0.035" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.05" length="0.3"/></geometry>
        <material name="link_3"><color rgba="1.0 0.4 0.0 1"/></material>
    </visual>
    <collision>
        <origin xyz="0.2 0 0.035" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.05" length="0.3"/></geometry>
    </collision>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="-0.09 0 0" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.00354375" ixy="0" ixz="0" iyy="0.00748854" iyz="0" izz="0.00748854"/>
    </inertial>
    <visual>
        <origin xyz="-0.09 0 0" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.045" length="0.14"/></geometry>
        <material name="link_4"><color rgba="1.0 0.4 0.0 1"/></material>
    </visual>
    <collision>
        <origin xyz="-0.09 0 0" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.045" length="0.14"/></geometry>
    </collision>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00185" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.00185"/>
    </inertial>
    <visual>
        <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
        <geometry><cylinder radius="0.04" length="0.1"/></geometry>
        <material name="link_5"><color rgba="1.0 0.4 0.0 1"/></material>
    </visual>
    <collision>
        <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
        <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </collision>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="0.055 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000135" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.00013"/>
    </inertial>
    <visual>
        <origin xyz="0.055 0 0" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.03" length="0.05"/></geometry>
        <material name="link_6"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <collision>
        <origin xyz="0.055 0 0" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.03" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="joint_a1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.967060" upper="2.967060" velocity="6.283185" effort="370"/>
    <dynamics damping="5" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_a1_transmission">
    <joint name="joint_a1"/>
    <actuator name="joint_a1_motor"/>
  </transmission>
  <joint name="joint_a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.025 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.316126" upper="0.785398" velocity="5.235988" effort="455"/>
    <dynamics damping="5" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_a2_transmission">
    <joint name="joint_a2"/>
    <actuator name="joint_a2_motor"/>
  </transmission>
  <joint name="joint_a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.455 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.722714" velocity="6.283185" effort="145"/>
    <dynamics damping="3" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_a3_transmission">
    <joint name="joint_a3"/>
    <actuator name="joint_a3_motor"/>
  </transmission>
  <joint name="joint_a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.42 0 0.035" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-3.228859" upper="3.228859" velocity="6.649704" effort="20"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_a4_transmission">
    <joint name="joint_a4"/>
    <actuator name="joint_a4_motor"/>
  </transmission>
  <joint name="joint_a5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" velocity="6.771877" effort="20"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_a5_transmission">
    <joint name="joint_a5"/>
    <actuator name="joint_a5_motor"/>
  </transmission>
  <joint name="joint_a6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.108652" upper="6.108652" velocity="10.733775" effort="10"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_a6_transmission">
    <joint name="joint_a6"/>
    <actuator name="joint_a6_motor"/>
  </transmission>
  <frame name="tool0" link="link_6" xyz="0.08 0 0" rpy="0 1.5707963267948966 0"/>
  <drake:collision_filter_group name="arm">
    <drake:member link="base_link"/><drake:member link="link_1"/><drake:member link="link_2"/><drake:member link="link_3"/><drake:member link="link_4"/><drake:member link="link_5"/><drake:member link="link_6"/>
    <drake:ignored_collision_filter_group name="arm"/>
  </drake:collision_filter_group>
</robot>
