<?xml version="1.0"?>
<!-- test fixture: tree_mimic, generated -->
<robot name="mimic_grippers">
  <link name="base_link">
    <inertial><origin xyz="0.01933 0.01299 0.04846" rpy="0.1883 0.4078 -0.02959"/><mass value="0.3066"/><inertia ixx="0.00592" iyy="0.02025" izz="0.02011" ixy="-0.000161" ixz="-0.000447" iyz="-7.85e-05"/></inertial>
  </link>
  <link name="arm_link1">
    <inertial><origin xyz="-0.03451 0.04217 0.01838" rpy="0.4596 -0.1886 -0.07143"/><mass value="0.6325"/><inertia ixx="0.02391" iyy="0.02885" izz="0.0263" ixy="0.000127" ixz="-0.000355" iyz="-0.00179"/></inertial>
  </link>
  <joint name="arm_joint1" type="revolute">
    <parent link="base_link"/>
    <child link="arm_link1"/>
    <origin xyz="-0.05805 0.02822 -0.06616" rpy="-0.613 0.6018 0.7756"/>
    <axis xyz="-0.2565 -0.9263 0.6814"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="arm_link2">
    <inertial><origin xyz="-0.04181 -0.004163 0.04724" rpy="0.01461 -0.4529 0.1462"/><mass value="1.892"/><inertia ixx="0.02263" iyy="0.0224" izz="0.006069" ixy="0.000327" ixz="-0.000581" iyz="0.000323"/></inertial>
  </link>
  <joint name="arm_joint2" type="revolute">
    <parent link="arm_link1"/>
    <child link="arm_link2"/>
    <origin xyz="-0.05445 0.053 -0.01239" rpy="-0.5513 0.6821 -0.7652"/>
    <axis xyz="0.9133 0.1947 -1.262"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="arm_link3">
    <inertial><origin xyz="-0.02621 -0.0097 -0.003389" rpy="-0.1925 0.3963 0.204"/><mass value="0.5728"/><inertia ixx="0.0232" iyy="0.02796" izz="0.01307" ixy="0.000548" ixz="4.89e-05" iyz="-5.52e-05"/></inertial>
  </link>
  <joint name="arm_joint3" type="revolute">
    <parent link="arm_link2"/>
    <child link="arm_link3"/>
    <origin xyz="0.07112 -0.05641 0.1442" rpy="0.1594 0.5961 -0.6779"/>
    <axis xyz="-1.743 0.1768 -1.063"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="left_wrist_link1">
    <inertial><origin xyz="-0.005867 -0.001228 -0.03453" rpy="0.2406 -0.4815 0.2001"/><mass value="1.445"/><inertia ixx="0.02054" iyy="0.02234" izz="0.02491" ixy="0.00145" ixz="-0.00166" iyz="-0.00127"/></inertial>
  </link>
  <joint name="left_wrist_joint1" type="revolute">
    <parent link="arm_link3"/>
    <child link="left_wrist_link1"/>
    <origin xyz="0.04599 -0.1164 -0.09153" rpy="0.7929 0.7364 -0.5693"/>
    <axis xyz="-1.526 -1.181 -0.2825"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="left_wrist_link2">
    <inertial><origin xyz="0.0372 0.02192 0.04512" rpy="0.02065 0.2295 0.0509"/><mass value="0.6933"/><inertia ixx="0.02534" iyy="0.02285" izz="0.03414" ixy="-0.000454" ixz="0.00042" iyz="7e-05"/></inertial>
  </link>
  <joint name="left_wrist_joint2" type="revolute">
    <parent link="left_wrist_link1"/>
    <child link="left_wrist_link2"/>
    <origin xyz="0.008018 -0.04318 0.01288" rpy="-0.5405 -0.3159 -0.2522"/>
    <axis xyz="0.2642 1.078 -2.807"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="left_tip"/>
  <joint name="left_tip_joint" type="fixed">
    <parent link="left_wrist_link2"/>
    <child link="left_tip"/>
    <origin xyz="0.08055 0.1329 0.07605" rpy="-0.3741 -0.01314 0.5392"/>
  </joint>
  <link name="left_finger_a">
    <inertial><origin xyz="0.01693 0.03806 0.01352" rpy="-0.3784 0.2578 -0.3495"/><mass value="1.064"/><inertia ixx="0.0171" iyy="0.02396" izz="0.02971" ixy="0.000641" ixz="-0.000178" iyz="0.000607"/></inertial>
  </link>
  <joint name="left_finger_a_joint" type="prismatic">
    <parent link="left_tip"/>
    <child link="left_finger_a"/>
    <origin xyz="0.01584 0.07379 0.1153" rpy="0.7645 0.226 -0.7487"/>
    <axis xyz="-0.4689 1.227 1.143"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="left_finger_b">
    <inertial><origin xyz="0.008421 0.04087 -0.04465" rpy="0.3155 0.2358 -0.4673"/><mass value="1.213"/><inertia ixx="0.01542" iyy="0.01824" izz="0.01362" ixy="0.000571" ixz="-0.00046" iyz="-0.000512"/></inertial>
  </link>
  <joint name="left_finger_b_joint" type="prismatic">
    <parent link="left_tip"/>
    <child link="left_finger_b"/>
    <origin xyz="0.08481 0.1287 -0.06279" rpy="0.002475 -0.03506 0.008255"/>
    <axis xyz="1.291 -0.2488 -0.9769"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
    <mimic joint="left_finger_a_joint" multiplier="-1.5" offset="0.01"/>
  </joint>
  <link name="right_wrist_link1">
    <inertial><origin xyz="-0.041 -0.008089 0.04554" rpy="-0.4675 -0.3913 0.4758"/><mass value="1.782"/><inertia ixx="0.02129" iyy="0.01785" izz="0.02778" ixy="0.000586" ixz="0.00112" iyz="0.00109"/></inertial>
  </link>
  <joint name="right_wrist_joint1" type="revolute">
    <parent link="arm_link3"/>
    <child link="right_wrist_link1"/>
    <origin xyz="-0.008693 0.06878 0.0795" rpy="0.0177 -0.3184 0.378"/>
    <axis xyz="0.7837 0.5393 0.1376"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="right_wrist_link2">
    <inertial><origin xyz="-0.04826 -0.009853 0.0249" rpy="0.04616 -0.3726 0.1936"/><mass value="0.5109"/><inertia ixx="0.02362" iyy="0.02758" izz="0.03033" ixy="0.000824" ixz="0.000688" iyz="0.00108"/></inertial>
  </link>
  <joint name="right_wrist_joint2" type="revolute">
    <parent link="right_wrist_link1"/>
    <child link="right_wrist_link2"/>
    <origin xyz="0.1145 -0.05019 -0.1025" rpy="-0.7452 -0.3611 -0.6459"/>
    <axis xyz="0.5979 1.586 1.174"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="right_tip"/>
  <joint name="right_tip_joint" type="fixed">
    <parent link="right_wrist_link2"/>
    <child link="right_tip"/>
    <origin xyz="-0.1032 0.1179 -0.03043" rpy="0.4098 -0.466 -0.3186"/>
  </joint>
  <link name="right_finger_a">
    <inertial><origin xyz="-0.0005135 -0.02092 -0.0164" rpy="0.4274 -0.4181 -0.2594"/><mass value="1.951"/><inertia ixx="0.02908" iyy="0.01654" izz="0.02516" ixy="-0.00071" ixz="0.000422" iyz="0.000579"/></inertial>
  </link>
  <joint name="right_finger_a_joint" type="prismatic">
    <parent link="right_tip"/>
    <child link="right_finger_a"/>
    <origin xyz="-0.03749 -0.07853 0.06859" rpy="0.4245 0.1244 0.3629"/>
    <axis xyz="-0.585 0.9551 1.807"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
  </joint>
  <link name="right_finger_b">
    <inertial><origin xyz="-0.02903 0.00193 0.03937" rpy="0.3603 0.4217 -0.3408"/><mass value="0.8009"/><inertia ixx="0.01719" iyy="0.0163" izz="0.0181" ixy="0.00114" ixz="6.29e-05" iyz="0.0011"/></inertial>
  </link>
  <joint name="right_finger_b_joint" type="prismatic">
    <parent link="right_tip"/>
    <child link="right_finger_b"/>
    <origin xyz="0.06303 -0.05879 0.01262" rpy="-0.2441 0.7463 0.3334"/>
    <axis xyz="-0.8472 0.476 -0.884"/>
    <limit effort="50" velocity="2" lower="-2" upper="2"/>
    <mimic joint="right_finger_a_joint" multiplier="-1.5" offset="0.01"/>
  </joint>
</robot>
