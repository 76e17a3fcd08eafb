"""Robot model: URDF loading, kinematic trees, mimic joints, groups and errors."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yourdfpy

from workbench.model.robot import Robot, RobotModelError


def yourdfpy_poses(path, robot: Robot, q: np.ndarray) -> dict[str, np.ndarray]:
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False)
    values = dict(zip(robot.joint_names, q))
    values.update(robot.locked_joints)
    urdf.update_cfg({name: values[name] for name in urdf.actuated_joint_names})
    return {link: urdf.get_transform(link) for link in robot.links}


@pytest.mark.parametrize("name", ["kr16", "justin"])
def test_fk_matches_yourdfpy(name):
    robot = Robot.load(name)
    rng = np.random.default_rng(3)
    Q = rng.uniform(robot.lower, robot.upper, (12, robot.dof))
    batched = robot.fk(Q)
    for q, poses in zip(Q, batched):
        reference = yourdfpy_poses(robot.urdf_path, robot, q)
        for link, pose in zip(robot.links, poses):
            np.testing.assert_allclose(pose, reference[link], atol=1e-10, err_msg=link)


def write_mesh_gripper(folder) -> Path:
    """A URDF we did not write for the product: STL meshes behind package:// URIs, a tree
    with two fingers, one of them a mimic joint, and a continuous wrist."""
    package = folder / "demo_gripper"
    (package / "meshes").mkdir(parents=True)
    trimesh.creation.box((0.3, 0.3, 0.1)).export(package / "meshes" / "base.stl")
    trimesh.creation.cylinder(0.04, 0.5, sections=24).export(package / "meshes" / "arm.stl")
    trimesh.creation.icosphere(2, 0.05).export(package / "meshes" / "finger.stl")
    urdf = package / "urdf" / "gripper.urdf"
    urdf.parent.mkdir()
    urdf.write_text(textwrap.dedent("""\
        <robot name="demo_gripper">
          <link name="base"><collision><geometry><mesh filename="package://demo_gripper/meshes/base.stl"/></geometry></collision></link>
          <link name="arm"><collision><origin xyz="0 0 0.25"/><geometry><mesh filename="package://demo_gripper/meshes/arm.stl" scale="1 1 1"/></geometry></collision></link>
          <link name="wrist"/>
          <link name="left"><collision><geometry><mesh filename="../meshes/finger.stl"/></geometry></collision></link>
          <link name="right"><collision><geometry><mesh filename="../meshes/finger.stl"/></geometry></collision></link>
          <joint name="lift" type="prismatic"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.05"/><axis xyz="0 0 1"/><limit lower="0" upper="0.3" effort="1" velocity="1"/></joint>
          <joint name="shoulder" type="revolute"><parent link="arm"/><child link="wrist"/><origin xyz="0 0 0.5" rpy="0.1 0.2 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
          <joint name="spin" type="continuous"><parent link="wrist"/><child link="left"/><origin xyz="0.07 0 0.09"/><axis xyz="0 0 1"/></joint>
          <joint name="right_finger" type="revolute"><parent link="wrist"/><child link="right"/><origin xyz="-0.07 0 0.09"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/><mimic joint="spin" multiplier="-0.5" offset="0.1"/></joint>
        </robot>
        """))
    return urdf


def test_fk_of_a_foreign_mesh_urdf_with_mimic_joint(tmp_path):
    path = write_mesh_gripper(tmp_path)
    robot = Robot.from_urdf(path)
    assert robot.joint_names == ["lift", "shoulder", "spin"]
    assert {s.shape.kind for s in robot.shapes} == {"mesh"}
    rng = np.random.default_rng(0)
    for q in rng.uniform(robot.lower, robot.upper, (10, robot.dof)):
        reference = yourdfpy_poses(path, robot, q)
        for link, pose in zip(robot.links, robot.fk(q)[0]):
            np.testing.assert_allclose(pose, reference[link], atol=1e-10, err_msg=link)


def test_mimic_joint_follows_its_source(tmp_path):
    robot = Robot.from_urdf(write_mesh_gripper(tmp_path))
    q = robot.configuration({"spin": 1.0})
    poses = robot.fk_reference(q)
    relative = np.linalg.inv(poses["wrist"]) @ poses["right"]
    angle = np.arctan2(relative[1, 0], relative[0, 0])
    assert angle == pytest.approx(-0.5 * 1.0 + 0.1)


def test_missing_mesh_is_named(tmp_path):
    path = write_mesh_gripper(tmp_path)
    (path.parent.parent / "meshes" / "arm.stl").unlink()
    with pytest.raises(RobotModelError, match=r"arm\.stl.*link 'arm'"):
        Robot.from_urdf(path)


def test_malformed_urdf_is_reported(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(RobotModelError, match="malformed URDF broken.urdf"):
        Robot.from_urdf(path)


def test_joint_with_unknown_link_is_reported(tmp_path):
    path = tmp_path / "dangling.urdf"
    path.write_text(
        "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/><child link='ghost'/>"
        "<axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>"
    )
    with pytest.raises(RobotModelError, match="ghost"):
        Robot.from_urdf(path)


def test_unknown_joint_in_group_is_named(tmp_path):
    source = Robot.load("kr16").urdf_path
    path = tmp_path / "kr16.urdf"
    path.write_text(source.read_text())
    (tmp_path / "kr16.yaml").write_text("version: 1\ngroups:\n  arm: [A1, A2, A7]\n")
    with pytest.raises(RobotModelError, match=r"group 'arm'.*'A7'"):
        Robot.from_urdf(path)


def test_srdf_groups_and_disabled_pairs(tmp_path):
    source = Robot.load("kr16").urdf_path
    path = tmp_path / "kr16.urdf"
    path.write_text(source.read_text())
    (tmp_path / "kr16.srdf").write_text(
        "<robot name='kr16'><group name='wrist'><joint name='A4'/><joint name='A5'/><joint name='A6'/></group>"
        "<disable_collisions link1='link_1' link2='link_4' reason='user'/>"
        "<group_state name='up' group='wrist'><joint name='A5' value='1.0'/></group_state></robot>"
    )
    robot = Robot.from_urdf(path)
    assert robot.groups["wrist"] == ["A4", "A5", "A6"]
    assert frozenset(("link_1", "link_4")) in robot.allowed_collisions
    assert robot.named_configurations["up"][robot.joint_index["A5"]] == 1.0


def test_kr16_model(kr16):
    assert kr16.joint_names == ["A1", "A2", "A3", "A4", "A5", "A6"]
    assert kr16.collision_classes["sensor_head"] == "sensor"
    flange = kr16.fk_reference(kr16.home() * 0)["flange"]
    np.testing.assert_allclose(flange[:3, 3], [0.26 + 0.68 + 0.67 + 0.158, 0, 0.675 - 0.035], atol=1e-12)
    kinds = {(s.link, s.shape.kind) for s in kr16.shapes}
    assert ("link_2", "capsule") in kinds  # cylinder + end spheres fused into one capsule


def test_unknown_robot_name_lists_the_builtins():
    with pytest.raises(RobotModelError, match="kr16"):
        Robot.load("no_such_robot")


def test_indices_reject_unknown_joints(kr16):
    with pytest.raises(RobotModelError, match="A9"):
        kr16.indices(["A1", "A9"])
    assert list(kr16.indices("wrist")) == [3, 4, 5]
