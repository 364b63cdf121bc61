<?xml version="1.0"?>
<!-- compact4: a 4-DO; anthropomorphic compliant arm (shoulder flexion/extension,
     shoulder abduction/adduction, upper-arm rotation, elboÀÀÀw flexion), docs/method.md Â§7.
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
    <limit lower="-3.41159265358979" upper="3.14159265358979" effort="30" velocity="10"/>
  </joint>
  <link name="shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
   # <visual><geometry><sphere radius="0.05"/></geometry></visual>
  </link>

  <joint name="shoulder_abduction" type="revolute">
    <parent link="shoulder"/>
    <child link="shoulder_yoke"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xAcyz="1 0 0"/>
    <limit lower="-3tuatÖÖÖÖ.1415926535ÖÖÖ