"""Ray casting: exact hits against primitives and the voxels a ray crosses, each against a
plain reference (dense sampling along the ray)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from workbench.collision.checker import Obstacle
from workbench.exploration.raycast import (
    SEEN_FREE,
    SEEN_OCCUPIED,
    first_hits,
    observe_rays,
    ray_intervals,
    visible_voxels,
)
from workbench.exploration.voxels import FREE, OCCUPIED, UNKNOWN, VoxelMap, distance_to_obstacle


def turned(degrees, axis="xyz"):
    return Rotation.from_euler(axis, degrees, degrees=True).as_matrix()


SHAPES = [
    Obstacle.box("box", (0.4, 0.2, 0.3), (1.0, 0.1, 0.0), turned((20, 35, -10))),
    Obstacle.sphere("sphere", 0.25, (0.8, -0.3, 0.2)),
    Obstacle.cylinder("cylinder", 0.15, 0.6, (1.2, 0.0, 0.3), turned((70, 0, 30))),
    Obstacle.capsule("capsule", 0.1, 0.5, (0.9, 0.2, -0.2), turned((0, 80, 0))),
]


def reference_hit(obstacle, origin, direction, max_range, step=2e-4):
    t = np.arange(0.0, max_range, step)
    inside = distance_to_obstacle(obstacle, origin + t[:, None] * direction) == 0.0
    return t[np.argmax(inside)] if inside.any() else None


@pytest.mark.parametrize("obstacle", SHAPES, ids=lambda o: o.name)
def test_first_hit_matches_dense_sampling(obstacle):
    rng = np.random.default_rng(1)
    aim = obstacle.pose[:3, 3] / np.linalg.norm(obstacle.pose[:3, 3])
    directions = aim + 0.25 * rng.normal(size=(60, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    origin = np.zeros(3)
    distance, which = first_hits(origin, directions, [obstacle], 2.0)
    hits = 0
    for d, w, direction in zip(distance, which, directions):
        expected = reference_hit(obstacle, origin, direction, 2.0)
        if expected is None:
            assert w == -1 and d == 2.0
        else:
            hits += 1
            assert w == 0 and abs(d - expected) < 5e-4
    assert hits >= 5  # the case exercises hits, not only misses


def test_ray_starting_inside_hits_at_zero_and_nearest_obstacle_wins():
    near = Obstacle.box("near", (0.2, 2, 2), (1.0, 0, 0))
    far = Obstacle.box("far", (0.2, 2, 2), (1.5, 0, 0))
    distance, which = first_hits(np.zeros(3), np.array([[1.0, 0, 0], [-1.0, 0, 0]]), [far, near], 3.0)
    assert distance.tolist() == pytest.approx([0.9, 3.0]) and which.tolist() == [1, -1]
    distance, which = first_hits(np.array([1.0, 0, 0]), np.array([[0.0, 1.0, 0.0]]), [far, near], 3.0)
    assert distance[0] == 0.0 and which[0] == 1


def observe(grid, origins, directions, lengths, hits):
    observed = np.zeros(grid.states.size, dtype=np.uint8)
    observe_rays(grid.origin, grid.voxel_size, np.array(grid.shape), np.atleast_2d(origins).astype(float),
                 np.atleast_2d(directions).astype(float), np.asarray(lengths, dtype=float), np.asarray(hits), observed)
    return observed.reshape(grid.shape)


def test_hand_made_ray_marks_the_crossed_voxels_free_and_the_hit_voxel_occupied():
    grid = VoxelMap.box((0, 0, 0), (5, 3, 3), voxel_size=1.0)
    wall = Obstacle.box("wall", (1, 1, 1), (3.5, 1.5, 1.5))
    origin, direction = np.array([0.5, 1.5, 1.5]), np.array([[1.0, 0.0, 0.0]])
    length, which = first_hits(origin, direction, [wall], 10.0)
    assert length[0] == pytest.approx(2.5)
    observed = observe(grid, origin, direction, length, which >= 0)
    expected = np.zeros(grid.shape, dtype=np.uint8)
    expected[0:3, 1, 1] = SEEN_FREE
    expected[3, 1, 1] = SEEN_OCCUPIED
    assert np.array_equal(observed, expected)


def test_ray_from_outside_the_grid_and_beyond_it_marks_only_grid_voxels():
    grid = VoxelMap.box((0, 0, 0), (4, 1, 1), voxel_size=1.0)
    observed = observe(grid, [-2.0, 0.5, 0.5], [1.0, 0.0, 0.0], [10.0], [True])   # hit far outside
    assert observed[:, 0, 0].tolist() == [SEEN_FREE] * 4
    observed = observe(grid, [-2.0, 0.5, 0.5], [1.0, 0.0, 0.0], [3.2], [True])    # hit in voxel 1
    assert observed[:, 0, 0].tolist() == [SEEN_FREE, SEEN_OCCUPIED, 0, 0]


def reference_voxels(grid, origin, direction, length, step=1e-4):
    t = np.arange(0.0, length, step)
    index, inside = grid.voxel_of(origin + t[:, None] * direction)
    return {tuple(i) for i in index[inside]}


def test_voxel_traversal_matches_dense_sampling():
    grid = VoxelMap.box((-1, -1, -1), (1, 1, 1), voxel_size=0.1)
    rng = np.random.default_rng(3)
    for _ in range(40):
        origin = rng.uniform(-1.3, 1.3, 3)
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        length = rng.uniform(0.2, 2.5)
        observed = observe(grid, origin, direction, [length], [False])
        walked = {tuple(i) for i in np.argwhere(observed)}
        assert walked == reference_voxels(grid, origin, direction, length)


def test_visible_voxels_stop_at_the_first_occupied_voxel():
    states = np.full((6, 1, 1), UNKNOWN, dtype=np.uint8)
    states[1, 0, 0] = FREE
    states[3, 0, 0] = OCCUPIED
    seen = np.zeros(states.size, dtype=np.uint8)
    visible_voxels(np.zeros(3), 1.0, np.array(states.shape), states.reshape(-1), np.array([[0.5, 0.5, 0.5]]),
                   np.array([[1.0, 0.0, 0.0]]), 10.0, OCCUPIED, seen)
    assert seen.tolist() == [1, 1, 1, 1, 0, 0]


def test_compiled_hits_equal_the_numpy_intervals():
    rng = np.random.default_rng(7)
    origins = rng.uniform(-0.5, 0.5, (300, 3))
    directions = rng.normal(size=(300, 3)) + [1.5, 0, 0]
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    distance, which = first_hits(origins, directions, SHAPES, 2.0)
    expected_distance, expected_which = np.full(300, 2.0), np.full(300, -1)
    for index, obstacle in enumerate(SHAPES):
        low, high = ray_intervals(obstacle, origins, directions)
        entry = np.maximum(low, 0.0)
        hit = (low <= high) & (high >= 0.0) & (entry < expected_distance)
        expected_distance[hit], expected_which[hit] = entry[hit], index
    assert np.allclose(distance, expected_distance) and np.array_equal(which, expected_which)
    assert len(set(which.tolist())) == len(SHAPES) + 1   # every shape and a miss occur
