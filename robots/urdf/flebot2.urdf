<?xml version="1.0"?>
<!-- exported by `flexmodel export-urdf` from the description 'flebot2': the rigid equivalent at the parameters' defaults; flexible links and elastic joints are in the annotation file flebot2.flex.toml -->
<robot name="flebot2">
  <link name="base">  <!-- the base -->
  </link>
  <link name="theta1_link">  <!-- moved by joint 'theta1' -->
  </link>
  <link name="theta2_link">  <!-- moved by joint 'theta2' -->
  </link>
  <link name="link2">  <!-- flexible link 'link2' -->
    <inertial>
      <origin xyz="0.0 0.0 0.5" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
  </link>
  <link name="theta3_link">  <!-- moved by joint 'theta3' -->
  </link>
  <link name="link3">  <!-- flexible link 'link3' -->
    <inertial>
      <origin xyz="0.0 0.0 0.44000000000000006" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
  </link>
  <link name="link3_tip_link">  <!-- the tip of the last flexible link -->
  </link>
  <joint name="theta1" type="revolute">  <!-- inertia Ia1; servo_gain Lambda1 (in the annotation file) -->
    <parent link="base"/>
    <child link="theta1_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-1e4" upper="1e4" effort="1e6" velocity="1e6"/>
  </joint>
  <joint name="theta2" type="revolute">  <!-- inertia Ia2; servo_gain Lambda2 (in the annotation file) -->
    <parent link="theta1_link"/>
    <child link="theta2_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1e4" upper="1e4" effort="1e6" velocity="1e6"/>
  </joint>
  <joint name="link2_root" type="fixed">
    <parent link="theta2_link"/>
    <child link="link2"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="theta3" type="revolute">  <!-- inertia Ia3; servo_gain Lambda3 (in the annotation file) -->
    <parent link="link2"/>
    <child link="theta3_link"/>
    <origin xyz="0.0 0.0 0.5" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1e4" upper="1e4" effort="1e6" velocity="1e6"/>
  </joint>
  <joint name="link3_root" type="fixed">
    <parent link="theta3_link"/>
    <child link="link3"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="link3_tip" type="fixed">
    <parent link="link3"/>
    <child link="link3_tip_link"/>
    <origin xyz="0.0 0.0 0.44" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
