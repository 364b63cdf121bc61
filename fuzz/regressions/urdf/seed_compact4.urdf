<?xml version="1.0"?>
<!-- compact4: a 4-DOF anthropomorphic compliant arm (shoulder flexion/extension,
     shoulder abduction/adduction, upper-arm rotation, elbow flexion), docs/method.md §7.
     Only the joint stiffnesses (in compact4.yaml) come from the paper (Kashiri et al. 2014);
     every geometric and inertial value here is a reconstruction of an arm of that class.
     z up; at q = 0 the arm hangs straight down. -->
<robot name="compact4">
  <link name="base"/>

  <joint name="shoulder_flexion" type="revolute">
    <parent link="base"/>
    <child link="shoulder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="30" velocity="10"/>
  </joint>
  <link name="shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual><geometry><sphere radius="0.05"/></geometry></visual>
  </link>

  <joint name="shoulder_abduction" type="revolute">
    <parent link="shoulder"/>
    <child link="shoulder_yoke"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="30" velocity="10"/>
  </joint>
  <link name="shoulder_yoke">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual><geometry><sphere radius="0.045"/></geometry></visual>
  </link>

  <joint name="upper_arm_rotation" type="revolute">
    <parent link="shoulder_yoke"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="15" velocity="10"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.020" ixy="0" ixz="0" iyy="0.020" iyz="0" izz="0.004"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.30"/></geometry>
    </visual>
  </link>

  <joint name="elbow_flexion" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="15" velocity="10"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.0015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.32"/></geometry>
    </visual>
  </link>
</robot>
