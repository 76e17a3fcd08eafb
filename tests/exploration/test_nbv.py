"""MPV and MER against brute force on a tiny hand-made map."""

import math

import numpy as np
import pytest

from workbench.exploration.body import covered_per_configuration
from workbench.exploration.nbv import entropy_density, mer_scores, mpv_scores, seen_unknown
from workbench.exploration.sensors import Sensor
from workbench.exploration.voxels import FREE, OCCUPIED, UNKNOWN, VoxelMap


@pytest.fixture
def tiny():
    """A 6 x 4 x 3 grid of 0.5 m voxels: free near the sensor, an occupied wall part at x
    index 3, unknown elsewhere."""
    grid = VoxelMap.box((0, 0, 0), (3.0, 2.0, 1.5), voxel_size=0.5)
    grid.states[:2] = FREE
    grid.states[3, 1:3, :] = OCCUPIED
    return grid


def sensor_at(position):
    pose = np.eye(4)
    pose[:3, 3] = position
    return pose


def brute_force_seen(grid, origins, directions, max_range, step=1e-3):
    seen = set()
    for origin, direction in zip(origins, directions):
        for t in np.arange(0.0, max_range, step):
            index, inside = grid.voxel_of((origin + t * direction)[None, :])
            if not inside[0]:
                continue
            voxel = tuple(index[0])
            seen.add(voxel)
            if grid.states[voxel] == OCCUPIED:
                break
    return {v for v in seen if grid.states[v] == UNKNOWN}


def test_mpv_equals_brute_force(tiny):
    sensor = Sensor("bundle", max_range=2.6, fov=(70.0, 50.0), resolution=(5, 4))
    pose = sensor_at((0.3, 1.1, 0.7))
    flat = seen_unknown(tiny, sensor, pose)
    origins, directions = sensor.rays(pose)
    expected = brute_force_seen(tiny, origins, directions, sensor.max_range)
    assert {tuple(np.unravel_index(f, tiny.shape)) for f in flat} == expected
    assert len(expected) > 3 and any(v[0] == 3 for v in expected)   # sees unknown voxels beside the wall
    assert mpv_scores([flat], tiny.voxel_volume)[0] == pytest.approx(len(expected) * 0.125)


def test_mer_equals_brute_force(tiny):
    rng = np.random.default_rng(0)
    # three "configurations" whose bodies are point sets
    bodies = rng.uniform((0.0, 0.0, 0.0), (3.0, 2.0, 1.5), (3, 40, 3))
    bodies[2] = rng.uniform((0.0, 0.0, 0.0), (0.9, 2.0, 1.5), (40, 3))   # inside free space: a known configuration
    configuration, voxel = covered_per_configuration(tiny, bodies)
    covers = [set(np.ravel_multi_index(tuple(tiny.voxel_of(b)[0].T), tiny.shape).tolist()) for b in bodies]
    assert [set(voxel[configuration == s].tolist()) for s in range(3)] == covers
    lam = 2.0
    rho = entropy_density(tiny, configuration, voxel, 3, lam)
    flat_states = tiny.states.reshape(-1)
    expected = np.zeros(tiny.states.size)
    for cover in covers:
        unknown = [v for v in cover if flat_states[v] == UNKNOWN]
        if unknown:
            volume = len(unknown) * tiny.voxel_volume
            for v in unknown:
                expected[v] += -lam * math.log(1.0 - math.exp(-lam * volume))
    assert np.allclose(rho, expected)
    sensor = Sensor("bundle", max_range=2.6, fov=(70.0, 50.0), resolution=(5, 4))
    seen = seen_unknown(tiny, sensor, sensor_at((0.3, 1.1, 0.7)))
    assert mer_scores([seen], rho, tiny.voxel_volume)[0] == pytest.approx(expected[seen].sum() * 0.125)
    assert mer_scores([seen], rho, tiny.voxel_volume)[0] > 0


def test_point_model_sees_one_voxel_and_density_must_be_positive(tiny):
    sensor = Sensor("point", point_distance=1.6)
    assert seen_unknown(tiny, sensor, sensor_at((0.3, 0.2, 0.2))).tolist() == \
        [np.ravel_multi_index((3, 0, 0), tiny.shape)]
    with pytest.raises(ValueError, match="lam"):
        entropy_density(tiny, np.array([0]), np.array([0]), 1, density=0.0)
