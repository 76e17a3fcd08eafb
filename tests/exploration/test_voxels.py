"""The voxel map: regions of a scene, static voxels, ideal and log-odds updates, files."""

import numpy as np
import pytest

from workbench.collision.checker import Obstacle
from workbench.exploration.raycast import SEEN_FREE, SEEN_OCCUPIED
from workbench.exploration.voxels import FREE, OCCUPIED, UNKNOWN, LogOddsModel, VoxelMap, scene_map
from workbench.scenes.files import load_scene


def test_fill_box_takes_voxels_whose_centre_is_inside():
    grid = VoxelMap.box((0, 0, 0), (1, 1, 1), voxel_size=0.1)
    grid.fill_box((0.0, 0.0, 0.0), (0.3, 0.3, 0.3), FREE)
    assert grid.counts() == {"unknown": 1000 - 27, "free": 27, "occupied": 0}
    assert grid.state_at(np.array([[0.25, 0.25, 0.25], [0.35, 0.25, 0.25], [5.0, 5.0, 5.0]])).tolist() == \
        [FREE, UNKNOWN, FREE]  # outside the grid counts as free


def test_static_voxels_touch_the_obstacle_and_are_free_for_planning():
    grid = VoxelMap.box((0, 0, 0), (1, 1, 1), voxel_size=0.1, state=FREE)
    grid.mark_static([Obstacle.box("b", (0.2, 0.2, 0.2), (0.5, 0.5, 0.5))])
    # the box spans 0.4..0.6: voxels 4, 5 inside, 3 and 6 touch it at their faces
    assert set(np.unique(np.argwhere(grid.static)[:, 0])) <= {3, 4, 5, 6}
    assert grid.static[4:6, 4:6, 4:6].all() and grid.static[3, 4, 4] and not grid.static[2, 4, 4]
    assert (grid.states[grid.static] == OCCUPIED).all()
    assert (grid.planning_states()[grid.static] == FREE).all()


def test_ideal_update_keeps_occupied_and_never_touches_static_voxels():
    grid = VoxelMap.box((0, 0, 0), (3, 1, 1), voxel_size=1.0)
    grid.static[2, 0, 0] = True
    observed = np.array([SEEN_OCCUPIED, 0, SEEN_FREE], dtype=np.uint8)
    assert grid.integrate(observed).tolist() == [0]
    assert grid.states.reshape(-1).tolist() == [OCCUPIED, UNKNOWN, UNKNOWN]
    changed = grid.integrate(np.array([SEEN_FREE, SEEN_FREE, 0], dtype=np.uint8))
    assert changed.tolist() == [1] and grid.states.reshape(-1).tolist() == [OCCUPIED, FREE, UNKNOWN]


def test_log_odds_needs_repeated_evidence_and_can_revise():
    model = LogOddsModel(hit=0.5, miss=-0.3, occupied=0.9, free=-0.5)
    grid = VoxelMap.box((0, 0, 0), (1, 1, 1), voxel_size=1.0, log_odds=model)
    hit, miss = np.array([SEEN_OCCUPIED], dtype=np.uint8), np.array([SEEN_FREE], dtype=np.uint8)
    grid.integrate(hit)
    assert grid.states[0, 0, 0] == UNKNOWN
    grid.integrate(hit)
    assert grid.states[0, 0, 0] == OCCUPIED
    for _ in range(5):
        grid.integrate(miss)
    assert grid.states[0, 0, 0] == FREE


def test_exploration_scene_map_regions():
    scene = load_scene("kr16_explore_narrow")
    grid = scene_map(scene, [], [])
    region = scene.extensions["exploration"]
    inside = grid.state_at(np.array([[0.5, 0.0, 1.0], [1.0, 0.55, 1.9]]))
    outside = grid.state_at(np.array([[0.5, 0.7, 1.0], [1.9, 0.0, 1.0], [0.5, 0.0, 2.2]]))
    assert inside.tolist() == [FREE, FREE] and outside.tolist() == [UNKNOWN] * 3
    assert grid.origin.tolist() == region["outer_box"]["min"] and grid.voxel_size == 0.05
    assert grid.known_volume() == pytest.approx(1.0 * 2.0 * 2.0, rel=1e-6)


def test_map_round_trips_through_bytes_and_rejects_bad_input():
    grid = VoxelMap.box((0, 0, 0), (1, 0.5, 0.5), voxel_size=0.1)
    grid.fill_box((0, 0, 0), (0.5, 0.5, 0.5), FREE)
    grid.static[0, 0, 0] = True
    again = VoxelMap.from_bytes(grid.to_bytes())
    assert np.array_equal(again.states, grid.states) and np.array_equal(again.static, grid.static)
    with pytest.raises(ValueError, match="voxel_size"):
        VoxelMap.box((0, 0, 0), (1, 1, 1), voxel_size=0)
    with pytest.raises(ValueError, match="upper > lower"):
        VoxelMap.box((0, 0, 0), (1, 0, 1))
    with pytest.raises(ValueError, match="0 .unknown."):
        VoxelMap((0, 0, 0), 0.1, np.full((2, 2, 2), 7))
