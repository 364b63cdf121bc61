# Actuators of sea7 (docs/robots.md): one series elastic actuator per joint, heavier at the
# base, lighter at the wrist. B is the rotor inertia reflected through the gear (N^2 J_r:
# N = 100 with J_r = 8e-5, 5e-5 and 2e-6 kg m^2); K_t is the spring (about 52, 35 and
# 9 N m/deg); D_t gives the motor-side transmission modes damping ratios 0.09-0.16. torque_limit is the
# Panda's joint torque (87 / 12 N m). Ranges: the Panda's (from the URDF).
name: sea7
description: 7-DOF compliant arm of the Panda class (Panda kinematics, series elastic actuators)
actuators:
  - {joint: joint1, K_t: 3000, D_t: 15,  B: 0.8,  D_m: 8,   torque_limit: 87}
  - {joint: joint2, K_t: 3000, D_t: 15,  B: 0.8,  D_m: 8,   torque_limit: 87}
  - {joint: joint3, K_t: 2000, D_t: 10,  B: 0.5,  D_m: 5,   torque_limit: 87}
  - {joint: joint4, K_t: 2000, D_t: 10,  B: 0.5,  D_m: 5,   torque_limit: 87}
  - {joint: joint5, K_t: 500,  D_t: 0.6, B: 0.02, D_m: 0.2, torque_limit: 12}
  - {joint: joint6, K_t: 500,  D_t: 0.6, B: 0.02, D_m: 0.2, torque_limit: 12}
  - {joint: joint7, K_t: 500,  D_t: 0.6, B: 0.02, D_m: 0.2, torque_limit: 12}
