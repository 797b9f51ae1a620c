<?xml version="1.0"?>
<!-- A KUKA LBR iiwa 7 R800-like seven-axis arm holding a bucking bar (tests only). Kinematics:
     KUKA's published dimensions of the LBR iiwa 7 R800 (data sheet: joint 2 at 0.34 m, joint 4
     0.4 m above it, joint 6 0.4 m above that, the flange 0.126 m beyond joint 6; axes z, y, z,
     -y, z, y, z), joint limits +-170, +-120, +-170, +-120, +-170, +-120, +-175 deg and speeds of
     the same sheet; link masses after the community iiwa_stack description (IFL-CAMP), inertias
     estimated; collision: cylinders around the links (not KUKA's meshes). The bar: steel, radius
     0.02 m, 0.15 m, as on the Panda (robots/README.md). -->
<robot name="iiwa7_bar">
  <link name="iiwa_link_0">
    <inertial><origin xyz="-0.1 0 0.07"/><mass value="5.0"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial>
    <collision><origin xyz="0 0 0.075"/><geometry><cylinder radius="0.11" length="0.15"/></geometry></collision>
  </link>
  <link name="iiwa_link_1">
    <inertial><origin xyz="0 0 0.1"/><mass value="3.4525"/><inertia ixx="0.020715" ixy="0" ixz="0" iyy="0.020715" iyz="0" izz="0.0103575"/></inertial>
    <collision><origin xyz="0 0 0.09125"/><geometry><cylinder radius="0.075" length="0.1825"/></geometry></collision>
  </link>
  <link name="iiwa_link_2">
    <inertial><origin xyz="0 0 0.1"/><mass value="3.4821"/><inertia ixx="0.0208926" ixy="0" ixz="0" iyy="0.0208926" iyz="0" izz="0.0104463"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.075" length="0.2"/></geometry></collision>
    <collision><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.075" length="0.17"/></geometry></collision>
  </link>
  <link name="iiwa_link_3">
    <inertial><origin xyz="0 0 0.13"/><mass value="4.05623"/><inertia ixx="0.02433738" ixy="0" ixz="0" iyy="0.02433738" iyz="0" izz="0.01216869"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.075" length="0.2"/></geometry></collision>
  </link>
  <link name="iiwa_link_4">
    <inertial><origin xyz="0 0 0.07"/><mass value="3.4822"/><inertia ixx="0.0208932" ixy="0" ixz="0" iyy="0.0208932" iyz="0" izz="0.0104466"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.075" length="0.2"/></geometry></collision>
    <collision><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.075" length="0.17"/></geometry></collision>
  </link>
  <link name="iiwa_link_5">
    <inertial><origin xyz="0 0 0.12"/><mass value="2.1633"/><inertia ixx="0.0129798" ixy="0" ixz="0" iyy="0.0129798" iyz="0" izz="0.0064899"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.065" length="0.2"/></geometry></collision>
  </link>
  <link name="iiwa_link_6">
    <inertial><origin xyz="0 0 0.02"/><mass value="2.3466"/><inertia ixx="0.0140796" ixy="0" ixz="0" iyy="0.0140796" iyz="0" izz="0.0070398"/></inertial>
    <collision><origin xyz="0 0 0.0405"/><geometry><cylinder radius="0.065" length="0.081"/></geometry></collision>
    <collision><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.065" length="0.15"/></geometry></collision>
  </link>
  <link name="iiwa_link_7">
    <inertial><origin xyz="0 0 0.025"/><mass value="3.129"/><inertia ixx="0.018774" ixy="0" ixz="0" iyy="0.018774" iyz="0" izz="0.009387"/></inertial>
    <collision><origin xyz="0 0 0.0225"/><geometry><cylinder radius="0.05" length="0.045"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_1" type="revolute"><parent link="iiwa_link_0"/><child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1575"/><axis xyz="0 0 1"/><limit lower="-2.96705972839" upper="2.96705972839" effort="176" velocity="1.710422666954"/></joint>
  <joint name="iiwa_joint_2" type="revolute"><parent link="iiwa_link_1"/><child link="iiwa_link_2"/>
    <origin xyz="0 0 0.1825"/><axis xyz="0 1 0"/><limit lower="-2.094395102393" upper="2.094395102393" effort="176" velocity="1.710422666954"/></joint>
  <joint name="iiwa_joint_3" type="revolute"><parent link="iiwa_link_2"/><child link="iiwa_link_3"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-2.96705972839" upper="2.96705972839" effort="110" velocity="1.745329251994"/></joint>
  <joint name="iiwa_joint_4" type="revolute"><parent link="iiwa_link_3"/><child link="iiwa_link_4"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 -1 0"/><limit lower="-2.094395102393" upper="2.094395102393" effort="110" velocity="2.268928027593"/></joint>
  <joint name="iiwa_joint_5" type="revolute"><parent link="iiwa_link_4"/><child link="iiwa_link_5"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-2.96705972839" upper="2.96705972839" effort="110" velocity="2.443460952792"/></joint>
  <joint name="iiwa_joint_6" type="revolute"><parent link="iiwa_link_5"/><child link="iiwa_link_6"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-2.094395102393" upper="2.094395102393" effort="40" velocity="3.14159265359"/></joint>
  <joint name="iiwa_joint_7" type="revolute"><parent link="iiwa_link_6"/><child link="iiwa_link_7"/>
    <origin xyz="0 0 0.081"/><axis xyz="0 0 1"/><limit lower="-3.05432619099" upper="3.05432619099" effort="40" velocity="3.14159265359"/></joint>
  <link name="iiwa_flange"/>
  <joint name="iiwa_flange_joint" type="fixed"><parent link="iiwa_link_7"/><child link="iiwa_flange"/><origin xyz="0 0 0.045"/></joint>
  <link name="bucking_bar">
    <inertial><origin xyz="0 0 0.075"/><mass value="1.47969"/><inertia ixx="2.92239e-3" ixy="0" ixz="0" iyy="2.92239e-3" iyz="0" izz="2.95938e-4"/></inertial>
    <collision><origin xyz="0 0 0.075"/><geometry><cylinder radius="0.02" length="0.15"/></geometry></collision>
  </link>
  <joint name="bar_joint" type="fixed"><parent link="iiwa_flange"/><child link="bucking_bar"/></joint>
  <link name="bar_tip"/>
  <joint name="bar_tip_joint" type="fixed"><parent link="bucking_bar"/><child link="bar_tip"/><origin xyz="0 0 0.15"/></joint>
</robot>
