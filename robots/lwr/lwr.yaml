# 7-DoF LWR-III-like arm on a pedestal: metric and groups (see workbench/model/robot.py for the format).
version: 1
name: lwr
metric_unit: 0.01          # one metric unit = 1 cm
resolution: 1.0            # as for the study's light-weight arms on Justin
default_group: arm
groups:
  arm: [a1, a2, a3, a4, a5, a6, a7]
  shoulder: [a1, a2, a3]
  wrist: [a5, a6, a7]
presets: [arm, shoulder]
collision_classes:
  arm: [base_link, link_1, link_2, link_3, link_4, link_5, link_6, link_7]
allowed_collisions: []
named_configurations:
  home: {a2: 0.5, a4: 1.2, a6: 0.6}
  zero: {}
# Accelerations and jerks of time-parameterised trajectories (docs/trajectories.md; the
# velocities are the URDF's). Assumed values, about half a second to full speed.
joint_limits:
  arm: {max_acceleration: 5.0, max_jerk: 50.0}
  a5: {max_acceleration: 6.0, max_jerk: 60.0}
  a6: {max_acceleration: 6.0, max_jerk: 60.0}
  a7: {max_acceleration: 6.0, max_jerk: 60.0}
