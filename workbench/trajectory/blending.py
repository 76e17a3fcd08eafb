"""Which corners of a validated path may be blended, and how widely: every blend is checked
with the planner's collision checker at the planner's resolution before it is used.

A blend (:mod:`workbench.trajectory.blended_path`) leaves the validated lines, so it is
validated as they were: configurations along it no farther apart, in the C-space metric, than
the resolution, each checked by the same checker (whose obstacles are padded by half the
resolution, which makes what lies between two checked configurations safe as well). A blend
found in collision is halved, up to :data:`SHRINKS` times, and then dropped: the trajectory
stops at that corner instead, on the validated lines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from workbench.collision.checker import CollisionChecker
from workbench.planning.space import ConfigurationSpace
from workbench.trajectory.blended_path import blend_coefficients, polynomial

SHRINKS = 3                  # halvings of a blend in collision before its corner is a stop
REVERSAL_COSINE = -0.999     # corners sharper than this turn back on themselves: stop there


@dataclass
class Blends:
    """Radii (joint space) per waypoint, 0 where the trajectory stops, and what it took."""

    radii: np.ndarray
    shrunk: int = 0                  # blends halved because they collided
    dropped: list[int] = field(default_factory=list)  # corners that would not blend free of collision
    unblended: list[int] = field(default_factory=list)  # corners TOPP-RA could not time blended (a stop instead)
    checked_configurations: int = 0

    @property
    def stops(self) -> np.ndarray:
        """Indices of the waypoints where the trajectory comes to rest (the ends included)."""
        return np.flatnonzero(self.radii <= 0)


def merge_collinear(waypoints: np.ndarray, fixed: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The waypoints without repeats and without those in the middle of a straight run (the
    line from the previous to the next waypoint is the same set of configurations), and which
    of them are ``fixed`` (kept whatever the run, and never blended: a task's intermediate
    configurations)."""
    waypoints = np.asarray(waypoints, dtype=float)
    fixed = np.zeros(len(waypoints), dtype=bool) if fixed is None else np.asarray(fixed, dtype=bool)
    kept, pinned = [waypoints[0]], [True]
    for point, pin in zip(waypoints[1:], fixed[1:], strict=True):
        if np.array_equal(point, kept[-1]):
            pinned[-1] = pinned[-1] or pin
            continue
        if len(kept) >= 2 and not pinned[-1]:
            before, after = kept[-1] - kept[-2], point - kept[-1]
            cosine = before @ after / (np.linalg.norm(before) * np.linalg.norm(after))
            if cosine > 1.0 - 1e-12:
                kept[-1], pinned[-1] = point, pin
                continue
        kept.append(point)
        pinned.append(pin)
    pinned[-1] = True
    return np.array(kept), np.array(pinned)


def blend_points(corner: np.ndarray, u_in: np.ndarray, u_out: np.ndarray, radius: float,
                 space: ConfigurationSpace) -> np.ndarray:
    """Configurations along the blend of ``radius`` at ``corner``, from ``corner - radius u_in``
    to ``corner + radius u_out``, at most one resolution apart in the C-space metric. The blend's
    velocity in its Bézier parameter is itself a Bézier curve with control points ``2r u_in``
    (twice) and ``2r u_out`` (twice), so its metric speed is at most the larger of their norms
    (the metric is a norm, and a norm is largest at a vertex of the control polygon)."""
    speed = 2.0 * radius * max(space.distance(u_in, 0.0 * u_in), space.distance(u_out, 0.0 * u_out))
    steps = max(1, math.ceil(speed / space.resolution))
    coefficients = blend_coefficients(corner, u_in, u_out, radius)
    return polynomial(coefficients, 2.0 * radius * np.arange(steps + 1) / steps, 0)


def choose_blends(waypoints: np.ndarray, space: ConfigurationSpace, checker: CollisionChecker,
                  max_deviation_m: float, fixed: np.ndarray | None = None) -> Blends:
    """Blend radii for ``waypoints`` (no repeats, no collinear middles: :func:`merge_collinear`)
    that keep each blend within ``max_deviation_m`` metres of its corner (every point of the
    robot: the metric bounds how far any point moves) and free of collision; ``fixed``
    waypoints are not blended."""
    count = len(waypoints)
    radii = np.zeros(count)
    blends = Blends(radii)
    if count < 3 or max_deviation_m <= 0:
        return blends
    steps = np.diff(waypoints, axis=0)
    lengths = np.linalg.norm(steps, axis=1)
    directions = steps / lengths[:, None]
    deviation = max_deviation_m / space.metric_unit           # metric units
    for i in range(1, count - 1):
        u_in, u_out = directions[i - 1], directions[i]
        if (fixed is not None and fixed[i]) or u_in @ u_out < REVERSAL_COSINE:
            continue
        # the blend's middle is 3 r |u_out - u_in| / 16 from the corner, in joint space and in the metric alike
        turn = space.distance(u_out, u_in)
        radius = min(0.5 * lengths[i - 1], 0.5 * lengths[i], 16.0 * deviation / (3.0 * turn) if turn > 0 else math.inf)
        for attempt in range(SHRINKS + 1):
            points = blend_points(waypoints[i], u_in, u_out, radius, space)
            blends.checked_configurations += len(points)
            if checker.first_invalid(points) < 0:
                radii[i] = radius
                break
            if attempt < SHRINKS:
                blends.shrunk += 1
                radius *= 0.5
        else:
            blends.dropped.append(i)
    return blends
