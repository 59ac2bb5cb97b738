<?xml version="1.0"?>
<!-- The grinding tool, its own model: the F/T sensor frame, the grinder body and mass,
     the 180 mm disc and the four radars, as one rigid body "tool". Its body frame S is
     the F/T sensor frame at the flange face, +x along the disc axle (towards the wall);
     the scenario welds it to the arm's flange through the weld joint "ft_sensor"
     (arm.flange, arm.tool_mount: flange -> S; grinding.plant.arm.add_arm). Frames on it:
     tcp (the disc face centre, axes those of S) and radar_1 .. radar_4 (beams along +x).
     Mass properties: the 5 kg grinder (motor, gearbox, guard, disc) lumped, its centre of
     mass 0.117 m from the flange on the axle; inertia of its solid cylinders.
     Units: m, kg, kg m^2. -->
<robot name="grinding_tool" xmlns:drake="http://drake.mit.edu">
  <link name="tool">
    <inertial>
      <origin xyz="0.11676 0 0" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.01067" ixy="0" ixz="0" iyy="0.0270006" iyz="0" izz="0.0270006"/>
    </inertial>
    <visual>
      <origin xyz="0.095 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.19"/></geometry>
      <material name="grey"><color rgba="0.35 0.35 0.38 1"/></material>
    </visual>
    <visual>
      <origin xyz="0.195 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.1" length="0.03"/></geometry>
      <material name="guard"><color rgba="0.6 0.6 0.6 0.6"/></material>
    </visual>
    <visual>
      <origin xyz="0.217 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.09" length="0.006"/></geometry>
      <material name="disc"><color rgba="0.2 0.25 0.8 1"/></material>
    </visual>
    <!-- The grinding disc on its backing pad: 180 mm diameter, 20 mm thick together, face
         at x = 0.22 m (frame tcp). Rigid hydroelastic against the compliant analytic walls
         (which carry the pad's and the plaster's compliance); grinding.plant.world makes
         it compliant (the pad) against a rigid mesh wall. -->
    <collision name="disc">
      <origin xyz="0.21 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.09" length="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:rigid_hydroelastic/>
        <drake:mesh_resolution_hint value="0.02"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <frame name="tcp" link="tool" xyz="0.22 0 0" rpy="0 0 0"/>
  <frame name="radar_1" link="tool" xyz="0.17 -0.085 -0.085" rpy="0 0 0"/>
  <frame name="radar_2" link="tool" xyz="0.17 0.085 -0.085" rpy="0 0 0"/>
  <frame name="radar_3" link="tool" xyz="0.17 0.085 0.085" rpy="0 0 0"/>
  <frame name="radar_4" link="tool" xyz="0.17 -0.085 0.085" rpy="0 0 0"/>
</robot>
