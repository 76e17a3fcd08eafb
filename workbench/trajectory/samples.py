"""A trajectory as samples: what is exported, stored with a job and played back.

Numpy only (no toppra), so the server can read, convert and serve a stored trajectory in the
process that never plans. ``time_from_start`` in seconds, ``positions``, ``velocities`` and
``accelerations`` (N, joints) in the units of the joints (rad, rad/s, rad/s²; m, ... for
prismatic joints); ``info`` holds what made it (method, limits, scaling, duration, blends).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

FORMAT_NAME = "workbench.trajectory"
FORMAT_VERSION = 1


@dataclass
class SampledTrajectory:
    joint_names: list[str]
    time_from_start: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.time_from_start = np.asarray(self.time_from_start, dtype=float).reshape(-1)
        count, joints = len(self.time_from_start), len(self.joint_names)
        for name in ("positions", "velocities", "accelerations"):
            values = np.asarray(getattr(self, name), dtype=float).reshape(-1, joints) if joints else \
                np.zeros((count, 0))
            if values.shape != (count, joints):
                raise ValueError(f"{name}: {values.shape[0]} samples of {values.shape[1]} joints, expected "
                                 f"{count} of {joints}")
            if not np.all(np.isfinite(values)):
                raise ValueError(f"{name}: not every value is a finite number")
            setattr(self, name, values)
        if count == 0 or not np.all(np.isfinite(self.time_from_start)) or np.any(np.diff(self.time_from_start) <= 0):
            raise ValueError("time_from_start: give one or more finite times, increasing")

    @property
    def duration(self) -> float:
        return float(self.time_from_start[-1])

    def __len__(self) -> int:
        return len(self.time_from_start)

    def to_dict(self) -> dict:
        """The JSON form (docs/trajectories.md)."""
        return {"format": FORMAT_NAME, "version": FORMAT_VERSION, "joint_names": list(self.joint_names),
                "time_from_start": self.time_from_start.tolist(), "positions": self.positions.tolist(),
                "velocities": self.velocities.tolist(), "accelerations": self.accelerations.tolist(),
                **({"info": self.info} if self.info else {})}

    @classmethod
    def from_dict(cls, data: dict) -> SampledTrajectory:
        if not isinstance(data, dict):
            raise TypeError("a trajectory is a JSON object with joint_names, time_from_start, positions, ...")
        if data.get("format", FORMAT_NAME) != FORMAT_NAME or data.get("version", FORMAT_VERSION) != FORMAT_VERSION:
            raise ValueError(f"format: expected {FORMAT_NAME!r} version {FORMAT_VERSION}, got "
                             f"{data.get('format')!r} version {data.get('version')!r}")
        missing = [key for key in ("joint_names", "time_from_start", "positions", "velocities", "accelerations")
                   if key not in data]
        if missing:
            raise ValueError(f"missing field(s) {missing}")
        return cls(list(data["joint_names"]), data["time_from_start"], data["positions"], data["velocities"],
                   data["accelerations"], dict(data.get("info") or {}))
