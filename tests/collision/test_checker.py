"""Collision checking: the filtered, batched checker gives exactly python-fcl's answers."""

from __future__ import annotations

import fcl
import numpy as np
import pytest
import yourdfpy

from tests.collision.agreement import assert_same_answers, random_and_near
from tests.conftest import random_boxes
from tests.model.test_robot import write_mesh_gripper
from workbench.collision.acm import allowed_collisions
from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.collision.reference import ReferenceChecker
from workbench.model.robot import Robot


def _fcl_geometry(geometry):
    if geometry.box is not None:
        return fcl.Box(*geometry.box.size)
    if geometry.sphere is not None:
        return fcl.Sphere(geometry.sphere.radius)
    if geometry.cylinder is not None:
        return fcl.Cylinder(geometry.cylinder.radius, geometry.cylinder.length)
    raise AssertionError("only primitives in this reference")


class YourdfpyFclReference:
    """Brute force with nothing of the product's geometry code: yourdfpy parses the URDF and
    computes FK, fcl tests every collision element pair that the product does not allow."""

    def __init__(self, robot: Robot, obstacles: list[Obstacle], self_collision: bool):
        self.urdf = yourdfpy.URDF.load(str(robot.urdf_path), load_meshes=False)
        self.robot = robot
        self.elements = [
            (link.name, _fcl_geometry(c.geometry), np.eye(4) if c.origin is None else c.origin)
            for link in self.urdf.robot.links for c in link.collisions
        ]
        self.obstacles = [fcl.CollisionObject(_fcl_geometry_of(o), _tf(o.pose)) for o in obstacles]
        allowed = allowed_collisions(robot)
        self.self_pairs = [
            (i, j) for i in range(len(self.elements)) for j in range(i + 1, len(self.elements))
            if self_collision and self.elements[i][0] != self.elements[j][0]
            and frozenset((self.elements[i][0], self.elements[j][0])) not in allowed
        ]

    def is_valid(self, q) -> bool:
        self.urdf.update_cfg(dict(zip(self.robot.joint_names, q)))
        objects = [
            fcl.CollisionObject(geometry, _tf(self.urdf.get_transform(link) @ origin))
            for link, geometry, origin in self.elements
        ]
        collide = lambda a, b: fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0
        if any(collide(o, obstacle) for o in objects for obstacle in self.obstacles):
            return False
        return not any(collide(objects[i], objects[j]) for i, j in self.self_pairs)


def _fcl_geometry_of(obstacle: Obstacle):
    shape = obstacle.shape
    return {"box": lambda: fcl.Box(*shape.size), "sphere": lambda: fcl.Sphere(shape.radius),
            "capsule": lambda: fcl.Capsule(shape.radius, shape.length),
            "cylinder": lambda: fcl.Cylinder(shape.radius, shape.length)}[shape.kind]()


def _tf(pose):
    return fcl.Transform(pose[:3, :3], pose[:3, 3])


@pytest.fixture(scope="module")
def cell(kr16):
    return random_boxes(30, seed=7)


@pytest.mark.parametrize("self_collision", [True, False])
def test_matches_independent_yourdfpy_fcl_brute_force(kr16, cell, self_collision):
    checker = CollisionChecker(kr16, cell, self_collision=self_collision)
    reference = YourdfpyFclReference(kr16, cell, self_collision)
    rng = np.random.default_rng(11)
    Q = rng.uniform(kr16.lower, kr16.upper, (300, kr16.dof))
    expected = np.array([reference.is_valid(q) for q in Q])
    np.testing.assert_array_equal(checker.is_valid_batch(Q), expected)
    assert 0.1 < expected.mean() < 0.9  # both answers are exercised


@pytest.mark.parametrize("self_collision", [True, False])
@pytest.mark.parametrize("padding", [0.0, 0.025])
def test_matches_plain_fcl_on_random_and_near_contact_configurations(kr16, cell, self_collision, padding):
    checker = CollisionChecker(kr16, cell, self_collision=self_collision, padding=padding)
    reference = ReferenceChecker(checker)
    random, near = random_and_near(reference, kr16, 1000, 200, seed=5, near_seed=9)
    assert_same_answers(checker, reference, random, single=50)
    assert 0.2 < assert_same_answers(checker, reference, near, single=50).mean() < 0.8


def test_mesh_robot_and_mesh_obstacles_agree_with_fcl(tmp_path):
    robot = Robot.from_urdf(write_mesh_gripper(tmp_path))
    import trimesh

    mesh = trimesh.creation.icosphere(1, 0.15)
    from workbench.model.robot import Shape

    obstacles = [
        Obstacle("ball", Shape("mesh", vertices=np.asarray(mesh.vertices), faces=np.asarray(mesh.faces)), _pose((0.3, 0, 0.6))),
        Obstacle.cylinder("post", 0.05, 1.0, (-0.25, 0.1, 0.5)),
        Obstacle.capsule("bar", 0.04, 0.6, (0.0, 0.3, 0.8)),
        Obstacle.sphere("knob", 0.08, (0.0, -0.25, 0.7)),
    ]
    for padding in (0.0, 0.02):
        checker = CollisionChecker(robot, obstacles, padding=padding)
        reference = ReferenceChecker(checker)
        rng = np.random.default_rng(2)
        Q = rng.uniform(robot.lower, robot.upper, (400, robot.dof))
        expected = reference.is_valid_batch(Q)
        np.testing.assert_array_equal(checker.is_valid_batch(Q), expected)
        assert 0.05 < expected.mean() < 0.95
        assert checker.counter.exact_configurations > 0  # meshes have no inner witness


def _pose(position):
    pose = np.eye(4)
    pose[:3, 3] = position
    return pose


def test_first_invalid_respects_order_and_counts(kr16, cell):
    checker = CollisionChecker(kr16, cell)
    rng = np.random.default_rng(1)
    Q = rng.uniform(kr16.lower, kr16.upper, (200, kr16.dof))
    valid = checker.is_valid_batch(Q)
    checker.counter.reset()
    first = checker.first_invalid(Q)
    assert first == int(np.flatnonzero(~valid)[0])
    assert checker.counter.configurations == first + 1
    assert checker.first_invalid(Q[valid]) == -1


def test_a_batch_records_the_undecided_pairs_of_a_single_query(kr16, cell):
    """The pairs a batch hands to fcl for an undecided configuration are the ones a query of
    that configuration alone finds."""
    from workbench.collision import checker as module
    from workbench.collision import kernels as gk

    checker = CollisionChecker(kr16, cell, padding=0.01)
    reference = ReferenceChecker(checker)
    Q = random_and_near(reference, kr16, 0, 60, seed=3, near_seed=4)[1]
    status = np.empty(len(Q), dtype=np.int64)
    _, record, start = checker._classify(Q, status, stop_at_first=False)
    undecided = np.flatnonzero(status == gk.UNDECIDED)
    assert len(undecided) > 10
    for n in undecided:
        alone, rows = checker.undecided_pairs(Q[n])
        assert alone == gk.UNDECIDED
        np.testing.assert_array_equal(module._undecided_rows(record, start, n), rows)


def test_a_full_record_falls_back_to_single_queries(kr16, cell, monkeypatch):
    from workbench.collision import checker as module

    monkeypatch.setattr(module, "_RECORD_ROWS", 0)    # a record of one row per four configurations
    queries = []
    single_query = module.gk.undecided_pairs
    monkeypatch.setattr(module.gk, "undecided_pairs", lambda *args: queries.append(1) or single_query(*args))
    checker = CollisionChecker(kr16, cell, padding=0.01)
    reference = ReferenceChecker(checker)
    near = random_and_near(reference, kr16, 0, 60, seed=3, near_seed=4)[1]
    for Q in (near, *near[:, None]):
        expected = assert_same_answers(checker, reference, Q)
        assert checker.first_invalid(Q) == (-1 if expected.all() else int(np.argmin(expected)))
    assert queries


def test_collision_classes_select_links(kr16):
    # a box around where the sensor head is in the zero pose, away from the arm links
    flange = kr16.fk_reference(np.zeros(6))["sensor_head"]
    obstacle = [Obstacle.box("wall", (0.05, 0.4, 0.4), flange[:3, 3] + [0.2, 0, 0])]
    q = np.zeros(6)
    assert not CollisionChecker(kr16, obstacle).is_valid(q)
    assert not CollisionChecker(kr16, obstacle, classes={"sensor"}).is_valid(q)
    assert CollisionChecker(kr16, obstacle, classes={"arm"}).is_valid(q)


def test_allowed_collision_matrix(kr16):
    allowed = allowed_collisions(kr16)
    assert allowed[frozenset(("link_1", "link_2"))] == "adjacent"
    assert allowed[frozenset(("link_6", "sensor_head"))] == "adjacent"  # rigidly attached via the flange
    assert frozenset(("base_link", "sensor_head")) not in allowed  # the head can hit the base
    assert "never" in allowed.values()


def test_moving_an_obstacle_changes_the_answer(kr16):
    checker = CollisionChecker(kr16, [Obstacle.box("b", (0.3, 0.3, 0.3), (1.2, 0.0, 0.6))])
    q = np.zeros(6)
    assert not checker.is_valid(q)
    checker.move_obstacle("b", _pose((1.2, 1.0, 0.6)))
    assert checker.is_valid(q)


def test_duplicate_obstacle_names_are_rejected(kr16):
    box = Obstacle.box("same", (0.1, 0.1, 0.1), (1, 1, 1))
    with pytest.raises(ValueError, match="same"):
        CollisionChecker(kr16, [box, box])


@pytest.mark.parametrize("padding", [0.0, 0.025])
def test_cylinder_obstacles_agree_with_fcl(kr16, padding):
    """Cylinders are bounded (capsule ∩ box) and witnessed (inner capsule, inscribed boxes)
    rather than tested exactly: every answer must still be fcl's."""
    from scipy.spatial.transform import Rotation

    obstacles = [Obstacle.cylinder(f"post{i}", 0.05 + 0.03 * i, 0.3 + 0.2 * i, (0.6 + 0.1 * i, -0.6 + 0.3 * i, 0.3 + 0.25 * i))
                 for i in range(5)]
    obstacles.append(Obstacle.cylinder("tilted", 0.1, 0.5, (0.0, 0.9, 1.2), Rotation.from_euler("xyz", [0.5, 0.3, 0.1]).as_matrix()))
    obstacles.append(Obstacle.cylinder("disc", 0.3, 0.05, (-0.7, -0.3, 1.0)))
    checker = CollisionChecker(kr16, obstacles, padding=padding)
    reference = ReferenceChecker(checker)
    for Q in random_and_near(reference, kr16, 1500, 200, seed=0, near_seed=1):
        assert_same_answers(checker, reference, Q)


FLOATING_BOX = """\
<robot name="floating_box">
  <link name="world"/><link name="px"/><link name="py"/><link name="pz"/><link name="rx"/><link name="ry"/>
  <link name="palm"><collision><geometry><box size="0.08 0.02 0.1"/></geometry></collision></link>
  <joint name="x" type="prismatic"><parent link="world"/><child link="px"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="y" type="prismatic"><parent link="px"/><child link="py"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="z" type="prismatic"><parent link="py"/><child link="pz"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="roll" type="revolute"><parent link="pz"/><child link="rx"/><axis xyz="1 0 0"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
  <joint name="pitch" type="revolute"><parent link="rx"/><child link="ry"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
  <joint name="yaw" type="revolute"><parent link="ry"/><child link="palm"/><axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
</robot>
"""


@pytest.mark.parametrize("padding", [0.0, 0.005])
def test_a_box_near_a_cylinders_rim_is_decided_as_fcl_decides_it(tmp_path, padding):
    """A box (a palm) in random poses around the rim of a cylinder (the object it grasps),
    where the capsule and the box that bound the cylinder both stick out: the answers are
    fcl's, and the poses 0.5 mm or more apart are proven free without it (GJK on the
    cylinder itself)."""
    path = tmp_path / "floating_box.urdf"
    path.write_text(FLOATING_BOX)
    robot = Robot.from_urdf(path)
    radius, length = 0.05, 0.3
    checker = CollisionChecker(robot, [Obstacle.cylinder("object", radius, length, (0.0, 0.0, 0.0))], padding=padding)
    reference = ReferenceChecker(checker)
    rng = np.random.default_rng(23)
    count = 3000
    azimuth = rng.uniform(0, 2 * np.pi, count)
    out, up = radius + rng.uniform(-0.07, 0.07, count), rng.choice([-1, 1], count) * (length / 2 + rng.uniform(-0.07, 0.07, count))
    Q = np.column_stack([out * np.cos(azimuth), out * np.sin(azimuth), up, rng.uniform(-3.1, 3.1, (count, 3))])
    expected = assert_same_answers(checker, reference, Q, single=200)
    assert 0.2 < expected.mean() < 0.8
    palm = fcl.CollisionObject(fcl.Box(0.08, 0.02, 0.1), fcl.Transform())
    cylinder = fcl.CollisionObject(fcl.Cylinder(radius + padding, length + 2 * padding), fcl.Transform())
    apart = []
    for q, pose in zip(Q, robot.fk(Q, np.eye(4))[:, robot.link_index["palm"]], strict=True):
        palm.setTransform(fcl.Transform(pose[:3, :3], pose[:3, 3]))
        if fcl.distance(palm, cylinder, fcl.DistanceRequest(), fcl.DistanceResult()) > 5e-4:
            apart.append(q)
    apart = np.array(apart)
    assert len(apart) > 500
    before = checker.counter.exact_configurations
    assert checker.is_valid_batch(apart).all()
    assert checker.counter.exact_configurations == before
