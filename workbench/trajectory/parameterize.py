"""From a validated path to a trajectory: the one entry of :mod:`workbench.trajectory`.

Example::

    world = workbench.build_world(workbench.load_scene("kr16_cell_pillar"))
    result = workbench.plan(world.scene, world=world)
    trajectory = parameterize_plan(result, world, TrajectorySettings(max_velocity_scaling_factor=0.5))
    samples = trajectory.sample()           # 100 Hz: time_from_start, positions, velocities, ...

Without jerk limits the corners are blended where the collision checker allows
(:mod:`~workbench.trajectory.blending`; not at a task's intermediate configurations, which
the robot reaches and leaves at rest), each stretch between stops is timed by TOPP-RA
(:mod:`~workbench.trajectory.toppra_timing`) and a lone line between two stops by Ruckig with
unlimited jerk (its closed-form time-optimal profile, :mod:`~workbench.trajectory.ruckig_timing`).
With jerk limits the trajectory stops at every waypoint and Ruckig times each line. Either way
the robot moves on the planner's validated lines, or on blends validated the same way.
"""

from __future__ import annotations

import math
import time
from functools import cache
from itertools import pairwise

import numpy as np

from workbench.collision.checker import CollisionChecker
from workbench.planning.problem import PlanResult, Status
from workbench.planning.space import ConfigurationSpace
from workbench.trajectory.blended_path import BlendedPath
from workbench.trajectory.blending import choose_blends, merge_collinear
from workbench.trajectory.limits import TrajectoryError, resolve_limits
from workbench.trajectory.ruckig_timing import segment_motion
from workbench.trajectory.settings import TrajectorySettings
from workbench.trajectory.toppra_timing import toppra_timing
from workbench.trajectory.trajectory import Trajectory


@cache
def _blas():
    """The BLAS libraries' thread pools, once toppra (and with it scipy's OpenBLAS) is loaded."""
    import toppra  # noqa: F401
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def parameterize(path: np.ndarray, space: ConfigurationSpace, checker: CollisionChecker,
                 settings: TrajectorySettings | None = None, stops: list[int] | None = None) -> Trajectory:
    """A trajectory along ``path`` (K, dof), which must be a path the planner validated with
    ``checker`` at ``space``'s resolution (:func:`parameterize_plan` takes it from a result);
    ``checker`` validates the corner blends. It comes to rest at the waypoints ``stops``
    (indices) besides the ends and wherever a corner is not blended."""
    # One BLAS thread: TOPP-RA's matrices are small, and OpenBLAS's second thread only spins on
    # the other core (measured: the same wall time at twice the CPU time, and on a busy
    # machine twice the wall time too).
    with _blas().limit(limits=1, user_api="blas"):
        return _parameterize(path, space, checker, settings, stops)


def _parameterize(path, space, checker, settings, stops) -> Trajectory:
    started = time.perf_counter()
    settings = settings or TrajectorySettings()
    robot = space.robot
    path = np.asarray(path, dtype=float)
    if path.ndim != 2 or path.shape[1] != robot.dof or len(path) == 0:
        raise TrajectoryError(f"path: expected waypoints of {robot.dof} joints (K, {robot.dof}), got shape "
                              f"{path.shape}")
    if not np.all(np.isfinite(path)):
        raise TrajectoryError("path: not every waypoint value is a finite number")
    limits = resolve_limits(robot, settings)
    moving_mask = np.any(path != path[0], axis=0)
    limits.require(moving_mask)
    moving = np.flatnonzero(moving_mask)
    fixed = np.zeros(len(path), dtype=bool)
    fixed[list(stops or [])] = True
    waypoints, fixed = merge_collinear(path[:, moving], fixed) if len(moving) else (path[:1, moving], fixed[:1])
    full = np.tile(path[0], (len(waypoints), 1))
    full[:, moving] = waypoints
    velocity, acceleration = limits.velocity[moving], limits.acceleration[moving]
    pieces, blends = [], None
    if settings.limits_jerk:
        jerk = limits.jerk[moving]
        pieces = [_line(a, b, velocity, acceleration, jerk) for a, b in pairwise(waypoints)]
        stops, method = np.arange(len(waypoints)), "ruckig"
    else:
        blends = choose_blends(full, space, checker, settings.max_deviation, fixed)
        stops, method = blends.stops, "toppra"
        unlimited = np.full(len(moving), math.inf)
        for first, last in pairwise(stops):
            if last > first + 1:
                run = BlendedPath(waypoints[first:last + 1], blends.radii[first:last + 1])
                try:
                    pieces.append(toppra_timing(run, velocity, acceleration))
                    continue
                except ArithmeticError:    # TOPP-RA failed numerically: stop at this run's corners instead
                    blends.radii[first + 1:last] = 0.0
                    blends.unblended.extend(range(first + 1, last))
            for a, b in pairwise(range(first, last + 1)):   # a lone line: Ruckig's closed form is its exact optimum
                pieces.append(_line(waypoints[a], waypoints[b], velocity, acceleration, unlimited))
        stops = blends.stops
    optimal = sum(getattr(piece, "optimal_duration", piece.duration) for piece in pieces)
    return Trajectory(list(robot.joint_names), settings, limits, method, full, moving, path[0].copy(), pieces,
                      stops, float(optimal), blends, time.perf_counter() - started)


def _line(start, end, velocity, acceleration, jerk):
    try:
        return segment_motion(start, end, velocity, acceleration, jerk)
    except ArithmeticError as error:
        raise TrajectoryError(f"path: {error}") from None


def parameterize_plan(result: PlanResult, world, settings: TrajectorySettings | None = None) -> Trajectory:
    """The trajectory of a plan's returned path in ``world`` (the world it was planned in: its
    space and checker). A plan that found no path has none to time: :class:`TrajectoryError`."""
    if result.status is not Status.SUCCESS or len(result.path) == 0:
        raise TrajectoryError(f"path: the plan ended {result.status.value}, without a path to time "
                              f"(only a successful plan's path is validated){': ' + result.message if result.message else ''}")
    return parameterize(result.path, world.space, world.checker, settings, intermediate_configurations(result))


def intermediate_configurations(result: PlanResult) -> list[int]:
    """The waypoints of a divided task's path where one segment ends and the next begins: the
    task's intermediate configurations, which the robot is to reach, not to pass near."""
    if not result.details.get("divided"):
        return []
    ends = np.cumsum([segment["waypoints"] - 1 for segment in result.details["segments"]])
    return [int(end) for end in ends[:-1]]
