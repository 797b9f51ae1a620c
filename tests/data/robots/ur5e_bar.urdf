<?xml version="1.0"?>
<!-- A UR5e-like six-axis arm holding a bucking bar (tests only). Kinematics: Universal Robots'
     published DH parameters of the UR5e (d1 0.1625, a2 -0.425, a3 -0.3922, d4 0.1333, d5 0.0997,
     d6 0.0996; alpha pi/2, 0, 0, pi/2, -pi/2, 0), joint frames placed by those parameters;
     masses and centres of mass: the same page; inertias: estimates (m times 0.004 / 0.003 m^2);
     limits: +-2pi on every joint but the elbow (+-pi), as UR ships them; collision: cylinders
     fitted by hand around the links (not UR's meshes). The bar: steel, radius 0.02 m, 0.15 m,
     as on the Panda (robots/README.md). -->
<robot name="ur5e_bar">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="4.0"/><inertia ixx="0.0061" ixy="0" ixz="0" iyy="0.0061" iyz="0" izz="0.01125"/></inertial>
    <collision><origin xyz="0 0 0.045"/><geometry><cylinder radius="0.075" length="0.09"/></geometry></collision>
  </link>
  <link name="shoulder_link">
    <inertial><origin xyz="0.0 -0.00193 -0.02561"/><mass value="3.761"/><inertia ixx="0.015044" ixy="0" ixz="0" iyy="0.015044" iyz="0" izz="0.011283"/></inertial>
    <collision><origin xyz="0.0 0.0 0.0" rpy="0 0.0 0.0"/><geometry><cylinder radius="0.062" length="0.14"/></geometry></collision>
  </link>
  <link name="upper_arm_link">
    <inertial><origin xyz="-0.2125 0.0 0.11336"/><mass value="8.058"/><inertia ixx="0.032232" ixy="0" ixz="0" iyy="0.032232" iyz="0" izz="0.024174"/></inertial>
    <collision><origin xyz="-0.2125 0.0 0.135" rpy="0 1.570796326795 3.14159265359"/><geometry><cylinder radius="0.054" length="0.425"/></geometry></collision>
    <collision><origin xyz="0.0 0.0 0.125" rpy="0 0.0 0.0"/><geometry><cylinder radius="0.062" length="0.15"/></geometry></collision>
    <collision><origin xyz="-0.425 0.0 0.12" rpy="0 0.0 0.0"/><geometry><cylinder radius="0.05" length="0.14"/></geometry></collision>
  </link>
  <link name="forearm_link">
    <inertial><origin xyz="-0.2422 0.0 0.0265"/><mass value="2.846"/><inertia ixx="0.011384" ixy="0" ixz="0" iyy="0.011384" iyz="0" izz="0.008538"/></inertial>
    <collision><origin xyz="-0.1961 0.0 0.01" rpy="0 1.570796326795 3.14159265359"/><geometry><cylinder radius="0.042" length="0.3922"/></geometry></collision>
    <collision><origin xyz="-0.3922 0.0 0.03" rpy="0 0.0 0.0"/><geometry><cylinder radius="0.042" length="0.14"/></geometry></collision>
  </link>
  <link name="wrist_1_link">
    <inertial><origin xyz="0.0 -0.01634 -0.0018"/><mass value="1.37"/><inertia ixx="0.00548" ixy="0" ixz="0" iyy="0.00548" iyz="0" izz="0.00411"/></inertial>
    <collision><origin xyz="0.0 -0.015 0.0" rpy="0 1.570796326795 -1.570796326795"/><geometry><cylinder radius="0.042" length="0.11"/></geometry></collision>
  </link>
  <link name="wrist_2_link">
    <inertial><origin xyz="0.0 0.01634 -0.0018"/><mass value="1.3"/><inertia ixx="0.0052" ixy="0" ixz="0" iyy="0.0052" iyz="0" izz="0.0039"/></inertial>
    <collision><origin xyz="0.0 0.015 0.0" rpy="0 1.570796326795 1.570796326795"/><geometry><cylinder radius="0.042" length="0.11"/></geometry></collision>
  </link>
  <link name="wrist_3_link">
    <inertial><origin xyz="0.0 0.0 -0.001159"/><mass value="0.365"/><inertia ixx="0.00146" ixy="0" ixz="0" iyy="0.00146" iyz="0" izz="0.001095"/></inertial>
    <collision><origin xyz="0.0 0.0 -0.015" rpy="0 0.0 0.0"/><geometry><cylinder radius="0.038" length="0.03"/></geometry></collision>
  </link>
  <joint name="shoulder_pan_joint" type="revolute"><parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0.0 0.0 0.1625" rpy="0.0 0 0"/><axis xyz="0 0 1"/><limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.14"/></joint>
  <joint name="shoulder_lift_joint" type="revolute"><parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.570796326795 0 0"/><axis xyz="0 0 1"/><limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.14"/></joint>
  <joint name="elbow_joint" type="revolute"><parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="-0.425 0.0 0.0" rpy="0.0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.14"/></joint>
  <joint name="wrist_1_joint" type="revolute"><parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="-0.3922 0.0 0.1333" rpy="0.0 0 0"/><axis xyz="0 0 1"/><limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.14"/></joint>
  <joint name="wrist_2_joint" type="revolute"><parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0.0 -0.0997 0.0" rpy="1.570796326795 0 0"/><axis xyz="0 0 1"/><limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.14"/></joint>
  <joint name="wrist_3_joint" type="revolute"><parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0.0 0.0996 0.0" rpy="-1.570796326795 0 0"/><axis xyz="0 0 1"/><limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.14"/></joint>
  <link name="bucking_bar">
    <inertial><origin xyz="0 0 0.075"/><mass value="1.47969"/><inertia ixx="2.92239e-3" ixy="0" ixz="0" iyy="2.92239e-3" iyz="0" izz="2.95938e-4"/></inertial>
    <collision><origin xyz="0 0 0.075"/><geometry><cylinder radius="0.02" length="0.15"/></geometry></collision>
  </link>
  <joint name="bar_joint" type="fixed"><parent link="wrist_3_link"/><child link="bucking_bar"/></joint>
  <link name="bar_tip"/>
  <joint name="bar_tip_joint" type="fixed"><parent link="bucking_bar"/><child link="bar_tip"/><origin xyz="0 0 0.15"/></joint>
</robot>
