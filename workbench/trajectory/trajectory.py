"""A time-parameterised trajectory: rest-to-rest pieces one after the other, each timed by
TOPP-RA (a run of lines and blends) or by Ruckig (one line, jerk-limited), evaluated at any
time and sampled at a rate."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from workbench.trajectory.blending import Blends
from workbench.trajectory.limits import JointLimits, TrajectoryError
from workbench.trajectory.samples import SampledTrajectory
from workbench.trajectory.settings import TrajectorySettings

MAX_SAMPLE_VALUES = 1_000_000
"""Samples times joints of one sampled trajectory at most (the budget of its arrays and its
files, derived before they are made)."""


@dataclass
class Trajectory:
    """Positions, velocities and accelerations of every planned joint over ``[0, duration]``.

    ``pieces`` move the joints ``moving`` (indices) and each has ``duration`` and ``state(t)``;
    the other joints rest at ``rest``. ``waypoints`` is the geometric path that was timed (the
    validated one, repeats and straight-run middles dropped), ``stops`` the indices of its
    waypoints where the trajectory comes to rest."""

    joint_names: list[str]
    settings: TrajectorySettings
    limits: JointLimits
    method: str
    waypoints: np.ndarray
    moving: np.ndarray
    rest: np.ndarray
    pieces: list
    stops: np.ndarray
    optimal_duration: float          # TOPP-RA's own durations before any slow-down (toppra); else duration
    blends: Blends | None = None
    compute_time_s: float = 0.0
    starts: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        durations = np.array([piece.duration for piece in self.pieces], dtype=float)
        self.starts = np.concatenate([[0.0], np.cumsum(durations)])

    @property
    def duration(self) -> float:
        return float(self.starts[-1])

    def state(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and accelerations (T, dof) at ``times`` (T,), clipped to
        [0, duration]; at the end the robot is at rest (velocity and acceleration 0)."""
        times = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), 0.0, self.duration)
        count, dof = len(times), len(self.rest)
        positions = np.tile(self.rest, (count, 1))
        velocities, accelerations = np.zeros((count, dof)), np.zeros((count, dof))
        if not self.pieces:
            return positions, velocities, accelerations
        which = np.clip(np.searchsorted(self.starts, times, side="right") - 1, 0, len(self.pieces) - 1)
        for index in np.unique(which):
            rows = np.flatnonzero(which == index)
            q, dq, ddq = self.pieces[index].state(times[rows] - self.starts[index])
            positions[np.ix_(rows, self.moving)] = q
            velocities[np.ix_(rows, self.moving)] = dq
            accelerations[np.ix_(rows, self.moving)] = ddq
        at_end = times >= self.duration          # at rest, exactly (not a velocity of 1e-16 rad/s)
        velocities[at_end] = accelerations[at_end] = 0.0
        return positions, velocities + 0.0, accelerations + 0.0      # + 0.0: no -0.0 in the files

    def sample_times(self, rate: float | None = None) -> np.ndarray:
        """Every ``1 / rate`` seconds from 0, and the end (``rate``: the settings' sample rate)."""
        rate = float(rate or self.settings.sample_rate)
        count = math.floor(self.duration * rate + 1e-9) + 1
        if count * len(self.joint_names) > MAX_SAMPLE_VALUES:
            raise TrajectoryError(f"sample_rate: {rate:g} Hz over the trajectory's {self.duration:.3f} s gives "
                                  f"{count:,} samples of {len(self.joint_names)} joints; at most "
                                  f"{MAX_SAMPLE_VALUES:,} values (samples x joints): lower the sample rate")
        times = np.arange(count) / rate
        if self.duration - times[-1] > 1e-6:
            times = np.append(times, self.duration)
        else:            # within a microsecond of the end: the end itself (rounded times stay apart)
            times[-1] = self.duration
        return times

    def sample(self, rate: float | None = None) -> SampledTrajectory:
        times = self.sample_times(rate)
        positions, velocities, accelerations = self.state(times)
        return SampledTrajectory(list(self.joint_names), times, positions, velocities, accelerations,
                                 self.summary(rate))

    def summary(self, rate: float | None = None) -> dict:
        """What made the trajectory, JSON-able (stored with it and with a plan job's result)."""
        settings = self.settings
        data = {
            "method": self.method,
            "duration_s": self.duration,
            "time_optimal_duration_s": self.optimal_duration,
            "sample_rate": float(rate or settings.sample_rate),
            "max_velocity_scaling_factor": settings.max_velocity_scaling_factor,
            "max_acceleration_scaling_factor": settings.max_acceleration_scaling_factor,
            "limits": self.limits.to_dict(),
            "waypoints": len(self.waypoints),
            "stops": len(self.stops),
            "compute_time_s": self.compute_time_s,
        }
        if self.blends is not None:
            data.update(max_deviation_m=settings.max_deviation, blends=int(np.count_nonzero(self.blends.radii)),
                        blends_shrunk=self.blends.shrunk, corners_without_blend=list(map(int, self.blends.dropped)),
                        corners_toppra_failed=list(map(int, self.blends.unblended)),
                        blend_checks=self.blends.checked_configurations)
        return data
