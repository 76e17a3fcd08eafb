"""Mesh robots: the hull's support set bounds every vertex, witnesses lie on the surface, the
core and the spheres lie inside the solid, the hull distance is a certified bound, and the
filtered checker gives plain fcl's answers on random and near-contact samples."""

from __future__ import annotations

import textwrap

import fcl
import numpy as np
import pytest
import trimesh

from tests.collision.agreement import assert_same_answers, random_and_near
from tests.conftest import random_boxes
from workbench.collision import kernels as gk
from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.collision.mesh_cover import cover_mesh, subdivide
from workbench.collision.reference import ReferenceChecker
from workbench.model.robot import Robot


@pytest.fixture(scope="module")
def panda() -> Robot:
    return Robot.load("panda")


@pytest.fixture(scope="module")
def panda_covers(panda) -> list:
    return [(s.shape, cover_mesh(s.shape.vertices, s.shape.faces)) for s in panda.shapes if s.shape.kind == "mesh"]


def _in_mesh_frame(cover, points: np.ndarray) -> np.ndarray:
    return points @ cover.frame[:3, :3].T + cover.frame[:3, 3]


def test_hull_support_set_and_witnesses(panda_covers):
    for shape, cover in panda_covers:
        hull = _in_mesh_frame(cover, cover.hull)
        # every vertex lies in the support set's hull: no direction sees a vertex beyond it
        directions = np.random.default_rng(0).normal(size=(500, 3))
        assert ((shape.vertices @ directions.T).max(axis=0) <= (hull @ directions.T).max(axis=0) + 1e-12).all()
        mesh = trimesh.Trimesh(shape.vertices, shape.faces)
        _, distance, _ = trimesh.proximity.closest_point(mesh, _in_mesh_frame(cover, cover.points))
        assert distance.max() < 1e-9                                        # witnesses are surface points


def test_boxes_around_the_hull_and_inside_the_core(panda_covers):
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    for _, cover in panda_covers:
        assert (np.abs(cover.hull) <= cover.half).all()
        assert (cover.inner_half > 0.0).all()
        inner = corners * cover.inner_half
        assert (inner @ cover.core[:, :3].T <= cover.core[:, 3]).all()
        np.testing.assert_allclose(cover.frame[:3, :3] @ cover.frame[:3, :3].T, np.eye(3), atol=1e-14)


def test_core_lies_inside_the_solid_below_every_dent(panda_covers):
    rng = np.random.default_rng(1)
    for shape, cover in panda_covers:
        assert len(cover.core) > 0 and len(cover.spheres) == 0 and 0.0 < cover.dent < 1e-3
        mesh = trimesh.Trimesh(shape.vertices, shape.faces)
        candidates = rng.uniform(-cover.half, cover.half, (4000, 3))
        inside = candidates[(candidates @ cover.core[:, :3].T <= cover.core[:, 3]).all(axis=1)]
        assert len(inside) > 100
        points = _in_mesh_frame(cover, inside)
        assert mesh.contains(points).all()
        _, distance, _ = trimesh.proximity.closest_point(mesh, points)
        assert distance.min() > 0.0
        # the surface never reaches deeper than the dent below the hull's planes
        hull_planes = cover.core + [0.0, 0.0, 0.0, cover.dent]
        local = (np.asarray(shape.vertices) - cover.frame[:3, 3]) @ cover.frame[:3, :3]
        corners, faces = subdivide(local, np.asarray(shape.faces), 0.004)
        surface = corners[faces].mean(axis=1)
        depth = np.min(hull_planes[:, 3] - surface @ hull_planes[:, :3].T, axis=1)
        assert depth.max() <= cover.dent


def test_a_concave_mesh_has_spheres_inside_instead_of_a_core():
    ring = trimesh.creation.annulus(0.05, 0.12, 0.06)
    cover = cover_mesh(ring.vertices, ring.faces)
    assert len(cover.core) == 0 and not cover.inner_half.any()
    spheres = cover.spheres.copy()
    spheres[:, :3] = _in_mesh_frame(cover, spheres[:, :3])
    assert len(spheres) > 0 and ring.contains(spheres[:, :3]).all()
    _, distance, _ = trimesh.proximity.closest_point(ring, spheres[:, :3])
    assert (spheres[:, 3] < distance).all()                             # inside, clear of every triangle
    reach = np.linalg.norm(ring.vertices[None] - spheres[:, None, :3], axis=2).max(axis=1)
    assert (spheres[:, 4] >= reach).all()


def _hull_object(cover) -> fcl.CollisionObject:
    hull = trimesh.Trimesh(cover.hull).convex_hull
    model = fcl.BVHModel()
    model.beginModel(len(hull.vertices), len(hull.faces))
    model.addSubModel(np.asarray(hull.vertices), np.asarray(hull.faces))
    model.endModel()
    return fcl.CollisionObject(model, fcl.Transform())


def _random_pose(rng: np.random.Generator) -> np.ndarray:
    pose = trimesh.transformations.random_rotation_matrix(rng.random(3))
    pose[:3, 3] = rng.uniform(-0.15, 0.15, 3)
    return pose


def test_hull_distance_is_a_certified_and_tight_lower_bound(panda):
    """GJK's bound never exceeds fcl's distance between two hulls (or a hull and a box, a
    capsule), and it converges to it when run without a margin to stop at."""
    checker = CollisionChecker(panda, [], self_collision=False)
    _, _, kind, param, _, _, _, _, points = checker._robot_arrays
    hulls = np.flatnonzero(kind == gk.HULL)
    objects = {int(p): _hull_object(cover_mesh(panda.shapes[s].shape.vertices, panda.shapes[s].shape.faces))
               for p, s in zip(hulls, checker._prims.shape_of[hulls])}
    solids = [(gk.BOX, [0.04, 0.02, 0.07], fcl.Box(0.08, 0.04, 0.14)),
              (gk.SWEPT_SPHERE, [0.03, 0.05, 0.0], fcl.Capsule(0.03, 0.1))]
    rng = np.random.default_rng(2)
    tight = 0
    for trial in range(300):
        a, b = (int(p) for p in rng.choice(hulls, 2, replace=False))
        prim_T = np.repeat(np.eye(4)[None], len(kind), axis=0)
        prim_T[a], prim_T[b] = _random_pose(rng), _random_pose(rng)
        if trial % 3 == 0:
            lower, _, _ = gk._hull_distance(gk.HULL, param, prim_T, a, gk.HULL, param, prim_T, b, points, np.inf)
            other = objects[b]
        else:
            solid_kind, half, geometry = solids[trial % 3 - 1]
            lower, _, _ = gk._hull_distance(gk.HULL, param, prim_T, a, solid_kind, np.array([half]), prim_T[b:b + 1], 0,
                                            points, np.inf)
            other = fcl.CollisionObject(geometry)
        mine = objects[a]
        mine.setTransform(fcl.Transform(prim_T[a, :3, :3], prim_T[a, :3, 3]))
        other.setTransform(fcl.Transform(prim_T[b, :3, :3], prim_T[b, :3, 3]))
        if fcl.collide(mine, other, fcl.CollisionRequest(), fcl.CollisionResult()):
            assert lower <= 1e-9
            continue
        distance = fcl.distance(mine, other, fcl.DistanceRequest(), fcl.DistanceResult())
        assert lower <= distance + 1e-9
        if distance > 1e-3:
            assert lower > distance - 1e-5      # fcl's own GJK stops at about a micrometre
            tight += 1
    assert tight > 50


@pytest.mark.parametrize("padding", [0.0, 0.02])
def test_mesh_robot_agrees_with_plain_fcl(panda, padding):
    obstacles = random_boxes(25, seed=3, keep_out=0.3)
    obstacles += [Obstacle.cylinder("post", 0.06, 1.2, (0.5, -0.3, 0.6)), Obstacle.sphere("ball", 0.1, (-0.4, 0.4, 0.9)),
                  Obstacle.capsule("rail", 0.03, 0.8, (0.0, -0.5, 0.4))]
    checker = CollisionChecker(panda, obstacles, padding=padding)
    reference = ReferenceChecker(checker)
    for Q in random_and_near(reference, panda, 600, 120, seed=4, near_seed=5):
        assert 0.1 < assert_same_answers(checker, reference, Q, single=20).mean() < 0.95


def test_self_collisions_of_mesh_links_agree_with_fcl(panda):
    checker = CollisionChecker(panda, [])
    reference = ReferenceChecker(checker)
    for Q in random_and_near(reference, panda, 1500, 150, seed=6, near_seed=8):
        assert assert_same_answers(checker, reference, Q).mean() < 0.98          # self contacts occur


def _ring_arm(folder) -> Robot:
    """An arm whose links are concave meshes (rings: no core, spheres inside) and a convex
    one (a box: a core), with a finger that can pass through the rings."""
    (folder / "meshes").mkdir()
    trimesh.creation.annulus(0.05, 0.12, 0.06).export(folder / "meshes" / "ring.stl")
    trimesh.creation.box((0.04, 0.04, 0.3)).export(folder / "meshes" / "finger.stl")
    trimesh.creation.box((0.3, 0.3, 0.1)).export(folder / "meshes" / "base.stl")
    urdf = folder / "ring_arm.urdf"
    urdf.write_text(textwrap.dedent("""\
        <robot name="ring_arm">
          <link name="base"><collision><geometry><mesh filename="meshes/base.stl"/></geometry></collision></link>
          <link name="ring1"><collision><origin xyz="0 0 0.12"/><geometry><mesh filename="meshes/ring.stl"/></geometry></collision></link>
          <link name="ring2"><collision><origin xyz="0 0 0.12"/><geometry><mesh filename="meshes/ring.stl"/></geometry></collision></link>
          <link name="finger"><collision><origin xyz="0 0 0.15"/><geometry><mesh filename="meshes/finger.stl"/></geometry></collision></link>
          <joint name="j1" type="revolute"><parent link="base"/><child link="ring1"/><origin xyz="0 0 0.05"/><axis xyz="1 0 0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
          <joint name="j2" type="revolute"><parent link="ring1"/><child link="ring2"/><origin xyz="0 0 0.24"/><axis xyz="0 1 0"/><limit lower="-2.8" upper="2.8" effort="1" velocity="1"/></joint>
          <joint name="j3" type="revolute"><parent link="ring2"/><child link="finger"/><origin xyz="0 0 0.24"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
        </robot>
        """))
    return Robot.from_urdf(urdf)


def test_concave_and_convex_mesh_links_agree_with_fcl(tmp_path):
    robot = _ring_arm(tmp_path)
    obstacles = [Obstacle.box("wall", (0.05, 1.0, 1.0), (0.35, 0.0, 0.5)), Obstacle.sphere("ball", 0.08, (0.0, 0.3, 0.6)),
                 Obstacle.capsule("bar", 0.02, 0.6, (-0.3, 0.0, 0.5))]
    checker = CollisionChecker(robot, obstacles)
    assert checker.self_pair_count > 0 and checker.primitive_count > len(robot.shapes)   # spheres in the rings
    reference = ReferenceChecker(checker)
    for Q in random_and_near(reference, robot, 1500, 150, seed=9, near_seed=10):
        assert 0.05 < assert_same_answers(checker, reference, Q, single=20).mean() < 0.95


def test_cover_decides_more_than_one_bounding_box(panda):
    obstacles = random_boxes(25, seed=3, keep_out=0.3)
    Q = np.random.default_rng(7).uniform(panda.lower, panda.upper, (1000, panda.dof))
    sent = {}
    for cover in (True, False):
        checker = CollisionChecker(panda, obstacles, mesh_cover=cover)
        checker.is_valid_batch(Q)
        sent[cover] = checker.counter.exact_configurations
    assert sent[True] < 0.1 * sent[False]
