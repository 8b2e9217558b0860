<?xml version="1.0"?>
<!-- Multi-file xacro test robot (test_control_stack.py, test_urdf_xacro.py): arguments
     (xacro:arg), properties (xacro:property, with expressions) and a macro file pulled in
     with xacro:include. Expanded with prefix:=left_ tool_mass:=0.7 it equals
     ../xacro_arm_expanded.urdf, written out by hand. -->
<robot name="xacro_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="prefix" default=""/>
  <xacro:arg name="tool_mass" default="0.5"/>
  <xacro:property name="prefix" value="$(arg prefix)"/>
  <xacro:property name="upper_length" value="0.4"/>
  <xacro:property name="fore_length" value="${0.75 * upper_length}"/>
  <xacro:include filename="links.xacro"/>

  <link name="${prefix}base_link"/>
  <xacro:arm_link name="${prefix}upper" mass="2.0" length="${upper_length}"/>
  <xacro:arm_link name="${prefix}fore" mass="1.2" length="${fore_length}"/>
  <xacro:arm_joint name="${prefix}shoulder" parent="${prefix}base_link" child="${prefix}upper"
                   z="0.1" axis="0 0 1" effort="80"/>
  <xacro:arm_joint name="${prefix}elbow" parent="${prefix}upper" child="${prefix}fore"
                   z="${upper_length}" axis="0 1 0" effort="40"/>
  <link name="${prefix}tool0">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="$(arg tool_mass)"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.0005" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="${prefix}tool_mount" type="fixed">
    <parent link="${prefix}fore"/>
    <child link="${prefix}tool0"/>
    <origin xyz="0 0 ${fore_length}" rpy="0 0 0"/>
  </joint>
</robot>
