"""A planar two-link arm for planner tests: shoulder and elbow about z, links of 1.0 and 0.8 m."""

PLANAR_URDF = """<?xml version="1.0"?>
<robot name="planar2">
  <link name="base"><collision><origin xyz="0 0 -0.3"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="upper">
    <collision><origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.05" length="1.0"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="1.0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <link name="fore">
    <collision><origin xyz="0.4 0 0"/><geometry><box size="0.8 0.08 0.08"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute">
    <origin xyz="0 0 0"/><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="0" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <origin xyz="1.0 0 0"/><parent link="upper"/><child link="fore"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="0" velocity="1"/>
  </joint>
</robot>
"""
