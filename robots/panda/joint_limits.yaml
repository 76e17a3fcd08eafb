# Accelerations and jerks of time-parameterised trajectories, in the format of MoveIt's
# joint_limits.yaml (docs/trajectories.md): the arm's from Franka Emika's data sheet
# ("Robot and interface specifications"), the fingers' assumed. Velocities: the URDF's.
# Not part of example-robot-data (see README.md).
joint_limits:
  panda_joint1: {has_acceleration_limits: true, max_acceleration: 15.0, has_jerk_limits: true, max_jerk: 7500.0}
  panda_joint2: {has_acceleration_limits: true, max_acceleration: 7.5, has_jerk_limits: true, max_jerk: 3750.0}
  panda_joint3: {has_acceleration_limits: true, max_acceleration: 10.0, has_jerk_limits: true, max_jerk: 5000.0}
  panda_joint4: {has_acceleration_limits: true, max_acceleration: 12.5, has_jerk_limits: true, max_jerk: 6250.0}
  panda_joint5: {has_acceleration_limits: true, max_acceleration: 15.0, has_jerk_limits: true, max_jerk: 7500.0}
  panda_joint6: {has_acceleration_limits: true, max_acceleration: 20.0, has_jerk_limits: true, max_jerk: 10000.0}
  panda_joint7: {has_acceleration_limits: true, max_acceleration: 20.0, has_jerk_limits: true, max_jerk: 10000.0}
  panda_finger_joint1: {has_acceleration_limits: true, max_acceleration: 1.0, has_jerk_limits: true, max_jerk: 10.0}
