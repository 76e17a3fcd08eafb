# KR16 hand-eye system: metric and groups (see workbench/model/robot.py for the format).
version: 1
name: kr16
metric_unit: 0.01          # one metric unit = 1 cm
resolution: 5.0            # the study's edge-checking resolution for the KR16
default_group: arm
groups:
  arm: [A1, A2, A3, A4, A5, A6]
  positioning: [A1, A2, A3]
  wrist: [A4, A5, A6]
presets: [arm, positioning]
collision_classes:
  sensor: [sensor_head]
  arm: [base_link, link_1, link_2, link_3, link_4, link_5, link_6]
allowed_collisions: []
named_configurations:
  home: {A2: -1.5707963, A3: 1.5707963}
  zero: {}
# Accelerations and jerks of time-parameterised trajectories (docs/trajectories.md; the
# velocities are the URDF's, KUKA's data sheet). KUKA publishes no acceleration limits: these
# are assumed, about half a second to full speed on the main axes, a quarter on the wrist.
joint_limits:
  positioning: {max_acceleration: 6.0, max_jerk: 60.0}
  A4: {max_acceleration: 24.0, max_jerk: 240.0}
  A5: {max_acceleration: 24.0, max_jerk: 240.0}
  A6: {max_acceleration: 40.0, max_jerk: 400.0}
