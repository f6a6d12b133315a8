<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 14 R820, written for eda from published parameters.

  Source: Drake's model (RobotLocomotion/drake, manipulation/models/iiwa_description/urdf/
  iiwa14_no_collision.urdf, now RobotLocomotion/models iiwa_description; BSD-3-Clause), as
  tabulated in the project's notes on the iiwa14's parameters: joint origins and axes, masses,
  centres of mass, inertias (2023-07 orientation for links 2 and 4), KUKA datasheet limits
  (position, velocity, torque), and the rotor inertia and gear ratio of each drive
  (Drake PR #19344), which give the reflected armature G^2 J_r = 3.382 (joints 1-4), 1.321 (5)
  and 1.162 kg m^2 (6-7).

  One deliberate change from Drake: link 6 uses Iyy = 0.0036, Izz = 0.0047 (Drake has them the
  other way round). At q = 0 the local y axis of links 2, 4 and 6 is the long axis of the
  segment, so the smallest moment belongs on y; Drake fixed this for links 2 and 4 in 2023
  (#19830) but not for link 6, while MuJoCo Menagerie, iiwa_stack and Explicit all use the
  orientation chosen here. The difference is 0.0011 kg m^2.

  The flange ("flange", KUKA's media flange mounting face) is 0.045 m beyond joint 7's frame,
  with the same orientation (Drake's iiwa_link_ee_kuka). Drake's meshes are not carried over: the
  visuals are eda's own simple shapes (a cylinder from each joint to the next, a sphere at the
  elbow and wrist housings), sized by eye, for drawing only.
-->
<robot name="iiwa14" xmlns:drake="http://drake.mit.edu">
  <link name="iiwa_link_0">
    <visual>
      <origin xyz="0 0 0.07875" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.1575"/></geometry>
    </visual>
    <inertial>
      <origin xyz="-0.1 0 0.07" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <link name="iiwa_link_1">
    <visual>
      <origin xyz="0 0 0.10125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.2025"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0.2025" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0 -0.03 0.12" rpy="0 0 0"/>
      <mass value="5.76"/>
      <inertia ixx="0.033" ixy="0" ixz="0" iyy="0.0333" iyz="0" izz="0.0123"/>
    </inertial>
  </link>
  <link name="iiwa_link_2">
    <visual>
      <origin xyz="0 0.10225 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.07" length="0.2045"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0.0003 0.059 0.042" rpy="0 0 0"/>
      <mass value="6.35"/>
      <inertia ixx="0.0305" ixy="0" ixz="0" iyy="0.011" iyz="0" izz="0.0304"/>
    </inertial>
  </link>
  <link name="iiwa_link_3">
    <visual>
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.2155"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0.2155" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0 0.03 0.13" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.0238" iyz="0" izz="0.0076"/>
    </inertial>
  </link>
  <link name="iiwa_link_4">
    <visual>
      <origin xyz="0 0.09225 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.065" length="0.1845"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0 0.067 0.034" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.017" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.0164"/>
    </inertial>
  </link>
  <link name="iiwa_link_5">
    <visual>
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2155"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0.2155" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0.0001 0.021 0.076" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.0087" iyz="0" izz="0.00449"/>
    </inertial>
  </link>
  <link name="iiwa_link_6">
    <visual>
      <origin xyz="0 0.0405 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.055" length="0.081"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0 0.0006 0.0004" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0049" ixy="0" ixz="0" iyy="0.0036" iyz="0" izz="0.0047"/>
    </inertial>
  </link>
  <link name="iiwa_link_7">
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.045"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="320" velocity="1.4835298641951802"/>
  </joint>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin xyz="0 0 0.2025" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="320" velocity="1.4835298641951802"/>
  </joint>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin xyz="0 0.2045 0" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="176" velocity="1.7453292519943295"/>
  </joint>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="176" velocity="1.3089969389957472"/>
  </joint>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin xyz="0 0.1845 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="110" velocity="2.2689280275926285"/>
  </joint>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="40" velocity="2.356194490192345"/>
  </joint>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin xyz="0 0.081 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05432619099" upper="3.05432619099" effort="40" velocity="2.356194490192345"/>
  </joint>
  <link name="flange"/>
  <joint name="iiwa_joint_ee" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="flange"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
  <transmission name="iiwa_tran_1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_1"/>
    <actuator name="iiwa_motor_1">
      <drake:rotor_inertia value="1.321e-4"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_2">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_2"/>
    <actuator name="iiwa_motor_2">
      <drake:rotor_inertia value="1.321e-4"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_3">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_3"/>
    <actuator name="iiwa_motor_3">
      <drake:rotor_inertia value="1.321e-4"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_4">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_4"/>
    <actuator name="iiwa_motor_4">
      <drake:rotor_inertia value="1.321e-4"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_5">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_5"/>
    <actuator name="iiwa_motor_5">
      <drake:rotor_inertia value="1.321e-4"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_6">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_6"/>
    <actuator name="iiwa_motor_6">
      <drake:rotor_inertia value="4.54e-5"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_7">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_7"/>
    <actuator name="iiwa_motor_7">
      <drake:rotor_inertia value="4.54e-5"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
</robot>
