<?xml version="1.0"?>
<!-- Written by scripts/make_kuka_kr16_2.py, which documents every number: edit it, not this file.
     KUKA KR 16-2: a 16 kg class 6-R arm with a roll-bend-roll wrist (A4, A5, A6 meet at
     the wrist centre). Kinematics, ranges and speeds from KUKA's specification (via
     ROS-Industrial kuka_kr16_support); 235 kg in all, split over the links by us;
     effort limits derived from the 16 kg rating: [1575, 1815, 450, 80, 70, 25] N m.
     Flange: the frame tool0 (KUKA's $FLANGE, z out of the flange).
     Units: m, kg, kg m^2, rad, rad/s, N m, N m s/rad. -->
<robot name="kuka_kr16_2" xmlns:drake="http://drake.mit.edu">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="55"/>
      <inertia ixx="1.43229" ixy="0" ixz="0" iyy="1.43229" iyz="0" izz="2.29167"/>
    </inertial>
    <visual>
        <origin xyz="0 0 0.125" rpy="0 0 0"/>
        <geometry><box size="0.5 0.5 0.25"/></geometry>
        <material name="base_link"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision>
        <origin xyz="0 0 0.125" rpy="0 0 0"/>
        <geometry><box size="0.5 0.5 0.25"/></geometry>
    </collision>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0.05 0 -0.2" rpy="0 0 0"/>
      <mass value="85"/>
      <inertia ixx="2.44304" ixy="0" ixz="0" iyy="2.74408" iyz="0" izz="2.56771"/>
    </inertial>
    <visual>
        <origin xyz="0.05 0 -0.2" rpy="0 0 0"/>
        <geometry><box size="0.45 0.4 0.43"/></geometry>
        <material name="link_1"><color rgba="1.0 0.4 0.0 1"/></material>
    </visual>
    <collision>
        <origin xyz="0.05 0 -0.2" rpy="0 0 0"/>
        <geometry><box size="0.45 0.4 0.43"/></geometry>
    </collision>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0.34 0 0" rpy="0 0 0"/>
      <mass value="45"/>
      <inertia ixx="0.2775" ixy="0" ixz="0" iyy="2.5815" iyz="0" izz="2.496"/>
    </inertial>
    <visual>
        <origin xyz="0.34 0 0" rpy="0 0 0"/>
        <geometry><box size="0.8 0.16 0.22"/></geometry>
        <material name="link_2"><color rgba="1.0 0.4 0.0 1"/></material>
    </visual>
    <collision>
        <origin xyz="0.34 0 0" rpy="0 0 0"/>
        <geometry><box size="0.8 0.16 0.22"/></geometry>
    </collision>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0.084375 0 0.00625" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="0.244375" ixy="0" ixz="0.246094" iyy="1.92133" iyz="0" izz="1.90352"/>
    </inertial>
    <visual>
        <origin xyz="-0.15 0 0.05" rpy="0 0 0"/>
        <geometry><box size="0.2 0.25 0.2"/></geometry>
        <material name="link_3"><color rgba="1.0 0.4 0.0 1"/></material>
    </visual>
    <collision>
        <origin xyz="-0.15 0 0.05" rpy="0 0 0"/>
        <geometry><box size="0.2 0.25 0.2"/></geometry>
    </collision>
    <visual>
        <origin xyz="0.225 0 -0.02" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.075" length="0.45"/></geometry>
        <material name="link_3"><color rgba="1.0 0.4 0.0 1"/></material>
    </visual>
    <collision>
        <origin xyz="0.225 0 -0.02" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.075" length="0.45"/></geometry>
    </collision>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="-0.13 0 0" rpy="0 0 0"/>
      <mass value="7"/>
      <inertia ixx="0.0147875" ixy="0" ixz="0" iyy="0.0262938" iyz="0" izz="0.0262938"/>
    </inertial>
    <visual>
        <origin xyz="-0.13 0 0" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.065" length="0.18"/></geometry>
        <material name="link_4"><color rgba="1.0 0.4 0.0 1"/></material>
    </visual>
    <collision>
        <origin xyz="-0.13 0 0" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.065" length="0.18"/></geometry>
    </collision>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0069375" ixy="0" ixz="0" iyy="0.0045" iyz="0" izz="0.0069375"/>
    </inertial>
    <visual>
        <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
        <geometry><cylinder radius="0.06" length="0.15"/></geometry>
        <material name="link_5"><color rgba="1.0 0.4 0.0 1"/></material>
    </visual>
    <collision>
        <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
        <geometry><cylinder radius="0.06" length="0.15"/></geometry>
    </collision>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="0.119 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000625" ixy="0" ixz="0" iyy="0.000566" iyz="0" izz="0.000566"/>
    </inertial>
    <visual>
        <origin xyz="0.119 0 0" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.05" length="0.078"/></geometry>
        <material name="link_6"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <collision>
        <origin xyz="0.119 0 0" rpy="0 1.5707963267948966 0"/>
        <geometry><cylinder radius="0.05" length="0.078"/></geometry>
    </collision>
  </link>
  <joint name="joint_a1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.675" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.228859" upper="3.228859" velocity="2.722714" effort="1575"/>
    <dynamics damping="5" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_a1_transmission">
    <joint name="joint_a1"/>
    <actuator name="joint_a1_motor"/>
  </transmission>
  <joint name="joint_a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.26 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.705260" upper="0.610865" velocity="2.722714" effort="1815"/>
    <dynamics damping="5" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_a2_transmission">
    <joint name="joint_a2"/>
    <actuator name="joint_a2_motor"/>
  </transmission>
  <joint name="joint_a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.68 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.268928" upper="2.687807" velocity="2.722714" effort="450"/>
    <dynamics damping="3" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_a3_transmission">
    <joint name="joint_a3"/>
    <actuator name="joint_a3_motor"/>
  </transmission>
  <joint name="joint_a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.67 0 -0.035" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.108652" upper="6.108652" velocity="5.759587" effort="80"/>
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
    <limit lower="-2.268928" upper="2.268928" velocity="5.759587" effort="70"/>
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
    <limit lower="-6.108652" upper="6.108652" velocity="10.733775" effort="25"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_a6_transmission">
    <joint name="joint_a6"/>
    <actuator name="joint_a6_motor"/>
  </transmission>
  <frame name="tool0" link="link_6" xyz="0.158 0 0" rpy="0 1.5707963267948966 0"/>
  <drake:collision_filter_group name="arm">
    <drake:member link="base_link"/><drake:member link="link_1"/><drake:member link="link_2"/><drake:member link="link_3"/><drake:member link="link_4"/><drake:member link="link_5"/><drake:member link="link_6"/>
    <drake:ignored_collision_filter_group name="arm"/>
  </drake:collision_filter_group>
</robot>
