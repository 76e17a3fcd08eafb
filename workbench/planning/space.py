"""Configuration space: joint limits, the weighted L1 metric, resolution and padding.

The weight of a joint is the largest distance from its axis of any point of the parts it moves
(bounded along the kinematic chain, so it is conservative); a prismatic joint weighs 1. With
these weights a step of length ``d`` moves no point of the robot by more than ``d``, so the
edge-checking resolution is a physical length and obstacles padded by half of it make a line
checked at that resolution safe in between its checked points.

Distances are in *metric units* (``robot.metric_unit`` metres each, 1 cm by default).
"""

from __future__ import annotations

import math

import numpy as np

from workbench.model.kinematics import joint_reach
from workbench.model.robot import Robot


def automatic_weights(robot: Robot) -> np.ndarray:
    """Metres moved per unit of each planned joint, at most (see the module docstring):
    :func:`~workbench.model.kinematics.joint_reach`; the robot's groups file may override
    single weights."""
    weights = joint_reach(robot)
    for name, weight in robot.weight_overrides.items():
        weights[robot.joint_index[name]] = weight
    return weights


class ConfigurationSpace:
    """The box of joint limits with the weighted L1 metric at a resolution."""

    def __init__(self, robot: Robot, resolution: float | None = None, weights: np.ndarray | None = None):
        self.robot = robot
        self.lower = robot.lower.copy()
        self.upper = robot.upper.copy()
        self.metric_unit = robot.metric_unit
        self.resolution = float(resolution if resolution is not None else robot.resolution)
        if self.resolution <= 0:
            raise ValueError(f"resolution must be positive, got {self.resolution}")
        self.weights = automatic_weights(robot) if weights is None else np.asarray(weights, dtype=float)
        if self.weights.shape != (robot.dof,) or np.any(self.weights < 0):
            raise ValueError(f"weights must be {robot.dof} non-negative numbers (metres per joint unit)")
        self.unit_weights = self.weights / self.metric_unit

    @property
    def dof(self) -> int:
        return self.robot.dof

    @property
    def padding(self) -> float:
        """Obstacle padding in metres that makes lines checked at the resolution safe."""
        return 0.5 * self.resolution * self.metric_unit

    def distance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray | float:
        """Weighted L1 distance in metric units; broadcasts over leading dimensions."""
        d = np.abs(np.asarray(a) - np.asarray(b)) @ self.unit_weights
        return float(d) if np.ndim(d) == 0 else d

    def steps(self, a: np.ndarray, b: np.ndarray) -> int:
        """Segments needed to cross a -> b at the resolution (at least 1)."""
        return max(1, math.ceil(self.distance(a, b) / self.resolution - 1e-9))

    def interpolate(self, a: np.ndarray, b: np.ndarray, fractions: np.ndarray) -> np.ndarray:
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        return a + np.asarray(fractions, dtype=float)[:, None] * (b - a)

    def line(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The points after ``a`` up to and including ``b``, spaced at most one resolution."""
        n = self.steps(a, b)
        return self.interpolate(a, b, np.arange(1, n + 1) / n)

    def diagonal(self, active: np.ndarray | None = None) -> float:
        """Weighted L1 length of C's diagonal (over the active joints), metric units."""
        span = (self.upper - self.lower) * self.unit_weights
        return float(span.sum() if active is None else span[active].sum())

    def checks_to_cross_diagonal(self, active: np.ndarray | None = None) -> int:
        return math.ceil(self.diagonal(active) / self.resolution)

    def contains(self, q: np.ndarray) -> np.ndarray | bool:
        q = np.asarray(q)
        inside = np.all((q >= self.lower - 1e-12) & (q <= self.upper + 1e-12), axis=-1)
        return bool(inside) if np.ndim(inside) == 0 else inside

    def clip(self, q: np.ndarray) -> np.ndarray:
        return np.clip(q, self.lower, self.upper)
