# Actuators of compact4 (docs/method.md §7): one series viscoelastic actuator per joint.
# K_t is the paper's (188, 188, 103, 103 N m/rad, Kashiri et al. 2014 §4.1); D_t, B, D_m
# and the torque limits are a reconstruction of an arm of that class (not published).
# B3 = B4 = 0.1 kg m^2: with 0.3 the paper's scheme is unstable sampled at 1 kHz (see
# docs/model.md and scenarios/stability_B0.3_T1ms.yaml).
# Actuator limits (also a reconstruction, docs/model.md "Actuator limits"): a peak motor torque
# of 5 times the position loop's Γ, and a no-load speed of 10 rad/s (link side) with the full
# torque up to 5 rad/s. The paper's nine runs stay inside them (at most 110 N m and 3.5 rad/s).
name: compact4
actuators:
  - {joint: shoulder_flexion,   K_t: 188, D_t: 2.0, B: 0.60, D_m: 1.0, torque_limit: 30, motor_torque_limit: 150, motor_speed_limit: 10, range: [-3.14159265358979, 3.14159265358979]}
  - {joint: shoulder_abduction, K_t: 188, D_t: 2.0, B: 0.60, D_m: 1.0, torque_limit: 30, motor_torque_limit: 150, motor_speed_limit: 10, range: [-3.14159265358979, 3.14159265358979]}
  - {joint: upper_arm_rotation, K_t: 103, D_t: 1.0, B: 0.10, D_m: 0.5, torque_limit: 15, motor_torque_limit: 75, motor_speed_limit: 10, range: [-3.14159265358979, 3.14159265358979]}
  - {joint: elbow_flexion,      K_t: 103, D_t: 1.0, B: 0.10, D_m: 0.5, torque_limit: 15, motor_torque_limit: 75, motor_speed_limit: 10, range: [-3.14159265358979, 3.14159265358979]}
