<?xml version="1.0"?>
<!-- ABB YuMi (IRB 14000), kinematics only: dmgplan's bundled model. Joint origins, axes and limits
     are the public YuMi description's (yumi_description/urdf/yumi.xacro, OrebroUniversity/yumi);
     the gripper bases are mounted on link 7 as there (0 0 0.007, yaw pi). The root link is yumi_body.
     Limits in rad and rad/s (degrees in the description: 168.5, 143.5/43.5, 123.5/80, 290, 88/138,
     229; speeds 180 deg/s for joints 1, 2, 7, 3 and 400 deg/s for 4, 5, 6). -->
<robot name="yumi">
  <link name="yumi_body"/>
  <joint name="yumi_joint_1_r" type="revolute">
    <parent link="yumi_body"/>
    <child link="yumi_link_1_r"/>
    <origin xyz="0.05355 -0.0725 0.41492" rpy="-0.9795 -0.5682 -2.3155"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.94087978961" upper="2.94087978961" effort="300" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_1_r"/>
  <joint name="yumi_joint_2_r" type="revolute">
    <parent link="yumi_link_1_r"/>
    <child link="yumi_link_2_r"/>
    <origin xyz="0.03 0 0.1" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.50454747661" upper="0.759218224618" effort="300" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_2_r"/>
  <joint name="yumi_joint_7_r" type="revolute">
    <parent link="yumi_link_2_r"/>
    <child link="yumi_link_3_r"/>
    <origin xyz="-0.03 0.17283 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.94087978961" upper="2.94087978961" effort="300" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_3_r"/>
  <joint name="yumi_joint_3_r" type="revolute">
    <parent link="yumi_link_3_r"/>
    <child link="yumi_link_4_r"/>
    <origin xyz="-0.04188 0 0.07873" rpy="1.57079632679 -1.57079632679 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.15548162621" upper="1.3962634016" effort="300" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_4_r"/>
  <joint name="yumi_joint_4_r" type="revolute">
    <parent link="yumi_link_4_r"/>
    <child link="yumi_link_5_r"/>
    <origin xyz="0.0405 0.16461 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-5.06145483078" upper="5.06145483078" effort="300" velocity="6.98131700798"/>
  </joint>
  <link name="yumi_link_5_r"/>
  <joint name="yumi_joint_5_r" type="revolute">
    <parent link="yumi_link_5_r"/>
    <child link="yumi_link_6_r"/>
    <origin xyz="-0.027 0 0.10039" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.53588974176" upper="2.40855436775" effort="300" velocity="6.98131700798"/>
  </joint>
  <link name="yumi_link_6_r"/>
  <joint name="yumi_joint_6_r" type="revolute">
    <parent link="yumi_link_6_r"/>
    <child link="yumi_link_7_r"/>
    <origin xyz="0.027 0.029 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.99680398707" upper="3.99680398707" effort="300" velocity="6.98131700798"/>
  </joint>
  <link name="yumi_link_7_r"/>
  <joint name="yumi_link_7_r_to_gripper_r_base" type="fixed">
    <parent link="yumi_link_7_r"/>
    <child link="gripper_r_base"/>
    <origin xyz="0 0 0.007" rpy="0 0 3.14159265359"/>
  </joint>
  <link name="gripper_r_base"/>
  <joint name="yumi_joint_1_l" type="revolute">
    <parent link="yumi_body"/>
    <child link="yumi_link_1_l"/>
    <origin xyz="0.05355 0.0725 0.41492" rpy="0.9781 -0.5716 2.318"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.94087978961" upper="2.94087978961" effort="300" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_1_l"/>
  <joint name="yumi_joint_2_l" type="revolute">
    <parent link="yumi_link_1_l"/>
    <child link="yumi_link_2_l"/>
    <origin xyz="0.03 0 0.1" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.50454747661" upper="0.759218224618" effort="300" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_2_l"/>
  <joint name="yumi_joint_7_l" type="revolute">
    <parent link="yumi_link_2_l"/>
    <child link="yumi_link_3_l"/>
    <origin xyz="-0.03 0.17283 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.94087978961" upper="2.94087978961" effort="300" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_3_l"/>
  <joint name="yumi_joint_3_l" type="revolute">
    <parent link="yumi_link_3_l"/>
    <child link="yumi_link_4_l"/>
    <origin xyz="-0.04188 0 0.07873" rpy="1.57079632679 -1.57079632679 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.15548162621" upper="1.3962634016" effort="300" velocity="3.14159265359"/>
  </joint>
  <link name="yumi_link_4_l"/>
  <joint name="yumi_joint_4_l" type="revolute">
    <parent link="yumi_link_4_l"/>
    <child link="yumi_link_5_l"/>
    <origin xyz="0.0405 0.16461 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-5.06145483078" upper="5.06145483078" effort="300" velocity="6.98131700798"/>
  </joint>
  <link name="yumi_link_5_l"/>
  <joint name="yumi_joint_5_l" type="revolute">
    <parent link="yumi_link_5_l"/>
    <child link="yumi_link_6_l"/>
    <origin xyz="-0.027 0 0.10039" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.53588974176" upper="2.40855436775" effort="300" velocity="6.98131700798"/>
  </joint>
  <link name="yumi_link_6_l"/>
  <joint name="yumi_joint_6_l" type="revolute">
    <parent link="yumi_link_6_l"/>
    <child link="yumi_link_7_l"/>
    <origin xyz="0.027 0.029 0" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.99680398707" upper="3.99680398707" effort="300" velocity="6.98131700798"/>
  </joint>
  <link name="yumi_link_7_l"/>
  <joint name="yumi_link_7_l_to_gripper_l_base" type="fixed">
    <parent link="yumi_link_7_l"/>
    <child link="gripper_l_base"/>
    <origin xyz="0 0 0.007" rpy="0 0 3.14159265359"/>
  </joint>
  <link name="gripper_l_base"/>
</robot>
