group_name: arm
allowed_planning_time: 2.5
start_state:
  joint_state: {name: [A1], position: [0.2]}
goal_constraints:
  - joint_constraints:
      - {joint_name: A1, position: 1.0, tolerance_above: 0.0, tolerance_below: 0.0, weight: 1.0}
      - {joint_name: A2, position: -1.0}
path_constraints:
  orientation_constraints:
    - {link_name: tool0, absolute_x_axis_tolerance: 0.1}
