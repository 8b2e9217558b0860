<?xml version="1.0"?>
<!-- test fixture: tree_hand, generated -->
<robot name="four_finger_hand">
  <link name="base_link">
    <inertial><origin xyz="-0.03359 -0.01662 -0.008166" rpy="0.2883 -0.1486 0.2524"/><mass value="1.251"/><inertia ixx="0.02267" iyy="0.02715" izz="0.01708" ixy="-9.91e-05" ixz="0.00112" iyz="0.000584"/></inertial>
  </link>
  <link name="palm">
    <inertial><origin xyz="-0.008343 0.01101 -0.01701" rpy="-0.3175 -0.4994 -0.04323"/><mass value="1.447"/><inertia ixx="0.03832" iyy="0.02116" izz="0.02254" ixy="-8.75e-05" ixz="0.000452" iyz="0.000391"/></inertial>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="base_link"/>
    <child link="palm"/>
    <origin xyz="-0.00135 0.1267 -0.02017" rpy="0.03676 0.0814 0.06971"/>
    <axis xyz="0.6987 0.2776 -0.625"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger0_link1">
    <inertial><origin xyz="-0.01821 -0.01811 -0.01956" rpy="0.4105 -0.2492 -0.1793"/><mass value="1.206"/><inertia ixx="0.01575" iyy="0.01317" izz="0.01615" ixy="-0.000602" ixz="0.000256" iyz="0.000577"/></inertial>
  </link>
  <joint name="finger0_joint1" type="revolute">
    <parent link="palm"/>
    <child link="finger0_link1"/>
    <origin xyz="0.046 0.02423 -0.1074" rpy="-0.4224 -0.2047 0.3746"/>
    <axis xyz="0.9905 0.7154 -0.4855"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger0_link2">
    <inertial><origin xyz="-0.009245 -0.002659 -0.03284" rpy="-0.3373 -0.2125 -0.191"/><mass value="0.4064"/><inertia ixx="0.01332" iyy="0.02723" izz="0.025" ixy="0.000945" ixz="-0.000605" iyz="0.000788"/></inertial>
  </link>
  <joint name="finger0_joint2" type="revolute">
    <parent link="finger0_link1"/>
    <child link="finger0_link2"/>
    <origin xyz="0.03107 -0.0114 -0.04955" rpy="-0.4376 0.4143 -0.4693"/>
    <axis xyz="1.718 -0.0839 -0.701"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger0_link3">
    <inertial><origin xyz="-0.04346 0.02586 -0.000413" rpy="0.1402 0.3949 -0.05635"/><mass value="0.656"/><inertia ixx="0.01596" iyy="0.01892" izz="0.02525" ixy="0.000669" ixz="0.000799" iyz="-0.000894"/></inertial>
  </link>
  <joint name="finger0_joint3" type="revolute">
    <parent link="finger0_link2"/>
    <child link="finger0_link3"/>
    <origin xyz="-0.05969 0.07153 0.09023" rpy="-0.4059 0.3813 0.5387"/>
    <axis xyz="-0.4101 1.357 1.285"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger0_tip"/>
  <joint name="finger0_tip_joint" type="fixed">
    <parent link="finger0_link3"/>
    <child link="finger0_tip"/>
    <origin xyz="-0.03883 -0.03492 0.0472" rpy="-0.4798 -0.6812 -0.7691"/>
  </joint>
  <link name="finger1_link1">
    <inertial><origin xyz="-0.04046 -0.03078 -0.02763" rpy="0.02636 -0.1453 -0.08434"/><mass value="0.3102"/><inertia ixx="0.02285" iyy="0.02281" izz="0.02709" ixy="-0.000944" ixz="0.000539" iyz="9.1e-05"/></inertial>
  </link>
  <joint name="finger1_joint1" type="revolute">
    <parent link="palm"/>
    <child link="finger1_link1"/>
    <origin xyz="-0.0795 -0.1364 0.007017" rpy="0.1778 -0.3688 -0.07092"/>
    <axis xyz="-1.96 -0.4455 1.723"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger1_link2">
    <inertial><origin xyz="-0.04194 0.04931 0.0352" rpy="0.3788 0.2402 -0.3322"/><mass value="0.57"/><inertia ixx="0.02299" iyy="0.0156" izz="0.02677" ixy="0.00107" ixz="0.000484" iyz="-0.000649"/></inertial>
  </link>
  <joint name="finger1_joint2" type="revolute">
    <parent link="finger1_link1"/>
    <child link="finger1_link2"/>
    <origin xyz="-0.04811 0.1457 0.1241" rpy="0.2303 -0.1112 -0.714"/>
    <axis xyz="0.07588 -0.9847 0.1224"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger1_link3">
    <inertial><origin xyz="-0.04335 0.01589 -0.03954" rpy="-0.01365 -0.2833 0.06993"/><mass value="1.858"/><inertia ixx="0.02765" iyy="0.02242" izz="0.02423" ixy="-4.42e-06" ixz="-9.7e-05" iyz="-0.001"/></inertial>
  </link>
  <joint name="finger1_joint3" type="revolute">
    <parent link="finger1_link2"/>
    <child link="finger1_link3"/>
    <origin xyz="0.1096 0.0976 0.0414" rpy="-0.4318 0.2811 0.02956"/>
    <axis xyz="0.3938 1.638 -1.74"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger1_tip"/>
  <joint name="finger1_tip_joint" type="fixed">
    <parent link="finger1_link3"/>
    <child link="finger1_tip"/>
    <origin xyz="-0.1308 -0.1478 0.03585" rpy="0.4341 0.6164 0.3716"/>
  </joint>
  <link name="finger2_link1">
    <inertial><origin xyz="0.02079 -0.01006 -0.02392" rpy="-0.1056 0.2963 -0.2097"/><mass value="1.836"/><inertia ixx="0.02914" iyy="0.03132" izz="0.03009" ixy="0.000266" ixz="-0.00156" iyz="-0.00262"/></inertial>
  </link>
  <joint name="finger2_joint1" type="revolute">
    <parent link="palm"/>
    <child link="finger2_link1"/>
    <origin xyz="0.00503 -0.08519 -0.08563" rpy="-0.06984 0.4057 0.5319"/>
    <axis xyz="1.804 0.7828 0.2122"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger2_link2">
    <inertial><origin xyz="-0.004183 0.01755 -0.04395" rpy="-0.06939 -0.4973 -0.4813"/><mass value="1.729"/><inertia ixx="0.01696" iyy="0.01514" izz="0.02527" ixy="-0.00028" ixz="-0.000215" iyz="0.000389"/></inertial>
  </link>
  <joint name="finger2_joint2" type="revolute">
    <parent link="finger2_link1"/>
    <child link="finger2_link2"/>
    <origin xyz="-0.02027 0.01895 -0.1391" rpy="0.1957 0.4751 0.7698"/>
    <axis xyz="0.2016 0.4301 -0.4793"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger2_link3">
    <inertial><origin xyz="-0.02086 -0.008912 0.01794" rpy="-0.3143 -0.4104 -0.2559"/><mass value="1.426"/><inertia ixx="0.03252" iyy="0.02744" izz="0.02526" ixy="0.000193" ixz="-0.0013" iyz="0.00195"/></inertial>
  </link>
  <joint name="finger2_joint3" type="revolute">
    <parent link="finger2_link2"/>
    <child link="finger2_link3"/>
    <origin xyz="0.05668 0.1277 -0.1297" rpy="-0.3117 -0.7936 0.1574"/>
    <axis xyz="1.172 0.9496 -1.024"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger2_tip"/>
  <joint name="finger2_tip_joint" type="fixed">
    <parent link="finger2_link3"/>
    <child link="finger2_tip"/>
    <origin xyz="0.04132 0.05928 0.1442" rpy="0.4396 -0.1904 0.08611"/>
  </joint>
  <link name="finger3_link1">
    <inertial><origin xyz="-0.01236 -0.0431 0.04118" rpy="0.1231 -0.05134 -0.3854"/><mass value="0.7275"/><inertia ixx="0.01492" iyy="0.01168" izz="0.01895" ixy="0.000287" ixz="-0.000386" iyz="0.000259"/></inertial>
  </link>
  <joint name="finger3_joint1" type="revolute">
    <parent link="palm"/>
    <child link="finger3_link1"/>
    <origin xyz="0.04709 0.1465 0.05233" rpy="0.4118 0.5589 0.6338"/>
    <axis xyz="-0.5352 -0.5609 1.235"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger3_link2">
    <inertial><origin xyz="-0.02368 0.0163 -0.03914" rpy="0.2484 0.03104 0.4507"/><mass value="1.258"/><inertia ixx="0.0202" iyy="0.02139" izz="0.008163" ixy="-2e-06" ixz="0.00045" iyz="0.000544"/></inertial>
  </link>
  <joint name="finger3_joint2" type="revolute">
    <parent link="finger3_link1"/>
    <child link="finger3_link2"/>
    <origin xyz="-0.1461 0.1193 -0.1234" rpy="-0.5933 0.2436 -0.5518"/>
    <axis xyz="0.1847 1.367 1.302"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger3_link3">
    <inertial><origin xyz="0.01486 -0.01206 -0.01091" rpy="-0.3619 0.1276 -0.1607"/><mass value="1.955"/><inertia ixx="0.01781" iyy="0.02056" izz="0.02609" ixy="-0.000408" ixz="0.000636" iyz="0.000355"/></inertial>
  </link>
  <joint name="finger3_joint3" type="revolute">
    <parent link="finger3_link2"/>
    <child link="finger3_link3"/>
    <origin xyz="0.06545 0.1342 0.1036" rpy="0.5808 0.5694 -0.1603"/>
    <axis xyz="0.5794 1.99 0.5779"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="finger3_tip"/>
  <joint name="finger3_tip_joint" type="fixed">
    <parent link="finger3_link3"/>
    <child link="finger3_tip"/>
    <origin xyz="-0.05949 0.1267 0.05916" rpy="-0.06651 0.5834 0.4876"/>
  </joint>
</robot>
