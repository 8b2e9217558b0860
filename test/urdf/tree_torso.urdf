<?xml version="1.0"?>
<!-- test fixture: tree_torso, generated -->
<robot name="two_arm_torso">
  <link name="base_link">
    <inertial><origin xyz="-0.04136 0.02425 0.03204" rpy="0.2122 -0.09007 0.443"/><mass value="0.8615"/><inertia ixx="0.02346" iyy="0.02041" izz="0.02164" ixy="0.000239" ixz="0.000259" iyz="0.00139"/></inertial>
  </link>
  <link name="torso">
    <inertial><origin xyz="0.01426 -0.006076 0.02158" rpy="-0.1286 -0.4458 0.2157"/><mass value="0.3526"/><inertia ixx="0.01558" iyy="0.01919" izz="0.02929" ixy="-0.000184" ixz="-0.000133" iyz="-0.000355"/></inertial>
  </link>
  <joint name="torso_lift" type="prismatic">
    <parent link="base_link"/>
    <child link="torso"/>
    <origin xyz="0.06991 -0.1254 -0.01036" rpy="-0.07167 0.6638 0.1564"/>
    <axis xyz="0 0 1"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="left_link1">
    <inertial><origin xyz="0.03208 -0.03083 -0.02351" rpy="-0.2974 0.3029 0.001979"/><mass value="0.8227"/><inertia ixx="0.0229" iyy="0.03293" izz="0.02568" ixy="-0.000975" ixz="-0.000892" iyz="-0.00111"/></inertial>
  </link>
  <joint name="left_joint1" type="revolute">
    <parent link="torso"/>
    <child link="left_link1"/>
    <origin xyz="-0.0875 0.1217 0.09456" rpy="-0.303 -0.2677 -0.6362"/>
    <axis xyz="0.5386 1.667 -0.7007"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="left_link2">
    <inertial><origin xyz="0.02895 -0.01749 0.03501" rpy="0.3533 0.09003 0.3764"/><mass value="1.469"/><inertia ixx="0.02367" iyy="0.0129" izz="0.02382" ixy="-0.000623" ixz="0.000414" iyz="-0.000647"/></inertial>
  </link>
  <joint name="left_joint2" type="revolute">
    <parent link="left_link1"/>
    <child link="left_link2"/>
    <origin xyz="0.04308 -0.04722 -0.06523" rpy="0.4491 -0.5733 0.3689"/>
    <axis xyz="0.3314 -0.3271 0.5396"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="left_link3">
    <inertial><origin xyz="0.01634 0.02099 -0.03865" rpy="-0.416 0.3875 0.3311"/><mass value="1.145"/><inertia ixx="0.02956" iyy="0.02139" izz="0.0205" ixy="0.00116" ixz="0.000971" iyz="0.000303"/></inertial>
  </link>
  <joint name="left_joint3" type="revolute">
    <parent link="left_link2"/>
    <child link="left_link3"/>
    <origin xyz="-0.01585 -0.08218 -0.1232" rpy="0.4225 -0.3012 0.1818"/>
    <axis xyz="-0.1543 -0.2635 -0.8944"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="left_link4">
    <inertial><origin xyz="0.02054 0.01888 0.01008" rpy="-0.2162 -0.1036 -0.1485"/><mass value="0.8013"/><inertia ixx="0.01603" iyy="0.01765" izz="0.02451" ixy="0.000463" ixz="0.000586" iyz="6.48e-05"/></inertial>
  </link>
  <joint name="left_joint4" type="revolute">
    <parent link="left_link3"/>
    <child link="left_link4"/>
    <origin xyz="-0.03891 -0.0205 -0.05027" rpy="-0.6806 -0.3554 0.2527"/>
    <axis xyz="1.713 0.03182 0.115"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="left_link5">
    <inertial><origin xyz="-0.007618 -0.002696 -0.004331" rpy="0.04335 -0.4769 0.07917"/><mass value="0.9466"/><inertia ixx="0.01043" iyy="0.0135" izz="0.01554" ixy="7.46e-05" ixz="0.000614" iyz="0.000471"/></inertial>
  </link>
  <joint name="left_joint5" type="revolute">
    <parent link="left_link4"/>
    <child link="left_link5"/>
    <origin xyz="-0.07899 -0.1029 -0.1249" rpy="0.7722 0.5745 0.2099"/>
    <axis xyz="-0.5734 -0.003397 0.1075"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="left_link6">
    <inertial><origin xyz="-0.0321 0.02078 -0.0345" rpy="-0.0719 -0.1607 0.4263"/><mass value="0.4963"/><inertia ixx="0.02482" iyy="0.03166" izz="0.01875" ixy="-0.000395" ixz="-0.000903" iyz="-0.00112"/></inertial>
  </link>
  <joint name="left_joint6" type="revolute">
    <parent link="left_link5"/>
    <child link="left_link6"/>
    <origin xyz="0.1197 -0.03612 -0.04336" rpy="0.0486 0.6738 0.6154"/>
    <axis xyz="-0.2462 -0.9299 0.1773"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="left_link7">
    <inertial><origin xyz="0.01519 -0.02939 -0.008282" rpy="0.2768 -0.1731 -0.12"/><mass value="1.369"/><inertia ixx="0.02532" iyy="0.02903" izz="0.02595" ixy="0.000386" ixz="0.000457" iyz="0.00108"/></inertial>
  </link>
  <joint name="left_joint7" type="revolute">
    <parent link="left_link6"/>
    <child link="left_link7"/>
    <origin xyz="-0.033 -0.132 -0.009237" rpy="0.5821 -0.3553 0.6906"/>
    <axis xyz="2.174 0.4116 -2.677"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="left_tool"/>
  <joint name="left_tool_joint" type="fixed">
    <parent link="left_link7"/>
    <child link="left_tool"/>
    <origin xyz="-0.1033 -0.1085 -0.04243" rpy="0.319 -0.3877 -0.3393"/>
  </joint>
  <link name="right_link1">
    <inertial><origin xyz="0.006823 -0.03559 0.03664" rpy="0.3468 0.213 -0.1928"/><mass value="0.338"/><inertia ixx="0.004605" iyy="0.01245" izz="0.0124" ixy="0.000241" ixz="0.000293" iyz="-0.00018"/></inertial>
  </link>
  <joint name="right_joint1" type="revolute">
    <parent link="torso"/>
    <child link="right_link1"/>
    <origin xyz="0.02344 0.04316 0.1374" rpy="-0.6196 0.6946 -0.1871"/>
    <axis xyz="0.3836 -0.9783 -0.3515"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="right_link2">
    <inertial><origin xyz="0.04547 0.00806 0.03699" rpy="0.411 0.3374 0.009517"/><mass value="0.9378"/><inertia ixx="0.009085" iyy="0.02621" izz="0.02274" ixy="0.000507" ixz="0.000422" iyz="-0.000389"/></inertial>
  </link>
  <joint name="right_joint2" type="revolute">
    <parent link="right_link1"/>
    <child link="right_link2"/>
    <origin xyz="-0.1215 -0.1293 0.05212" rpy="0.01505 -0.4172 -0.7236"/>
    <axis xyz="-0.5853 -0.06627 -0.8785"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="right_link3">
    <inertial><origin xyz="0.01127 -0.02984 0.03288" rpy="0.4516 -0.218 0.2651"/><mass value="1.311"/><inertia ixx="0.0216" iyy="0.031" izz="0.01774" ixy="0.000599" ixz="0.000683" iyz="0.000761"/></inertial>
  </link>
  <joint name="right_joint3" type="revolute">
    <parent link="right_link2"/>
    <child link="right_link3"/>
    <origin xyz="-0.07367 0.137 0.0731" rpy="-0.6414 0.2057 0.5736"/>
    <axis xyz="0.5448 -0.533 -0.2966"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="right_link4">
    <inertial><origin xyz="0.0457 0.006706 -0.03721" rpy="0.07681 0.06866 0.01182"/><mass value="0.8264"/><inertia ixx="0.01484" iyy="0.02357" izz="0.01733" ixy="-0.000397" ixz="-0.000545" iyz="3.94e-05"/></inertial>
  </link>
  <joint name="right_joint4" type="revolute">
    <parent link="right_link3"/>
    <child link="right_link4"/>
    <origin xyz="0.009559 0.05031 -0.1143" rpy="0.5704 -0.3106 0.3332"/>
    <axis xyz="1.066 0.5868 -0.7647"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="right_link5">
    <inertial><origin xyz="0.01646 -0.03599 -0.04547" rpy="-0.0532 0.434 0.172"/><mass value="1.736"/><inertia ixx="0.02018" iyy="0.03448" izz="0.02562" ixy="-0.0011" ixz="-0.00103" iyz="-1.04e-05"/></inertial>
  </link>
  <joint name="right_joint5" type="revolute">
    <parent link="right_link4"/>
    <child link="right_link5"/>
    <origin xyz="-0.09898 -0.04177 -0.1414" rpy="0.2417 -0.4732 -0.6994"/>
    <axis xyz="0.2353 -2.209 -0.7244"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="right_link6">
    <inertial><origin xyz="0.04255 -0.006187 -0.01158" rpy="0.2598 -0.2969 -0.3904"/><mass value="0.6828"/><inertia ixx="0.0107" iyy="0.01859" izz="0.02063" ixy="-0.000207" ixz="2.88e-05" iyz="0.000266"/></inertial>
  </link>
  <joint name="right_joint6" type="revolute">
    <parent link="right_link5"/>
    <child link="right_link6"/>
    <origin xyz="-0.06834 -0.05976 0.1062" rpy="0.2807 0.2642 -0.6599"/>
    <axis xyz="-0.4149 -0.789 -0.3831"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="right_link7">
    <inertial><origin xyz="0.00112 0.02649 -0.04566" rpy="0.2341 0.3508 0.09249"/><mass value="1.933"/><inertia ixx="0.03081" iyy="0.02288" izz="0.02759" ixy="-0.000128" ixz="0.00122" iyz="-0.000545"/></inertial>
  </link>
  <joint name="right_joint7" type="revolute">
    <parent link="right_link6"/>
    <child link="right_link7"/>
    <origin xyz="0.05678 0.05551 -0.121" rpy="-0.3816 -0.1067 0.2236"/>
    <axis xyz="0.8763 0.3882 -0.6122"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="right_tool"/>
  <joint name="right_tool_joint" type="fixed">
    <parent link="right_link7"/>
    <child link="right_tool"/>
    <origin xyz="-0.04346 0.07364 0.1294" rpy="0.4451 -0.1117 0.3626"/>
  </joint>
  <link name="head">
    <inertial><origin xyz="-0.04183 -0.01737 -0.04403" rpy="0.2506 -0.3147 -0.2135"/><mass value="1.593"/><inertia ixx="0.03343" iyy="0.02395" izz="0.02043" ixy="-0.000638" ixz="0.000269" iyz="0.000524"/></inertial>
  </link>
  <joint name="head_pan" type="revolute">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="-0.02999 0.03347 0.06205" rpy="-0.6587 0.2263 0.03244"/>
    <axis xyz="-0.262 2.602 -0.4636"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
</robot>
