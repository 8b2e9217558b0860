<?xml version="1.0"?>
<!-- xacro_arm/arm.urdf.xacro expanded by hand with prefix:=left_ tool_mass:=0.7
     (rod inertias m (3 r^2 + l^2) / 12 and m r^2 / 2 with r = 0.04 m; fore length
     0.75 * 0.4 = 0.3 m). -->
<robot name="xacro_arm">
  <link name="left_base_link"/>
  <link name="left_upper">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.027466666666666667" iyy="0.027466666666666667" izz="0.0016"
               ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="left_fore">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00948" iyy="0.00948" izz="0.00096" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="left_shoulder" type="revolute">
    <parent link="left_base_link"/>
    <child link="left_upper"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="80" lower="-2.9" upper="2.9" velocity="2.0"/>
    <dynamics damping="0.3" friction="0.8"/>
  </joint>
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper"/>
    <child link="left_fore"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="40" lower="-2.9" upper="2.9" velocity="2.0"/>
    <dynamics damping="0.3" friction="0.8"/>
  </joint>
  <link name="left_tool0">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.0005" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="left_tool_mount" type="fixed">
    <parent link="left_fore"/>
    <child link="left_tool0"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
  </joint>
</robot>
