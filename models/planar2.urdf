<?xml version="1.0"?>
<!-- A planar two-link arm for checking M(q), g(q) and forward kinematics against the textbook
     closed forms. Both joints rotate about y; link i has length l_i = 1.0, 0.8 m along its x,
     mass m_i = 2.0, 1.5 kg at l_i/2, and inertia about its centre of mass diag(0.01, I_i, I_i)
     with I_1 = 0.2, I_2 = 0.1 kg m^2. The arm moves in the xz plane; gravity acts along -z. -->
<robot name="planar2">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" iyy="0.2" izz="0.2" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.4 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.01" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.1" upper="3.1" effort="100" velocity="5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.1" upper="3.1" effort="100" velocity="5"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="0.8 0 0"/>
  </joint>
</robot>
