<?xml version="1.0"?>
<!-- cablepath model of the Omron (Adept) Viper 850: kinematics exact (standard DH of the
     Viper 850 written as URDF origins), collision geometry approximating the outer shape with boxes
     and cylinders (see README.md beside this file). Attachment frames p3, p4 and g6 are fixed links. -->
<robot name="viper850">
  <link name="base_link">
    <collision><origin xyz="-0.02 0 0.105" rpy="0 0 0"/><geometry><box size="0.27 0.22 0.21"/></geometry></collision>
  </link>
  <joint name="J1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597284" upper="2.9670597284" velocity="5.7246799465" effort="100"/>
  </joint>
  <link name="link1">
    <collision><origin xyz="0.02 0 0.29" rpy="0 0 0"/><geometry><box size="0.24 0.20 0.16"/></geometry></collision>
  </link>
  <joint name="J2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.075 0 0.335" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.3161255788" upper="0.7853981634" velocity="5.2359877560" effort="100"/>
  </joint>
  <link name="link2">
    <collision><origin xyz="0.1825 -0.11 0" rpy="0 0 0"/><geometry><box size="0.365 0.124 0.172"/></geometry></collision>
    <collision><origin xyz="0 -0.11 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.085" length="0.124"/></geometry></collision>
    <collision><origin xyz="0.365 -0.11 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.085" length="0.124"/></geometry></collision>
  </link>
  <joint name="J3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.365 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.5061454831" upper="4.4680428851" velocity="6.5449846950" effort="100"/>
  </joint>
  <link name="link3">
    <collision><origin xyz="-0.0365 0 0.02" rpy="0 0 0"/><geometry><box size="0.22 0.16 0.22"/></geometry></collision>
  </link>
  <joint name="J4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="-0.090 0 0.405" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.3161255788" upper="3.3161255788" velocity="6.5449846950" effort="100"/>
  </joint>
  <link name="link4">
    <collision><origin xyz="0 0 -0.1625" rpy="0 0 0"/><geometry><box size="0.113 0.122 0.225"/></geometry></collision>
  </link>
  <joint name="J5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0943951024" upper="2.0943951024" velocity="6.5449846950" effort="100"/>
  </joint>
  <link name="link5">
    <collision><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.04" length="0.09"/></geometry></collision>
  </link>
  <joint name="J6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0.080" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2831853072" upper="6.2831853072" velocity="10.4719755120" effort="100"/>
  </joint>
  <link name="link6">
    <collision><origin xyz="0 0 -0.014" rpy="0 0 0"/><geometry><cylinder radius="0.0325" length="0.028"/></geometry></collision>
  </link>
  <joint name="flange_to_gripper" type="fixed"><parent link="link6"/><child link="gripper"/><origin xyz="0 0 0" rpy="0 0.7853981633974483 0"/></joint>
  <link name="gripper">
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><box size="0.06 0.08 0.10"/></geometry></collision>
    <collision><origin xyz="0 0.025 0.11" rpy="0 0 0"/><geometry><box size="0.02 0.01 0.02"/></geometry></collision>
    <collision><origin xyz="0 -0.025 0.11" rpy="0 0 0"/><geometry><box size="0.02 0.01 0.02"/></geometry></collision>
  </link>
  <joint name="gripper_to_tcp" type="fixed"><parent link="gripper"/><child link="tcp"/><origin xyz="0 0 0.12" rpy="0 0 0"/></joint>
  <link name="tcp"/>
  <!-- Device attachment points: x along the link toward the next guide, z the outward normal,
       origin 10 mm off the surface (the cable axis of a guide sitting on it). -->
  <joint name="link3_to_p3" type="fixed"><parent link="link3"/><child link="p3"/><origin xyz="-0.1565 0 0.12" rpy="0 -1.5707963267948966 0"/></joint>
  <link name="p3"/>
  <joint name="link4_to_p4" type="fixed"><parent link="link4"/><child link="p4"/><origin xyz="-0.0665 0 -0.185" rpy="0 -1.5707963267948966 0"/></joint>
  <link name="p4"/>
  <joint name="gripper_to_g6" type="fixed"><parent link="gripper"/><child link="g6"/><origin xyz="0 0.065 0.03" rpy="-1.5707963267948966 -1.5707963267948966 0"/></joint>
  <link name="g6"/>
</robot>
