<?xml version="1.0"?>
<!-- Macros of arm.urdf.xacro: a uniform rod link along its z axis, and a revolute joint. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="rod_radius" value="0.04"/>
  <xacro:macro name="arm_link" params="name mass length">
    <link name="${name}">
      <inertial>
        <origin xyz="0 0 ${length / 2}" rpy="0 0 0"/>
        <mass value="${mass}"/>
        <inertia ixx="${mass * (3 * rod_radius**2 + length**2) / 12}"
                 iyy="${mass * (3 * rod_radius**2 + length**2) / 12}"
                 izz="${mass * rod_radius**2 / 2}" ixy="0" ixz="0" iyz="0"/>
      </inertial>
    </link>
  </xacro:macro>
  <xacro:macro name="arm_joint" params="name parent child z axis effort">
    <joint name="${name}" type="revolute">
      <parent link="${parent}"/>
      <child link="${child}"/>
      <origin xyz="0 0 ${z}" rpy="0 0 0"/>
      <axis xyz="${axis}"/>
      <limit effort="${effort}" lower="-2.9" upper="2.9" velocity="2.0"/>
      <dynamics damping="0.3" friction="0.8"/>
    </joint>
  </xacro:macro>
</robot>
