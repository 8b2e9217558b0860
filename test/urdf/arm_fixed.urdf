<?xml version="1.0" encoding="utf-8"?>
<!-- Test arm for test_urdf.py: fixed joints before, between and after the movable joints,
     inertial origins with non-zero rpy, a joint without <axis> (URDF default 1 0 0),
     non-Z axes (negative, oblique), a continuous joint, effort limits, damping/friction,
     mass beyond the tip (camera hanging on tool0), a heavy fixed base and unknown tags. -->
<robot name="arm_fixed" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <link name="world"/>
  <joint name="world_to_base" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.3 -0.2 0.5" rpy="0.1 -0.2 0.3"/>
  </joint>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="25.0"/>
      <inertia ixx="1.0" iyy="1.0" izz="1.5" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><geometry><cylinder radius="0.1" length="0.1"/></geometry></visual>
  </link>
  <link name="pedestal">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="base_to_pedestal" type="fixed">
    <parent link="base_link"/>
    <child link="pedestal"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.4"/>
  </joint>
  <joint name="shoulder_pan" type="revolute">
    <parent link="pedestal"/>
    <child link="link1"/>
    <origin xyz="0.01 0.02 0.2" rpy="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit effort="150" lower="-3" upper="3" velocity="2"/>
    <dynamics damping="0.7" friction="1.5"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.02 -0.01 0.1" rpy="0.3 0.5 -0.4"/>
      <mass value="4.0"/>
      <inertia ixx="0.05" iyy="0.04" izz="0.03" ixy="0.002" ixz="-0.001" iyz="0.003"/>
    </inertial>
  </link>
  <joint name="link1_to_bracket" type="fixed">
    <parent link="link1"/>
    <child link="bracket"/>
    <origin xyz="0.05 0 0.15" rpy="0.2 0.1 0"/>
  </joint>
  <link name="bracket">
    <inertial>
      <origin xyz="0 0.01 0.02" rpy="-0.2 0 0.6"/>
      <mass value="0.8"/>
      <inertia ixx="0.004" iyy="0.005" izz="0.003" ixy="0" ixz="0.0005" iyz="0"/>
    </inertial>
  </link>
  <!-- no <axis>: the URDF default is 1 0 0 -->
  <joint name="shoulder_lift" type="revolute">
    <parent link="bracket"/>
    <child link="link2"/>
    <origin xyz="0 0.03 0.05" rpy="0 -0.3 0"/>
    <limit effort="120" lower="-2" upper="2" velocity="2"/>
    <dynamics damping="0.4"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.2 0.01 0.0" rpy="0 1.5707963267948966 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.08" iyy="0.09" izz="0.01" ixy="0" ixz="0" iyz="0.001"/>
    </inertial>
  </link>
  <joint name="elbow" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4 0 0.02" rpy="0.5 0 -0.1"/>
    <axis xyz="0 -1 0"/>
    <dynamics friction="0.9"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.15 0 0.01" rpy="0.1 0.2 0.3"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" iyy="0.03" izz="0.03" ixy="0.001" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.3 0.01 0" rpy="0 0 0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit effort="30" lower="-3" upper="3" velocity="3"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0.01 0.02 0.03" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.002" iyy="0.002" izz="0.001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link4"/>
    <child link="flange"/>
    <origin xyz="0.05 0 0.02" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="flange">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" iyy="0.0004" izz="0.0006" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0.01 0.08" rpy="0.1 0 0.2"/>
  </joint>
  <link name="tool0">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0.4 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003" iyy="0.0002" izz="0.0001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="camera_joint" type="fixed">
    <parent link="tool0"/>
    <child link="camera"/>
    <origin xyz="0.04 0.03 -0.02" rpy="0 0.3 1.0"/>
  </joint>
  <link name="camera">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0002" iyy="0.0001" izz="0.0002" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <gazebo reference="link1"><material>Gazebo/Orange</material></gazebo>
  <ros2_control name="arm" type="system"><hardware><plugin>mock_components/GenericSystem</plugin></hardware></ros2_control>
</robot>
