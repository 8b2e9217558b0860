<?xml version="1.0"?>
<!-- test fixture: tree_continuous, generated -->
<robot name="continuous_y">
  <link name="base_link">
    <inertial><origin xyz="-0.02514 0.02693 -0.03313" rpy="0.4083 -0.2996 0.2071"/><mass value="0.7866"/><inertia ixx="0.01567" iyy="0.01062" izz="0.01034" ixy="-0.00048" ixz="0.000478" iyz="1.41e-06"/></inertial>
  </link>
  <link name="trunk">
    <inertial><origin xyz="-0.0007558 -0.01615 0.04429" rpy="0.1331 -0.3526 0.06099"/><mass value="0.6041"/><inertia ixx="0.02186" iyy="0.02533" izz="0.0147" ixy="0.000785" ixz="-0.000226" iyz="-0.000835"/></inertial>
  </link>
  <joint name="spin" type="continuous">
    <parent link="base_link"/>
    <child link="trunk"/>
    <origin xyz="0.007309 0.0511 -0.0156" rpy="-0.7664 -0.737 0.487"/>
    <axis xyz="0.16 0.5764 -0.2427"/>
  </joint>
  <link name="mount">
    <inertial><origin xyz="-0.01563 0.04623 0.04579" rpy="0.2264 0.379 0.368"/><mass value="0.8482"/><inertia ixx="0.03099" iyy="0.02193" izz="0.02841" ixy="-0.000292" ixz="-0.000483" iyz="-0.00143"/></inertial>
  </link>
  <joint name="mount_fixed" type="fixed">
    <parent link="trunk"/>
    <child link="mount"/>
    <origin xyz="-3.67e-05 0.02977 0.1104" rpy="0.4917 0.467 -0.1672"/>
  </joint>
  <link name="a_link1">
    <inertial><origin xyz="0.01073 -0.01892 -0.02722" rpy="0.4557 -0.129 0.05472"/><mass value="1.879"/><inertia ixx="0.01168" iyy="0.01596" izz="0.01491" ixy="-0.000727" ixz="-0.000843" iyz="-0.000972"/></inertial>
  </link>
  <joint name="a_joint1" type="continuous">
    <parent link="mount"/>
    <child link="a_link1"/>
    <origin xyz="-0.01308 0.07725 -0.05433" rpy="-0.1016 -0.2735 0.3518"/>
    <axis xyz="0.6325 0.3147 0.7"/>
  </joint>
  <link name="a_link2">
    <inertial><origin xyz="0.006902 -0.02027 -0.02356" rpy="-0.4247 0.125 -0.281"/><mass value="1.139"/><inertia ixx="0.01142" iyy="0.005787" izz="0.009724" ixy="0.00038" ixz="-0.000196" iyz="5.61e-05"/></inertial>
  </link>
  <joint name="a_joint2" type="revolute">
    <parent link="a_link1"/>
    <child link="a_link2"/>
    <origin xyz="0.08627 0.04938 -0.04609" rpy="0.7762 0.5807 -0.6187"/>
    <axis xyz="2.207 0.5616 -1.626"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="a_link3">
    <inertial><origin xyz="0.008699 -0.01068 -0.01553" rpy="0.01984 0.08489 0.06094"/><mass value="1.342"/><inertia ixx="0.03408" iyy="0.02971" izz="0.03317" ixy="-0.00144" ixz="-0.00287" iyz="0.00213"/></inertial>
  </link>
  <joint name="a_joint3" type="prismatic">
    <parent link="a_link2"/>
    <child link="a_link3"/>
    <origin xyz="-0.1138 0.08656 0.06729" rpy="-0.7857 -0.2431 0.7033"/>
    <axis xyz="-1.776 0.785 0.5504"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="a_tip"/>
  <joint name="a_tip_joint" type="fixed">
    <parent link="a_link3"/>
    <child link="a_tip"/>
    <origin xyz="-0.09873 -0.05661 0.1327" rpy="-0.6933 -0.07966 0.3052"/>
  </joint>
  <link name="b_link1">
    <inertial><origin xyz="0.0005531 -0.01593 0.02855" rpy="0.06922 -0.2134 0.4555"/><mass value="1.845"/><inertia ixx="0.02431" iyy="0.01702" izz="0.01756" ixy="0.000893" ixz="-0.000465" iyz="0.000659"/></inertial>
  </link>
  <joint name="b_joint1" type="revolute">
    <parent link="mount"/>
    <child link="b_link1"/>
    <origin xyz="-0.03905 0.1256 -0.123" rpy="0.5132 -0.2808 0.4128"/>
    <axis xyz="-0.6764 0.3865 0.4742"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="b_link2">
    <inertial><origin xyz="-0.02916 0.04796 -0.00672" rpy="0.4567 -0.4027 -0.2143"/><mass value="1.43"/><inertia ixx="0.02244" iyy="0.01975" izz="0.03407" ixy="0.000731" ixz="-0.000707" iyz="0.000557"/></inertial>
  </link>
  <joint name="b_joint2" type="continuous">
    <parent link="b_link1"/>
    <child link="b_link2"/>
    <origin xyz="-0.1267 0.07756 0.1203" rpy="-0.1946 -0.4401 0.05261"/>
    <axis xyz="-1.249 0.9981 -1.361"/>
  </joint>
  <link name="b_tip"/>
  <joint name="b_tip_joint" type="fixed">
    <parent link="b_link2"/>
    <child link="b_tip"/>
    <origin xyz="-0.05697 0.0999 0.1316" rpy="0.6984 0.5913 -0.6405"/>
  </joint>
  <link name="c_link1">
    <inertial><origin xyz="0.01587 0.03456 0.02281" rpy="0.2081 -0.09239 0.4261"/><mass value="1.926"/><inertia ixx="0.03507" iyy="0.01982" izz="0.02276" ixy="-0.000133" ixz="0.000298" iyz="-0.00049"/></inertial>
  </link>
  <joint name="c_joint1" type="continuous">
    <parent link="mount"/>
    <child link="c_link1"/>
    <origin xyz="0.05873 0.01152 -0.09109" rpy="0.3712 -0.623 -0.4599"/>
  </joint>
  <link name="c_tip"/>
  <joint name="c_tip_joint" type="fixed">
    <parent link="c_link1"/>
    <child link="c_tip"/>
    <origin xyz="0.106 0.1029 0.06604" rpy="0.6478 -0.5971 0.6072"/>
  </joint>
</robot>
