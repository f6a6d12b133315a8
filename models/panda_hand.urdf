<?xml version="1.0"?>
<!--
  Franka Emika Panda (FER) with the Franka Hand.

  Sources (Apache-2.0, Copyright Franka Robotics GmbH): franka_ros's franka_description
  0.10.1 (github.com/frankaemika/franka_ros, commit c11f000): the link masses, centres of
  mass and inertia tensors of robots/common/inertial.yaml, which are the feasible parameters
  identified by Gaz, Cognetti, Oliva, Robuffo Giordano and De Luca ("Dynamic identification
  of the Franka Emika Panda robot with retrieval of feasible parameters using penalty-based
  optimization", IEEE RA-L 4(4), 2019), and its joint damping (0.003 N·m·s/rad, no
  friction); the joint origins, position, velocity and torque limits as franka_description
  0.4.0 (github.com/frankaemika/franka_description, commit b299b39) gives them in
  robots/fer/kinematics.yaml and joint_limits.yaml (the same figures as franka_ros's),
  written out here as franka_description's xacro macros lay them out. The newer package's
  own robots/fer/inertials.yaml is not used: its link 4 tensor is not a rigid body's (its
  principal moments 1.274e-2, 3.680e-3, 7.956e-3 kg·m² violate the triangle inequality),
  which eda's loader refuses. Names: libfranka's and franka_ros's "panda_" prefix.
  "panda_link8" is the flange, 0.107 m beyond joint 7. Visual and collision meshes are
  omitted.

  eda's one addition, at the end: the drives' reflected rotor inertia (armature), which the
  description does not give. The figure is MuJoCo Menagerie's Panda model's
  (google-deepmind/mujoco_menagerie, franka_emika_panda/panda.xml, Apache-2.0): 0.1 kg·m² for
  every joint, written as Drake-style transmissions (rotor inertia the armature, gear ratio
  1), which eda reads as armature and Pinocchio and franka-rs ignore.

  The hand: franka_ros's inertial.yaml (hand, fingers) and franka_hand.xacro (mounted at the
  flange turned -45° about z, its TCP 0.1034 m beyond, two prismatic fingers 0.0584 m beyond
  the hand, the second mimicking the first). eda does not model coupled joints: a task on
  this file names its tip ([robot] tip = "panda_hand_tcp"; the tip option of `eda model`),
  and the fingers, off the chain, are then locked at 0 with their mass on the hand.
-->
<robot name="panda" xmlns:drake="http://drake.mit.edu">
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.041018 -0.00014 0.049974" rpy="0 0 0"/>
      <mass value="0.629769"/>
      <inertia ixx="0.00315" ixy="8.2904e-07" ixz="0.00015" iyy="0.00388" iyz="8.2299e-06" izz="0.004285"/>
    </inertial>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87.0"/>
    <dynamics damping="0.003"/>
  </joint>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 -0.04762" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
  </link>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87.0"/>
    <dynamics damping="0.003"/>
  </joint>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872  0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
  </link>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87.0"/>
    <dynamics damping="0.003"/>
  </joint>
  <link name="panda_link3">
    <inertial>
      <origin xyz="2.7518e-02 3.9252e-02 -6.6502e-02" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
  </link>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87.0"/>
    <dynamics damping="0.003"/>
  </joint>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-5.317e-02 1.04419e-01 2.7454e-02" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
  </link>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12.0"/>
    <dynamics damping="0.003"/>
  </joint>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-1.1953e-02 4.1065e-02 -3.8437e-02" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
  </link>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12.0"/>
    <dynamics damping="0.003"/>
  </joint>
  <link name="panda_link6">
    <inertial>
      <origin xyz="6.0149e-02 -1.4117e-02 -1.0517e-02" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
  </link>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12.0"/>
    <dynamics damping="0.003"/>
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin xyz="1.0517e-02 -4.252e-03 6.1597e-02" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
  </link>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="panda_link8"/>
  <!-- the Franka Hand at the flange, turned -45° about z as franka_description mounts it -->
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <link name="panda_hand">
    <inertial>
      <origin xyz="-0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/>
    </inertial>
  </link>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <link name="panda_hand_tcp"/>
  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.3749999999999997e-06" ixy="0" ixz="0" iyy="2.3749999999999997e-06" iyz="0" izz="7.5e-07"/>
    </inertial>
  </link>
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" lower="0.0" upper="0.04" velocity="0.2"/>
    <dynamics damping="0.3"/>
  </joint>
  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.3749999999999997e-06" ixy="0" ixz="0" iyy="2.3749999999999997e-06" iyz="0" izz="7.5e-07"/>
    </inertial>
  </link>
  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" lower="0.0" upper="0.04" velocity="0.2"/>
    <mimic joint="panda_finger_joint1"/>
    <dynamics damping="0.3"/>
  </joint>
  <!-- eda: the drives' armature (see the header) -->
  <transmission name="panda_joint1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint1"/>
    <actuator name="panda_joint1_motor">
      <drake:rotor_inertia value="0.1"/>
      <drake:gear_ratio value="1"/>
    </actuator>
  </transmission>
  <transmission name="panda_joint2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint2"/>
    <actuator name="panda_joint2_motor">
      <drake:rotor_inertia value="0.1"/>
      <drake:gear_ratio value="1"/>
    </actuator>
  </transmission>
  <transmission name="panda_joint3_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint3"/>
    <actuator name="panda_joint3_motor">
      <drake:rotor_inertia value="0.1"/>
      <drake:gear_ratio value="1"/>
    </actuator>
  </transmission>
  <transmission name="panda_joint4_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint4"/>
    <actuator name="panda_joint4_motor">
      <drake:rotor_inertia value="0.1"/>
      <drake:gear_ratio value="1"/>
    </actuator>
  </transmission>
  <transmission name="panda_joint5_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint5"/>
    <actuator name="panda_joint5_motor">
      <drake:rotor_inertia value="0.1"/>
      <drake:gear_ratio value="1"/>
    </actuator>
  </transmission>
  <transmission name="panda_joint6_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint6"/>
    <actuator name="panda_joint6_motor">
      <drake:rotor_inertia value="0.1"/>
      <drake:gear_ratio value="1"/>
    </actuator>
  </transmission>
  <transmission name="panda_joint7_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint7"/>
    <actuator name="panda_joint7_motor">
      <drake:rotor_inertia value="0.1"/>
      <drake:gear_ratio value="1"/>
    </actuator>
  </transmission>
</robot>
