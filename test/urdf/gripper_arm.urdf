<?xml version="1.0"?>
<!-- Test arm for test_urdf.py: a prismatic joint on the chain, a hand with an off-chain finger
     branch (prismatic left finger, right finger mimicking it, a revolute thumb with a link
     beyond it), a tcp frame on a fixed joint, a sensor on the base (ignored). -->
<robot name="gripper_arm">
  <link name="base">
    <inertial>
      <mass value="10.0"/>
      <inertia ixx="0.5" iyy="0.5" izz="0.5" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="base_sensor">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="base_sensor_joint" type="fixed">
    <parent link="base"/>
    <child link="base_sensor"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="turret" type="revolute">
    <parent link="base"/>
    <child link="column"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="80" lower="-3" upper="3" velocity="1"/>
  </joint>
  <link name="column">
    <inertial>
      <origin xyz="0.01 0 0.3" rpy="0.2 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.2" iyy="0.2" izz="0.02" ixy="0" ixz="0.001" iyz="0"/>
    </inertial>
  </link>
  <joint name="lift" type="prismatic">
    <parent link="column"/>
    <child link="carriage"/>
    <origin xyz="0.05 0 0.2" rpy="0 0.1 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="400" lower="0" upper="0.6" velocity="0.5"/>
    <dynamics damping="20" friction="5"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0.02 0.01 0" rpy="0 0 0.3"/>
      <mass value="2.5"/>
      <inertia ixx="0.01" iyy="0.02" izz="0.015" ixy="0.001" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="reach" type="prismatic">
    <parent link="carriage"/>
    <child link="arm"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="200" lower="0" upper="0.5" velocity="0.5"/>
  </joint>
  <link name="arm">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0.2 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.002" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="arm"/>
    <child link="hand"/>
    <origin xyz="0.4 0 0" rpy="0.3 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" lower="-2" upper="2" velocity="2"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0008" iyy="0.0006" izz="0.0006" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="tcp_joint" type="fixed">
    <parent link="hand"/>
    <child link="tcp"/>
    <origin xyz="0.12 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="tcp"/>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="hand"/>
    <child link="finger_left"/>
    <origin xyz="0.06 0.02 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="10" lower="0" upper="0.04" velocity="0.1"/>
  </joint>
  <link name="finger_left">
    <inertial>
      <origin xyz="0.02 0 0" rpy="0 0 0.2"/>
      <mass value="0.1"/>
      <inertia ixx="0.00002" iyy="0.00003" izz="0.00003" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="hand"/>
    <child link="finger_right"/>
    <origin xyz="0.06 -0.02 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="10" lower="-0.04" upper="0" velocity="0.1"/>
    <mimic joint="finger_left_joint" multiplier="-1" offset="0"/>
  </joint>
  <link name="finger_right">
    <inertial>
      <origin xyz="0.02 0 0" rpy="0 0 -0.2"/>
      <mass value="0.1"/>
      <inertia ixx="0.00002" iyy="0.00003" izz="0.00003" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="thumb_joint" type="revolute">
    <parent link="hand"/>
    <child link="thumb"/>
    <origin xyz="0.04 0 0.03" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="5" lower="-1" upper="1" velocity="1"/>
  </joint>
  <link name="thumb">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0.1 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00004" iyy="0.00004" izz="0.00001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="thumb_tip_joint" type="fixed">
    <parent link="thumb"/>
    <child link="thumb_tip"/>
    <origin xyz="0 0 0.06" rpy="0 0.5 0"/>
  </joint>
  <link name="thumb_tip">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000005" iyy="0.000005" izz="0.000002" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
