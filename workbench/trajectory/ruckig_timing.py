"""Jerk-limited, time-optimal motion along one straight segment, by Ruckig (L. Berscheid,
T. Kröger, "Jerk-limited Real-time Trajectory Generation with Arbitrary Target States",
Robotics: Science and Systems, 2021) as the ``ruckig`` library implements it.

Ruckig plans each joint's motion between two states; left to itself it synchronises the joints
in time, not in phase, so they would leave the straight line between the waypoints (the line the
planner validated). So it plans one degree of freedom instead, the fraction ``p`` of the way
along the segment, under the tightest of the joints' limits seen through the segment's
direction (joint ``j`` moves ``Δ_j`` per unit of ``p``: ``p' <= v_j / |Δ_j|``, and so on). The
joints follow ``q = a + p Δ`` exactly, rest to rest, within every limit. With unlimited jerk
(``inf``) Ruckig gives the time-optimal profile under velocity and acceleration limits alone,
in closed form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class SegmentMotion:
    """``a -> b`` in ``duration`` seconds: :meth:`state` gives positions, velocities and
    accelerations of the moving joints at times in [0, duration]."""

    start: np.ndarray
    end: np.ndarray
    duration: float
    _trajectory: object

    def state(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        along = np.array([self._trajectory.at_time(float(t)) for t in np.clip(times, 0.0, self.duration)])
        if len(along) == 0:
            along = np.zeros((0, 3, 1))
        p, dp, ddp = along[:, 0, 0], along[:, 1, 0], along[:, 2, 0]
        step = self.end - self.start
        positions = self.start + p[:, None] * step
        positions[times >= self.duration] = self.end      # the waypoint itself, not a + 1.0 * Δ
        return positions, dp[:, None] * step, ddp[:, None] * step


def segment_motion(start: np.ndarray, end: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
                   jerk: np.ndarray) -> SegmentMotion:
    """The time-optimal rest-to-rest motion from ``start`` to ``end`` (joints that move) within
    the per-joint ``velocity``, ``acceleration`` and ``jerk`` limits (``inf``: jerk unlimited)."""
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    reach = np.abs(np.asarray(end, dtype=float) - np.asarray(start, dtype=float))
    moving = reach > 0
    otg, given, trajectory = Ruckig(1), InputParameter(1), Trajectory(1)
    given.current_position, given.target_position = [0.0], [1.0]
    given.max_velocity = [float(np.min(velocity[moving] / reach[moving]))]
    given.max_acceleration = [float(np.min(acceleration[moving] / reach[moving]))]
    given.max_jerk = [float(np.min(jerk[moving] / reach[moving]))]
    result = otg.calculate(given, trajectory)
    if result not in (Result.Working, Result.Finished):
        raise ArithmeticError(f"Ruckig found no motion along the segment ({result})")
    return SegmentMotion(np.asarray(start, dtype=float), np.asarray(end, dtype=float), float(trajectory.duration),
                         trajectory)
