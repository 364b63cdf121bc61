# Actuators of sea6 (docs/robots.md): one series elastic actuator per joint, heavier at the
# base, lighter at the wrist. B is the rotor inertia reflected through the gear (N^2 J_r:
# N = 100 with J_r = 1.2e-4, 6e-5 and 1.2e-6 kg m^2); K_t is the spring (about 70, 44 and
# 7 N m/deg); D_t gives the motor-side transmission modes damping ratios 0.07-0.15. torque_limit is the
# UR5's joint torque (150 / 28 N m). Ranges: the URDF's (+-2 pi, elbow +-pi).
name: sea6
description: 6-DOF compliant arm of the UR5 class (UR5 kinematics, series elastic actuators)
actuators:
  - {joint: shoulder_pan,  K_t: 4000, D_t: 20,  B: 1.2,   D_m: 10,  torque_limit: 150}
  - {joint: shoulder_lift, K_t: 4000, D_t: 20,  B: 1.2,   D_m: 10,  torque_limit: 150}
  - {joint: elbow,         K_t: 2500, D_t: 12,  B: 0.6,   D_m: 6,   torque_limit: 150}
  - {joint: wrist_1,       K_t: 400,  D_t: 0.3, B: 0.012, D_m: 0.1, torque_limit: 28}
  - {joint: wrist_2,       K_t: 400,  D_t: 0.3, B: 0.012, D_m: 0.1, torque_limit: 28}
  - {joint: wrist_3,       K_t: 400,  D_t: 0.3, B: 0.012, D_m: 0.1, torque_limit: 28}
