<?xml version="1.0"?>
<!-- sea7: a 7-DOF compliant arm of the Franka Emika Panda class (actuators in sea7.yaml;
     docs/robots.md). Kinematics: the joint origins, axes and ranges of the Panda as published by
     Franka Emika (franka_description panda_arm.xacro; the modified-DH table a = 0, 0, 0, 0.0825,
     -0.0825, 0, 0.088 m, d = 0.333, 0, 0.316, 0, 0.384, 0, 0 m, flange d = 0.107 m). Link masses
     and centres of mass: the identified values of Gaz, Cognetti, Oliva, Robuffo Giordano and De
     Luca, "Dynamic identification of the Franka Emika Panda robot with retrieval of feasible
     parameters using penalty-based optimization", IEEE RA-L 2019. Inertias about the centres of
     mass: solid cylinders of radius 0.045-0.06 m and the links' lengths (an assumption; the
     identified tensors are not reproduced). panda_link8 (the flange) has no inertial, as in
     franka_description, and tool0 is a massless frame, as ROS URDFs have. z up. -->
<robot name="sea7">
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.041018 -0.00014 0.049974" rpy="0 0 0"/>
      <mass value="0.629769"/>
      <inertia ixx="0.00315" ixy="0" ixz="0" iyy="0.00388" iyz="0" izz="0.004285"/>
    </inertial>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 -0.04762" rpy="0 0 0"/>
      <mass value="4.97068"/>
      <inertia ixx="0.0210426" ixy="0" ixz="0" iyy="0.0210426" iyz="0" izz="0.00894723"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.00135854" ixy="0" ixz="0" iyy="0.00135854" iyz="0" izz="0.00116447"/>
    </inertial>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.2286"/>
      <inertia ixx="0.0136678" ixy="0" ixz="0" iyy="0.0136678" iyz="0" izz="0.00581149"/>
    </inertial>
  </link>

  <joint name="joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.5879"/>
      <inertia ixx="0.0151888" ixy="0" ixz="0" iyy="0.0151888" iyz="0" izz="0.00645821"/>
    </inertial>
  </link>

  <joint name="joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.175"/>
  </joint>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.22595"/>
      <inertia ixx="0.00748849" ixy="0" ixz="0" iyy="0.00748849" iyz="0" izz="0.0022067"/>
    </inertial>
  </link>

  <joint name="joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.175"/>
  </joint>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.66656"/>
      <inertia ixx="0.00243039" ixy="0" ixz="0" iyy="0.00243039" iyz="0" izz="0.00208319"/>
    </inertial>
  </link>

  <joint name="joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.175"/>
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.000593015" ixy="0" ixz="0" iyy="0.000593015" iyz="0" izz="0.000744716"/>
    </inertial>
  </link>

  <!-- fixed links: merged into panda_link7's body by the loader (docs/model.md) -->
  <joint name="joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="panda_link8"/>
  <joint name="tool0_fixed" type="fixed">
    <parent link="panda_link8"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 0 -0.785398163397448"/>
  </joint>
  <link name="tool0">
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
