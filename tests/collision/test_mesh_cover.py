"""Mesh robots: the hull's support set bounds every vertex, witnesses lie on the surface,
spheres lie inside, and the filtered checker gives plain fcl's answers on random and
near-contact samples."""

from __future__ import annotations

import numpy as np
import pytest

from tests.collision.agreement import assert_same_answers, random_and_near
from tests.conftest import random_boxes
from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.collision.mesh_cover import cover_mesh
from workbench.collision.reference import ReferenceChecker
from workbench.model.robot import Robot


@pytest.fixture(scope="module")
def panda() -> Robot:
    return Robot.load("panda")


def test_hull_support_set_and_witnesses(panda):
    import trimesh

    for shape in (s.shape for s in panda.shapes if s.shape.kind == "mesh"):
        cover = cover_mesh(shape.vertices, shape.faces)
        hull = cover.hull + cover.centre
        # every vertex lies in the support set's hull: no direction sees a vertex beyond it
        directions = np.random.default_rng(0).normal(size=(500, 3))
        assert ((shape.vertices @ directions.T).max(axis=0) <= (hull @ directions.T).max(axis=0) + 1e-12).all()
        mesh = trimesh.Trimesh(shape.vertices, shape.faces)
        _, distance, _ = trimesh.proximity.closest_point(mesh, cover.points + cover.centre)
        assert distance.max() < 1e-9                                        # witnesses are surface points


@pytest.mark.parametrize("padding", [0.0, 0.02])
def test_mesh_robot_agrees_with_plain_fcl(panda, padding):
    obstacles = random_boxes(25, seed=3, keep_out=0.3)
    obstacles += [Obstacle.cylinder("post", 0.06, 1.2, (0.5, -0.3, 0.6)), Obstacle.sphere("ball", 0.1, (-0.4, 0.4, 0.9))]
    checker = CollisionChecker(panda, obstacles, padding=padding)
    reference = ReferenceChecker(checker)
    for Q in random_and_near(reference, panda, 600, 120, seed=4, near_seed=5):
        assert 0.1 < assert_same_answers(checker, reference, Q, single=20).mean() < 0.95


def test_inscribed_spheres_lie_inside_the_solid(panda):
    import trimesh

    for shape in (s.shape for s in panda.shapes if s.shape.kind == "mesh"):
        cover = cover_mesh(shape.vertices, shape.faces)
        spheres = cover.spheres.copy()
        spheres[:, :3] += cover.centre
        mesh = trimesh.Trimesh(shape.vertices, shape.faces)
        assert len(spheres) > 0 and mesh.contains(spheres[:, :3]).all()
        _, distance, _ = trimesh.proximity.closest_point(mesh, spheres[:, :3])
        assert (spheres[:, 3] < distance).all()                             # inside, clear of every triangle
        reach = np.linalg.norm(shape.vertices[None] - spheres[:, None, :3], axis=2).max(axis=1)
        assert (spheres[:, 4] >= reach).all()


def test_self_collisions_of_mesh_links_agree_with_fcl(panda):
    checker = CollisionChecker(panda, [])
    reference = ReferenceChecker(checker)
    for Q in random_and_near(reference, panda, 800, 60, seed=6, near_seed=8):
        assert assert_same_answers(checker, reference, Q).mean() < 0.98          # self contacts occur


def test_cover_decides_more_than_one_bounding_box(panda):
    obstacles = random_boxes(25, seed=3, keep_out=0.3)
    Q = np.random.default_rng(7).uniform(panda.lower, panda.upper, (1000, panda.dof))
    sent = {}
    for cover in (True, False):
        checker = CollisionChecker(panda, obstacles, mesh_cover=cover)
        checker.is_valid_batch(Q)
        sent[cover] = checker.counter.exact_configurations
    assert sent[True] < 0.3 * sent[False]
