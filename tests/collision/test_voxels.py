"""The voxel occupancy layer, tested inside the compiled filter, gives python-fcl's answers
for explicit boxes in place of the occupied (and, for the blocked classes, unknown) voxels."""

from __future__ import annotations

import numpy as np
import pytest

from tests.collision.agreement import assert_same_answers, random_and_near
from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.collision.layers import FREE_VOXEL, OCCUPIED, UNKNOWN
from workbench.collision.reference import ReferenceChecker

ORIGIN, SIZE, SHAPE = np.array([-1.25, -1.25, 0.0]), 0.1, (25, 25, 25)


def _grid(seed: int) -> np.ndarray:
    """Free space with occupied blobs and an unknown slab, the robot's column kept free."""
    rng = np.random.default_rng(seed)
    centres = ORIGIN + SIZE * (np.indices(SHAPE).reshape(3, -1).T + 0.5)
    states = np.full(len(centres), FREE_VOXEL, dtype=np.uint8)
    for blob in rng.uniform((-1.2, -1.2, 0.2), (1.2, 1.2, 2.2), (8, 3)):
        states[np.linalg.norm(centres - blob, axis=1) < rng.uniform(0.1, 0.3)] = OCCUPIED
    states[(centres[:, 0] > 0.8) & (states == FREE_VOXEL)] = UNKNOWN
    states[(centres[:, 2] > 2.0) & (states == FREE_VOXEL)] = UNKNOWN
    states[np.linalg.norm(centres[:, :2], axis=1) < 0.45] = FREE_VOXEL
    return states.reshape(SHAPE)


def _boxes(states: np.ndarray, state: int) -> list[Obstacle]:
    return [Obstacle.box(f"v{i}", (SIZE,) * 3, ORIGIN + SIZE * (index + 0.5))
            for i, index in enumerate(np.argwhere(states == state))]


class ExplicitBoxes:
    """Independent expectation: checkers with one box obstacle per blocking voxel (the
    obstacle path, itself tested against fcl), the unknown ones for the blocked classes only."""

    def __init__(self, robot, states, unknown_blocks, padding):
        self.occupied = CollisionChecker(robot, _boxes(states, OCCUPIED), padding=padding)
        classes = None if unknown_blocks is None else set(unknown_blocks)
        self.unknown = CollisionChecker(robot, _boxes(states, UNKNOWN), padding=padding, classes=classes,
                                        self_collision=False)

    def is_valid_batch(self, Q):
        return self.occupied.is_valid_batch(Q) & self.unknown.is_valid_batch(Q)


@pytest.mark.parametrize("unknown_blocks", [None, {"arm"}])
@pytest.mark.parametrize("padding", [0.0, 0.02])
def test_voxels_agree_with_explicit_boxes_and_fcl(kr16, unknown_blocks, padding):
    states = _grid(3)
    checker = CollisionChecker(kr16, [], padding=padding)
    checker.set_voxels(ORIGIN, SIZE, states, unknown_blocks)
    reference = ReferenceChecker(checker)
    explicit = ExplicitBoxes(kr16, states, unknown_blocks, padding)
    for Q in random_and_near(reference, kr16, 400, 60, seed=1, near_seed=2):
        expected = assert_same_answers(checker, reference, Q, single=40)
        np.testing.assert_array_equal(explicit.is_valid_batch(Q), expected)
        assert 0.1 < expected.mean() < 0.9


def test_unknown_space_blocks_only_the_listed_classes(kr16):
    q = np.zeros(kr16.dof)
    shape = next(s for s in kr16.shapes if s.link == "sensor_head")
    head = (kr16.fk_reference(q)["sensor_head"] @ shape.origin)[:3, 3]
    origin, size = head - 0.5, 0.04                           # the head box's centre lies in voxel (12, 12, 12)
    states = np.full(SHAPE, FREE_VOXEL, dtype=np.uint8)
    states[12, 12, 12] = UNKNOWN
    checker = CollisionChecker(kr16, [])
    checker.set_voxels(origin, size, states, unknown_blocks={"arm"})
    assert checker.is_valid(q)                               # the sensor head may look into unknown space
    checker.set_voxels(origin, size, states, unknown_blocks=None)
    assert not checker.is_valid(q)
    states[12, 12, 12] = OCCUPIED
    checker.set_voxels(origin, size, states, unknown_blocks={"arm"})
    assert not checker.is_valid(q)                           # occupied blocks every class


def test_update_equals_a_fresh_grid_and_combines_with_obstacles(kr16):
    obstacles = [Obstacle.box("table", (0.6, 1.2, 0.05), (1.0, 0.0, 0.7))]
    checker = CollisionChecker(kr16, obstacles)
    checker.set_voxels(ORIGIN, SIZE, _grid(5), {"arm"})
    version = checker.version("voxels")
    checker.update_voxels(_grid(6))
    assert checker.version("voxels") > version
    fresh = CollisionChecker(kr16, obstacles)
    fresh.set_voxels(ORIGIN, SIZE, _grid(6), {"arm"})
    Q = np.random.default_rng(0).uniform(kr16.lower, kr16.upper, (500, kr16.dof))
    expected = ReferenceChecker(fresh).is_valid_batch(Q)
    np.testing.assert_array_equal(checker.is_valid_batch(Q), expected)
    np.testing.assert_array_equal(fresh.is_valid_batch(Q), expected)
    checker.clear_voxels()
    np.testing.assert_array_equal(checker.is_valid_batch(Q), CollisionChecker(kr16, obstacles).is_valid_batch(Q))


def test_bad_grids_are_refused(kr16):
    checker = CollisionChecker(kr16, [])
    with pytest.raises(ValueError, match="set_voxels"):
        checker.update_voxels(np.zeros(SHAPE, dtype=np.uint8))
    with pytest.raises(ValueError, match="origin"):
        checker.set_voxels([np.nan, 0, 0], SIZE, np.zeros(SHAPE, dtype=np.uint8))
    with pytest.raises(ValueError, match="size"):
        checker.set_voxels(ORIGIN, np.inf, np.zeros(SHAPE, dtype=np.uint8))
    with pytest.raises(ValueError, match="0 \\(unknown\\)"):
        checker.set_voxels(ORIGIN, SIZE, np.full(SHAPE, 3, dtype=np.uint8))
    checker.set_voxels(ORIGIN, SIZE, np.zeros(SHAPE, dtype=np.uint8))
    with pytest.raises(ValueError, match="shape"):
        checker.update_voxels(np.zeros((4, 4, 4), dtype=np.uint8))
