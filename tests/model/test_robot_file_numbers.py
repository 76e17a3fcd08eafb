"""Every number of a URDF (origins, axes, limits, mimic factors, sizes, radii, lengths, mesh
scales and vertices) and of an SRDF is finite and within its bound when the robot loads, and
the error names the file, the element and the value: a NaN origin once made a robot's shapes
invisible to the collision filters (a false success)."""

from __future__ import annotations

import pytest
import trimesh

from workbench.model.robot import MAX_LINKS, Robot, RobotModelError

JOINT = ('<joint name="a1" type="revolute"><parent link="base"/><child link="arm"/>'
         '<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
         '<limit lower="{lower}" upper="1.5" effort="1" velocity="1"/></joint>')
LINK = '<link name="arm"><collision><origin xyz="{shape_xyz}"/><geometry>{geometry}</geometry></collision></link>'


def one_joint_arm(tmp_path, name: str = "arm1", **changes) -> str:
    values = {"xyz": "0 0 0.5", "rpy": "0 0 0", "axis": "0 0 1", "lower": "-1.5", "shape_xyz": "0.5 0 0",
              "geometry": '<box size="1 0.1 0.1"/>', **changes}
    urdf = (f'<robot name="{name}"><link name="base"/>' + LINK.format(**values) + JOINT.format(**values)
            + "</robot>")
    path = tmp_path / f"{name}.urdf"
    path.write_text(urdf)
    return str(path)


def test_the_arm_loads(tmp_path):
    assert Robot.from_urdf(one_joint_arm(tmp_path)).dof == 1


@pytest.mark.parametrize("changes, element, value", [
    ({"xyz": "nan 0 0"}, "joint 'a1' <origin>", "nan"),
    ({"xyz": "0 0 1e9"}, "joint 'a1' <origin> xyz", "1000000000.0"),
    ({"rpy": "0 inf 0"}, "joint 'a1' <origin>", "nan"),
    ({"axis": "nan 0 1"}, "joint 'a1' <axis xyz>", "nan"),
    ({"lower": "-1e300"}, "joint 'a1' <limit lower upper>", "-1e+300"),
    ({"shape_xyz": "0 nan 0"}, "link 'arm' <collision> <origin>", "nan"),
    ({"geometry": '<box size="nan 0.1 0.1"/>'}, "link 'arm' <collision> <box size>", "nan"),
    ({"geometry": '<box size="1 0 0.1"/>'}, "link 'arm' <collision> <box size>", "0.0"),
    ({"geometry": '<box size="1 1e30 0.1"/>'}, "link 'arm' <collision> <box size>", "1e+30"),
    ({"geometry": '<sphere radius="-0.1"/>'}, "link 'arm' <collision> <sphere radius>", "-0.1"),
    ({"geometry": '<cylinder radius="0.1" length="inf"/>'}, "link 'arm' <collision> <cylinder radius length>", "inf"),
])
def test_a_number_out_of_bounds_is_refused_naming_file_element_and_value(tmp_path, changes, element, value):
    with pytest.raises(RobotModelError) as refused:
        Robot.from_urdf(one_joint_arm(tmp_path, **changes))
    message = str(refused.value)
    assert "arm1.urdf" in message and element in message and value in message, message


def mesh_file(tmp_path, scale_vertex: float = 1.0) -> str:
    mesh = trimesh.Trimesh(vertices=[[0, 0, 0], [scale_vertex, 0, 0], [0, scale_vertex, 0]], faces=[[0, 1, 2]])
    mesh.export(tmp_path / "part.stl")
    return "part.stl"


@pytest.mark.parametrize("vertex, scale, named", [
    (3e38, "1 1 1", "has a vertex at"),   # a triangle with 3e38 m legs once gave a false success
    (0.5, "nan 1 1", "<mesh scale>"),
    (0.5, "1 0 1", "<mesh scale> holds a zero"),
    (2000.0, "1 1 1", "has a vertex at"),
])
def test_mesh_scales_and_vertices_are_bounded(tmp_path, vertex, scale, named):
    geometry = f'<mesh filename="{mesh_file(tmp_path, vertex)}" scale="{scale}"/>'
    with pytest.raises(RobotModelError, match=named):
        Robot.from_urdf(one_joint_arm(tmp_path, geometry=geometry))
    assert Robot.from_urdf(one_joint_arm(tmp_path, geometry=f'<mesh filename="{mesh_file(tmp_path, 0.5)}"/>'))


def test_a_robot_of_too_many_links_is_refused(tmp_path):
    count = MAX_LINKS + 1
    links = "".join(f'<link name="l{i}"/>' for i in range(count))
    joints = "".join(f'<joint name="j{i}" type="fixed"><parent link="l{i}"/><child link="l{i + 1}"/></joint>'
                     for i in range(count - 1))
    (tmp_path / "long.urdf").write_text(f'<robot name="long">{links}{joints}</robot>')
    with pytest.raises(RobotModelError, match=f"{count} links.*MAX_LINKS={MAX_LINKS}"):
        Robot.from_urdf(tmp_path / "long.urdf")


def test_an_srdf_state_value_beyond_the_bound_is_refused(tmp_path):
    urdf = one_joint_arm(tmp_path)
    (tmp_path / "arm1.srdf").write_text(
        '<robot name="arm1"><group name="arm"><joint name="a1"/></group>'
        '<group_state name="far" group="arm"><joint name="a1" value="1e9"/></group_state></robot>')
    with pytest.raises(RobotModelError, match="group_state 'far'.*1e9"):
        Robot.from_urdf(urdf)
