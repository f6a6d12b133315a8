<?xml version="1.0"?>
<!--
  Franka Emika Panda (arm only, no hand), written for eda from published parameters.

  Source of the figures: Franka's kinematics and limits (the robot's documentation and the
  franka_description package, Apache-2.0: joint origins, axes, position, velocity and torque
  limits), and the link masses and centres of mass identified by Gaz, Cognetti, Oliva,
  Robuffo Giordano and De Luca, "Dynamic identification of the Franka Emika Panda robot with
  retrieval of feasible parameters using penalty-based optimization", IEEE RA-L 4(4), 2019.
  The inertias here are solid cylinders of each link's mass (approximate; the paper's full
  tensors are not used), and no rotor inertia is given. "panda_link8" is the flange, 0.107 m
  beyond joint 7. Geometry is omitted. Used by eda's tests of tasks on arms other than the iiwa.
-->
<robot name="panda">
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.025 0 0.03" rpy="0 0 0"/>
      <mass value="2.9"/>
      <inertia ixx="0.0100775" ixy="0" ixz="0" iyy="0.0100775" iyz="0" izz="0.00928"/>
    </inertial>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 -0.04762" rpy="0 0 0"/>
      <mass value="4.97068"/>
      <inertia ixx="0.0210426" ixy="0" ixz="0" iyy="0.0210426" iyz="0" izz="0.00894723"/>
    </inertial>
  </link>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.00135854" ixy="0" ixz="0" iyy="0.00135854" iyz="0" izz="0.00116447"/>
    </inertial>
  </link>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.2286"/>
      <inertia ixx="0.0136678" ixy="0" ixz="0" iyy="0.0136678" iyz="0" izz="0.00581149"/>
    </inertial>
  </link>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.5879"/>
      <inertia ixx="0.00753458" ixy="0" ixz="0" iyy="0.00753458" iyz="0" izz="0.00645821"/>
    </inertial>
  </link>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.22595"/>
      <inertia ixx="0.00748849" ixy="0" ixz="0" iyy="0.00748849" iyz="0" izz="0.0022067"/>
    </inertial>
  </link>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.66656"/>
      <inertia ixx="0.00243039" ixy="0" ixz="0" iyy="0.00243039" iyz="0" izz="0.00208319"/>
    </inertial>
  </link>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.000907144" ixy="0" ixz="0" iyy="0.000907144" iyz="0" izz="0.000588418"/>
    </inertial>
  </link>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="panda_link8"/>
</robot>
