"""Samplers: shapes, limits, active joints, determinism, grid size guard, filters."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.model.robot import Robot
from workbench.planning.sampling import (
    BridgeSampler,
    DispersionSampler,
    FarFromObstacleSampler,
    GridSampler,
    GridTooLargeError,
    HaltonSampler,
    NearObstacleSampler,
    SampleStream,
    UniformSampler,
    make_sampler,
)
from workbench.planning.space import ConfigurationSpace


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot.load("kr16")


@pytest.fixture(scope="module")
def space(robot) -> ConfigurationSpace:
    return ConfigurationSpace(robot)


@pytest.fixture(scope="module")
def checker(robot, space) -> CollisionChecker:
    return CollisionChecker(robot, [Obstacle.box("pillar", (0.3, 0.3, 2.0), (0.9, 0.0, 1.0)),
                                    Obstacle.box("wall", (2.0, 0.1, 2.0), (0.0, -1.0, 1.0))], padding=space.padding)


def base_configuration(robot) -> np.ndarray:
    return robot.configuration({"A4": 0.3, "A5": -0.7, "A6": 1.1})


def assert_respects_active_joints(Q, space, active, base):
    assert Q.ndim == 2 and Q.shape[1] == space.dof
    assert np.all(space.contains(Q))
    inactive = np.setdiff1d(np.arange(space.dof), active)
    assert np.all(Q[:, inactive] == base[inactive])


@pytest.mark.parametrize("make", [
    lambda s, a, b: UniformSampler(s, a, b, seed=3),
    lambda s, a, b: HaltonSampler(s, a, b),
    lambda s, a, b: HaltonSampler(s, a, b, scramble=True, seed=2),
    lambda s, a, b: GridSampler(s, 4, a, b, shuffle=True),
    lambda s, a, b: DispersionSampler(s, a, b, pool_size=200),
])
def test_base_samplers_vary_only_active_joints(robot, space, make):
    active = robot.indices("positioning")
    base = base_configuration(robot)
    Q = make(space, active, base).sample(50)
    assert Q.shape == (50, robot.dof)
    assert_respects_active_joints(Q, space, active, base)
    assert len(np.unique(Q[:, active], axis=0)) == 50


def test_uniform_is_reproducible_with_seed(space):
    a, b, c = (UniformSampler(space, seed=s).sample(20) for s in (7, 7, 8))
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_halton_is_deterministic_and_skips(space):
    first = HaltonSampler(space).sample(30)
    assert np.array_equal(first, HaltonSampler(space).sample(30))
    # batches continue the sequence
    sampler = HaltonSampler(space)
    assert np.array_equal(np.concatenate([sampler.sample(10), sampler.sample(20)]), first)
    # skip drops leading elements; without skip the sequence starts at the lower corner
    assert np.array_equal(HaltonSampler(space, skip=11).sample(20), first[10:30])
    np.testing.assert_allclose(HaltonSampler(space, skip=0).sample(1)[0], space.lower)
    scrambled = HaltonSampler(space, scramble=True, seed=1).sample(30)
    assert np.array_equal(scrambled, HaltonSampler(space, scramble=True, seed=1).sample(30))
    assert not np.array_equal(scrambled, first)


def test_halton_is_evenly_spread(space):
    """Low discrepancy: every cell of a 4 x 4 grid over two joints gets its share."""
    Q = HaltonSampler(space).sample(1600)
    unit = (Q[:, :2] - space.lower[:2]) / (space.upper[:2] - space.lower[:2])
    counts = np.histogram2d(unit[:, 0], unit[:, 1], bins=4, range=[[0, 1], [0, 1]])[0]
    assert counts.min() >= 90 and counts.max() <= 110


def test_grid_points_and_size_guard(robot, space):
    active = robot.indices("positioning")
    grid = GridSampler(space, 3, active, robot.home())
    assert len(grid) == 27
    Q = grid.sample(27)
    assert len(np.unique(Q, axis=0)) == 27
    assert np.array_equal(grid.sample(27), Q)  # starts over after the last point
    levels = np.unique(Q[:, active[0]])
    span = space.upper[active[0]] - space.lower[active[0]]
    np.testing.assert_allclose(levels, space.lower[active[0]] + span * np.array([1, 3, 5]) / 6, atol=1e-12)
    with pytest.raises(GridTooLargeError, match=r"3\*\*15 = 14,348,907"):
        GridSampler(_fifteen_joint_space(), 3)
    with pytest.warns(UserWarning, match=r"2\*\*15 = 32,768"):
        GridSampler(_fifteen_joint_space(), 2)


def _fifteen_joint_space():
    class Limits:
        dof = 15
        lower = np.zeros(15)
        upper = np.ones(15)

        class robot:
            @staticmethod
            def home():
                return np.zeros(15)

    return Limits()


def test_dispersion_spreads_farther_than_uniform(space):
    def smallest_gap(Q):
        gaps = np.abs(Q[:, None, :] - Q[None, :, :]) @ space.unit_weights
        return gaps[~np.eye(len(Q), dtype=bool)].min()

    spread = DispersionSampler(space, seed=0, pool_size=1000).sample(40)
    random = UniformSampler(space, seed=0).sample(40)
    assert smallest_gap(spread) > 1.5 * smallest_gap(random)


def test_dispersion_keeps_away_from_initial_points(space):
    initial = UniformSampler(space, seed=5).sample(30)
    sampler = DispersionSampler(space, seed=1, pool_size=300, initial=initial)
    Q = sampler.sample(350)  # more than one pool
    assert len(sampler.points) == 380 and len(np.unique(Q, axis=0)) == 350
    nearest_initial = (np.abs(Q[:5, None, :] - initial[None]) @ space.unit_weights).min(axis=1)
    assert np.all(nearest_initial > 0)


def test_bridge_samples_lie_between_obstacles(robot, space, checker):
    source = UniformSampler(space, seed=0)
    Q = BridgeSampler(source, checker, length=60.0, seed=0).sample(20)
    assert 0 < len(Q) <= 20
    assert np.all(checker.is_valid_batch(Q))
    assert_respects_active_joints(Q, space, np.arange(robot.dof), robot.home())


def test_near_obstacle_samples_are_free_and_close_to_collisions(robot, space, checker):
    active = robot.indices("positioning")
    base = base_configuration(robot)
    Q = NearObstacleSampler(UniformSampler(space, active, base, seed=0), checker, distance=20.0, seed=0).sample(30)
    assert len(Q) == 30 and np.all(checker.is_valid_batch(Q))
    assert_respects_active_joints(Q, space, active, base)
    # a free configuration near the boundary: some small move collides
    rng = np.random.default_rng(0)
    near = 0
    for q in Q:
        moves = np.repeat(q[None], 40, axis=0)
        moves[:, active] += rng.normal(0, 60.0 / (3 * space.unit_weights[active]), (40, 3))
        near += not np.all(checker.is_valid_batch(space.clip(moves)))
    assert near >= 0.8 * len(Q)


def test_far_from_obstacle_samples_have_clearance(robot, space, checker):
    sampler = FarFromObstacleSampler(UniformSampler(space, seed=0), checker, clearance=30.0)
    Q = sampler.sample(20)
    assert len(Q) == 20 and np.all(checker.is_valid_batch(Q))
    corners = (Q[:, None, :] + sampler._offsets[None]).reshape(-1, robot.dof)
    inside = space.contains(corners)
    assert np.all(checker.is_valid_batch(corners[inside]))


def test_filters_return_fewer_when_candidates_are_scarce(robot, space):
    empty_world = CollisionChecker(robot, [], padding=space.padding)
    bridges = BridgeSampler(UniformSampler(space, seed=0), empty_world, length=10.0, max_candidates_per_sample=5)
    assert bridges.sample(4).shape[1] == robot.dof  # bounded work; may be empty


def test_make_sampler_and_stream(robot, space):
    active = robot.indices("wrist")
    sampler = make_sampler("halton", space, active, robot.home(), seed=0)
    assert isinstance(sampler, HaltonSampler)
    assert make_sampler(sampler, space, None, None, 0) is sampler
    with pytest.raises(ValueError, match="unknown sampler"):
        make_sampler("sobol", space, None, None, 0)
    stream = SampleStream(sampler, batch=8)
    drawn = np.array([stream.next() for _ in range(20)])
    assert stream.drawn == 20
    assert np.array_equal(drawn, HaltonSampler(space, active, robot.home()).sample(20))
