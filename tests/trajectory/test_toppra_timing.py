"""TOPP-RA's timing of a blended path: within 5 % of TOPP-RA's own time-optimal duration on a
fine grid, and the bound on every interval's largest velocity and acceleration is a bound (it
never lies below the values found by sampling densely), so the slow-down it decides is enough."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.trajectory.blended_path import BlendedPath
from workbench.trajectory.toppra_timing import gridpoints, limit_ratios, toppra_timing

WAYPOINTS = np.array([[0.0, 0.0, 0.0], [1.0, 0.2, 0.0], [1.4, 1.0, -0.3], [0.5, 1.5, 0.4], [0.6, 1.7, 1.4]])
RADII = np.array([0.0, 0.3, 0.25, 0.2, 0.0])
VELOCITY, ACCELERATION = np.array([1.0, 0.8, 1.5]), np.array([2.0, 3.0, 1.0])


@pytest.fixture(scope="module")
def timing():
    return toppra_timing(BlendedPath(WAYPOINTS, RADII), VELOCITY, ACCELERATION)


def test_within_five_percent_of_toppras_optimum_on_a_fine_grid(timing):
    fine = toppra_timing(timing.path, VELOCITY, ACCELERATION, gridpoints(timing.path, 3000, 300), check=False)
    assert fine.duration <= timing.duration <= 1.05 * fine.duration
    assert timing.slowdown >= 1.0 and timing.duration == pytest.approx(timing.slowdown * timing.optimal_duration,
                                                                       rel=1e-6)


def test_the_limits_hold_between_the_grid_points(timing):
    times = np.linspace(0.0, timing.duration, 20_001)
    _, velocities, accelerations = timing.state(times)
    assert np.max(np.abs(velocities) / VELOCITY) <= 1 + 1e-9
    assert np.max(np.abs(accelerations) / ACCELERATION) <= 1 + 1e-9


CORNER = np.array([[-0.6, -0.8, 0.0], [0.0, 0.0, 0.0], [0.0, 0.6, 0.8]])   # two unit segments


@pytest.mark.parametrize("path, blend_intervals", [
    (BlendedPath(WAYPOINTS, RADII), 16), (BlendedPath(WAYPOINTS, RADII), 2),
    # a blend and nothing else, on one or two intervals: a joint's largest velocity and
    # acceleration lie inside an interval, away from its ends and from the points sampled
    (BlendedPath(CORNER, [0.0, 1.0, 0.0]), 1),
    (BlendedPath(CORNER, [0.0, 1.0, 0.0]), 2),
])
def test_the_interval_bounds_bound_what_dense_sampling_finds(path, blend_intervals):
    grid = gridpoints(path, 60, blend_intervals)
    rng = np.random.default_rng(7)
    for _ in range(20):
        sd = rng.uniform(0.0, 2.0, len(grid))
        bound_v, bound_a = limit_ratios(path, grid, sd, VELOCITY, ACCELERATION)
        x, delta = sd ** 2, np.diff(grid)
        u = (x[1:] - x[:-1]) / (2 * delta)
        theta = np.linspace(0.0, 1.0, 101)
        s = grid[:-1, None] + theta * delta[:, None]
        xs = (x[:-1, None] + theta * (x[1:] - x[:-1])[:, None])[..., None]
        pieces = path.piece_at(0.5 * (grid[:-1] + grid[1:]))[:, None]
        first, second = path.evaluate(s, 1, pieces), path.evaluate(s, 2, pieces)
        sampled_v = np.max(np.abs(first) * np.sqrt(xs) / VELOCITY)
        sampled_a = np.max(np.abs(first * u[:, None, None] + second * xs) / ACCELERATION)
        assert sampled_v <= bound_v * (1 + 1e-9) and sampled_a <= bound_a * (1 + 1e-9)   # SAFETY: rounding
        if blend_intervals == 16:
            assert bound_v <= 1.01 * sampled_v and bound_a <= 1.05 * sampled_a      # and a close one


def test_the_grid_has_every_piece_boundary(timing):
    grid = gridpoints(timing.path)
    assert set(timing.path.starts) <= set(grid) and grid[-1] == timing.path.length
    assert np.all(np.diff(grid) > 0)
