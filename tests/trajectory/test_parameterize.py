"""Trajectories of planned paths, sampled at 1 kHz: every limit of every moving joint holds
(checked against the robot's files, :mod:`tests.trajectory.limit_checks`), the samples are free
of collision under plain python-fcl, start and end at rest on the path's ends, and stay on the
validated lines or near the corners they blend."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

import workbench
from tests.trajectory.limit_checks import assert_collision_free, assert_within_limits
from workbench.planning.problem import PlanResult, Status
from workbench.scenes.world import build_world
from workbench.trajectory.limits import TrajectoryError
from workbench.trajectory.parameterize import parameterize, parameterize_plan
from workbench.trajectory.settings import TrajectorySettings

KHZ = 1e-3


def planned(scene: str, task: str | None = None, seed: int = 0):
    world = build_world(workbench.load_scene(scene))
    result = workbench.plan(world.scene, world=world, task=task, seed=seed)
    assert result.status is Status.SUCCESS and len(result.path) >= 2
    return world, result


@pytest.fixture(scope="module")
def kr16_block():
    return planned("kr16_cell_block")


@pytest.fixture(scope="module")
def justin_bin():
    return planned("justin_workshop", "2_waste_bin")


@pytest.fixture(scope="module")
def justin_shelf():
    return planned("justin_workshop", "4_shelf_box")      # through an intermediate configuration


def samples_at_1khz(trajectory):
    times = np.append(np.arange(0.0, trajectory.duration, KHZ), trajectory.duration)
    return (times, *trajectory.state(times))


def distance_to_polyline(points: np.ndarray, waypoints: np.ndarray) -> np.ndarray:
    """Joint-space distance of each point to the nearest point of the waypoints' lines."""
    best = np.full(len(points), np.inf)
    for a, b in pairwise(waypoints):
        step = b - a
        t = np.clip((points - a) @ step / (step @ step), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - (a + t[:, None] * step), axis=1))
    return best


SETTINGS = {
    "blended": TrajectorySettings(),
    "scaled, stopping": TrajectorySettings(max_velocity_scaling_factor=0.5, max_acceleration_scaling_factor=0.5,
                                           max_deviation=0.0),
    "jerk-limited": TrajectorySettings(jerk_limited=True, max_velocity_scaling_factor=0.8),
}


@pytest.mark.parametrize("case", ["kr16_block", "justin_bin"])
@pytest.mark.parametrize("name", list(SETTINGS))
def test_samples_at_1khz_keep_every_limit_and_are_collision_free(case, name, request):
    world, result = request.getfixturevalue(case)
    settings = SETTINGS[name]
    trajectory = parameterize_plan(result, world, settings)
    times, positions, velocities, accelerations = samples_at_1khz(trajectory)
    assert_within_limits(world.robot, times, positions, velocities, accelerations,
                         velocity_scaling=settings.max_velocity_scaling_factor,
                         acceleration_scaling=settings.max_acceleration_scaling_factor,
                         jerk_limited=settings.jerk_limited)
    np.testing.assert_array_equal(positions[0], result.path[0])
    np.testing.assert_allclose(positions[-1], result.path[-1], atol=1e-12)
    off_path = distance_to_polyline(positions, np.asarray(result.path))
    if settings.max_deviation == 0 or settings.jerk_limited:
        assert np.max(off_path) < 1e-9          # on the validated lines themselves
    else:
        assert np.max(off_path) > 1e-3          # corners are blended, not stopped at
    assert_collision_free(world, positions)


def test_blends_pass_the_corners_without_stopping_and_are_faster(kr16_block):
    world, result = kr16_block
    blended = parameterize_plan(result, world)
    stopping = parameterize_plan(result, world, TrajectorySettings(max_deviation=0.0))
    assert blended.summary()["blends"] == len(blended.waypoints) - 2 == len(stopping.stops) - 2
    assert len(blended.stops) == 2 and blended.duration < 0.8 * stopping.duration


def test_a_tasks_intermediate_configuration_is_reached_at_rest(justin_shelf):
    world, result = justin_shelf
    via = [i for i, q in enumerate(result.path) if np.allclose(q, world.configuration(
        world.scene.tasks[3].via[0]))]
    assert len(via) == 1
    trajectory = parameterize_plan(result, world)
    (stop,) = [i for i, index in enumerate(trajectory.stops) if np.array_equal(trajectory.waypoints[index],
                                                                               result.path[via[0]])]
    positions, velocities, _ = trajectory.state(trajectory.starts[stop:stop + 1])
    np.testing.assert_array_equal(positions[0], result.path[via[0]])
    assert np.all(velocities == 0.0)


def test_scaling_the_limits_slows_the_trajectory_as_the_limits_say(kr16_block):
    """Time-optimal timing under limits scaled by c (velocity) and c² (acceleration) is the
    same motion 1/c times slower."""
    world, result = kr16_block
    full = parameterize_plan(result, world, TrajectorySettings(max_deviation=0.0))
    half = parameterize_plan(result, world, TrajectorySettings(max_deviation=0.0, max_velocity_scaling_factor=0.5,
                                                               max_acceleration_scaling_factor=0.25))
    assert half.duration == pytest.approx(2.0 * full.duration, rel=1e-6)


def test_jerk_limits_make_accelerations_continuous_and_the_trajectory_longer(kr16_block):
    world, result = kr16_block
    plain = parameterize_plan(result, world, TrajectorySettings(max_deviation=0.0))
    smooth = parameterize_plan(result, world, TrajectorySettings(jerk_limited=True))
    assert smooth.method == "ruckig" and smooth.duration > plain.duration
    _, _, _, accelerations = samples_at_1khz(smooth)
    _, _, _, jumps = samples_at_1khz(plain)
    assert np.max(np.abs(np.diff(accelerations, axis=0))) < 0.5 * np.max(np.abs(np.diff(jumps, axis=0)))


def test_a_sampled_trajectory_has_the_sample_rate_and_ends_at_the_goal(kr16_block):
    world, result = kr16_block
    samples = parameterize_plan(result, world, TrajectorySettings(sample_rate=250.0)).sample()
    assert np.allclose(np.diff(samples.time_from_start[:-1]), 1 / 250.0)
    assert samples.time_from_start[-1] - samples.time_from_start[-2] <= 1 / 250.0 + 1e-12
    np.testing.assert_allclose(samples.positions[-1], result.path[-1], atol=1e-12)
    assert np.all(samples.velocities[-1] == 0.0) and samples.info["method"] == "toppra"


def test_a_path_that_does_not_move_is_a_trajectory_of_one_sample(kr16_block):
    world, result = kr16_block
    trajectory = parameterize(np.array([result.path[0], result.path[0]]), world.space, world.checker)
    assert trajectory.duration == 0.0 and len(trajectory.sample()) == 1


def test_where_toppra_fails_the_trajectory_stops_at_the_corners_instead(kr16_block, monkeypatch):
    world, result = kr16_block

    def failing(*args, **kwargs):
        raise ArithmeticError("TOPP-RA found no timing")

    monkeypatch.setattr("workbench.trajectory.parameterize.toppra_timing", failing)
    trajectory = parameterize_plan(result, world)
    corners = list(range(1, len(trajectory.waypoints) - 1))
    assert list(trajectory.stops) == [0, *corners, len(trajectory.waypoints) - 1]
    assert trajectory.summary()["corners_toppra_failed"] == corners and trajectory.summary()["blends"] == 0
    times, positions, velocities, accelerations = samples_at_1khz(trajectory)
    assert_within_limits(world.robot, times, positions, velocities, accelerations)


def test_a_failed_plan_has_no_trajectory(kr16_block):
    world, _ = kr16_block
    failed = PlanResult(Status.TIMEOUT, "rdt-connect", 0, list(world.robot.joint_names), np.empty((0, world.robot.dof)))
    with pytest.raises(TrajectoryError, match=r"^path: the plan ended timeout"):
        parameterize_plan(failed, world)


@pytest.mark.parametrize("settings, field", [
    (TrajectorySettings(acceleration_limits={"A9": 1.0}), "acceleration_limits: unknown joint"),
    (TrajectorySettings(sample_rate=10_000.0, max_velocity_scaling_factor=0.01,
                        max_acceleration_scaling_factor=0.01), "sample_rate:"),
])
def test_requests_that_cannot_be_met_name_their_field(kr16_block, settings, field):
    world, result = kr16_block
    with pytest.raises(TrajectoryError, match=f"^{field}"):
        parameterize_plan(result, world, settings).sample()


def test_a_path_of_the_wrong_shape_or_with_nan_is_refused(kr16_block):
    world, result = kr16_block
    with pytest.raises(TrajectoryError, match="^path: expected waypoints of 6 joints"):
        parameterize(np.zeros((3, 5)), world.space, world.checker)
    bad = np.array(result.path, dtype=float)
    bad[1, 2] = np.nan
    with pytest.raises(TrajectoryError, match="^path: not every waypoint"):
        parameterize(bad, world.space, world.checker)
