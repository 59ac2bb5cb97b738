<?xml version="1.0"?>
<!-- A 6-R anthropomorphic grinding arm with a decoupled (spherical) wrist, after
     Mohy El Dine et al., ROBIO 2017, Fig. 1: the arm alone; the tool (F/T sensor,
     grinder, disc, radars) is grinding_tool.urdf, welded to the flange by the scenario
     (arm.flange link_6, arm.tool_mount 0.1 m along its x, grinding.plant.arm).
     Frames: z up; at q = 0 the upper arm is vertical and the forearm, the wrist roll axis
     (joint 4) and link_6's x (the disc axle once the tool is on) all point along +x, so
     joint 4 rolls about the disc axle (the paper's universal-joint coupling). Joints 5
     (pitch, y) and 6 (yaw, z) intersect joint 4 at the wrist centre. Inertias are those of
     solid cylinders of the visual geometry (tests check validity).
     Units: m, kg, kg m^2, rad, rad/s, N m, N m s/rad. -->
<robot name="grinding_arm" xmlns:drake="http://drake.mit.edu">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="40.0"/>
      <inertia ixx="0.758333" ixy="0" ixz="0" iyy="0.758333" iyz="0" izz="0.45"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.15" length="0.4"/></geometry>
      <material name="dark"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.15" length="0.4"/></geometry>
    </collision>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <mass value="25.0"/>
      <inertia ixx="0.345208" ixy="0" ixz="0" iyy="0.345208" iyz="0" izz="0.18"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.35"/></geometry>
      <material name="orange"><color rgba="0.93 0.45 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.35"/></geometry>
    </collision>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0 0 0.35" rpy="0 0 0"/>
      <mass value="15.0"/>
      <inertia ixx="0.630875" ixy="0" ixz="0" iyy="0.630875" iyz="0" izz="0.03675"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.35" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.7"/></geometry>
      <material name="orange"><color rgba="0.93 0.45 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.35" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.7"/></geometry>
    </collision>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.0144" ixy="0" ixz="0" iyy="0.0488667" iyz="0" izz="0.0488667"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.25"/></geometry>
      <material name="orange"><color rgba="0.93 0.45 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.25"/></geometry>
    </collision>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.00625" ixy="0" ixz="0" iyy="0.0875" iyz="0" izz="0.0875"/>
    </inertial>
    <visual>
      <origin xyz="0.225 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.45"/></geometry>
      <material name="orange"><color rgba="0.93 0.45 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.225 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.45"/></geometry>
    </collision>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0021875" ixy="0" ixz="0" iyy="0.001875" iyz="0" izz="0.0021875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.35 0.35 0.38 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0010125" ixy="0" ixz="0" iyy="0.00133958" iyz="0" izz="0.00133958"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.35 0.35 0.38 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.97" upper="2.97" velocity="2.0" effort="600"/>
    <dynamics damping="5.0" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_1_transmission">
    <joint name="joint_1"/>
    <actuator name="joint_1_motor"/>
  </transmission>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.15 0 0.35" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57" upper="2.36" velocity="2.0" effort="900"/>
    <dynamics damping="5.0" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_2_transmission">
    <joint name="joint_2"/>
    <actuator name="joint_2_motor"/>
  </transmission>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.7" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.62" upper="2.62" velocity="2.5" effort="450"/>
    <dynamics damping="3.0" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_3_transmission">
    <joint name="joint_3"/>
    <actuator name="joint_3_motor"/>
  </transmission>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.14" upper="3.14" velocity="4.0" effort="120"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_4_transmission">
    <joint name="joint_4"/>
    <actuator name="joint_4_motor"/>
  </transmission>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.45 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="4.0" effort="120"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_5_transmission">
    <joint name="joint_5"/>
    <actuator name="joint_5_motor"/>
  </transmission>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" velocity="5.0" effort="80"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <transmission type="SimpleTransmission" name="joint_6_transmission">
    <joint name="joint_6"/>
    <actuator name="joint_6_motor"/>
  </transmission>
  <drake:collision_filter_group name="arm">
    <drake:member link="base_link"/><drake:member link="link_1"/><drake:member link="link_2"/>
    <drake:member link="link_3"/><drake:member link="link_4"/><drake:member link="link_5"/>
    <drake:member link="link_6"/>
    <drake:ignored_collision_filter_group name="arm"/>
  </drake:collision_filter_group>
</robot>
