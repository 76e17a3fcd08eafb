"""Numerical inverse kinematics: place a point of a link at a position, optionally with link
axes aligned to world directions, by moving a subset of the joints.

Damped least squares on the forward kinematics (scipy's trust-region-reflective solver,
which keeps the joints inside their limits), restarted from the given configuration and
from seeded random ones; optionally every start is tried and the solution nearest to the
given configuration is kept (a redundant chain has many). The Jacobian is a forward difference computed with one batched FK
call (all perturbed configurations at once), which costs about as much as two single FK
calls. The result says why a target failed: no start reached it (``unreachable``), or every
configuration that reached it was rejected (``rejected``: wrong facing or, with a validity
test, in collision).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from workbench.model.robot import Robot

_STEP = 1e-7   # forward-difference step, radians or metres


@dataclass
class Target:
    """Place ``point`` (in ``link``'s frame) at ``position``; optionally align link axes
    (``axes``: list of (axis in the link frame, world direction, weight); NaN components of a
    direction are free) and require a link axis to face a direction (``facing``: axis,
    direction, minimum cosine)."""

    link: str
    position: tuple[float, float, float]
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axes: list = field(default_factory=list)
    facing: tuple | None = None

    def faces(self, pose: np.ndarray) -> bool:
        """Whether the link pose ``pose`` (4x4) meets the ``facing`` requirement."""
        if self.facing is None:
            return True
        axis, direction, min_cos = self.facing
        return float(pose[:3, :3] @ np.asarray(axis, dtype=float) @ np.asarray(direction, dtype=float)) >= min_cos


@dataclass
class IKResult:
    """The outcome of :func:`solve_ik`. ``configuration`` is the solution when ``ok``; when
    not, the closest configuration found (smallest residual), for diagnostics only."""

    ok: bool
    configuration: np.ndarray
    residual: float            # norm of the position/axis error of ``configuration``
    reason: str                # "solved", "unreachable" or "rejected"
    starts: int                # starts tried

    def __bool__(self) -> bool:
        return self.ok


def solve_ik(robot: Robot, target: Target, base: np.ndarray, joints: Sequence[str] | str | None = None,
             base_pose: np.ndarray | None = None, is_valid: Callable[[np.ndarray], bool] | None = None,
             seed: int = 0, attempts: int = 40, tolerance: float = 2e-3,
             regularization: float = 0.05, nearest: bool = False,
             weights: np.ndarray | None = None) -> IKResult:
    """A configuration meeting ``target`` by moving ``joints`` (a group name, joint names,
    or all planned joints) from ``base``; the other joints keep their values.

    Each start runs twice: a first pass pulls towards the start (``regularization`` per
    joint unit) so the solution stays in the start's posture family, and a second pass
    polishes without the pull. ``is_valid`` (e.g. a collision checker's) rejects solutions;
    the first accepted one is returned. Deterministic for a given ``seed``.

    ``nearest``: every start is tried and the accepted solution nearest to ``base`` is
    returned, by the weighted L1 distance over the moved joints (``weights``, one per joint
    of the robot, e.g. a configuration space's metric weights; default 1). The first pass of
    each start then pulls toward ``base`` instead of toward the start, weighted the same way
    and relaxed in steps (``regularization`` times 2, 0.6, 0.2, 0.06, 0.02), so the solver
    slides along the target's solutions (the self-motion of a redundant chain) toward the
    posture of ``base`` — for a grasp, the one that moves the heavy joints (a torso) least.
    """
    if target.link not in robot.link_index:
        raise ValueError(f"IK target link {target.link!r} is not a link of robot {robot.name}")
    if attempts < 1:
        raise ValueError(f"attempts must be at least 1, got {attempts}")
    base = np.asarray(base, dtype=float)
    indices = robot.indices(list(joints) if isinstance(joints, (list, tuple)) else joints)
    lower = np.nan_to_num(robot.lower[indices], neginf=-np.pi)
    upper = np.nan_to_num(robot.upper[indices], posinf=np.pi)
    residuals = _Residuals(robot, target, base, indices, base_pose)
    rng = np.random.default_rng(seed)
    anchor = np.clip(base[indices], lower, upper)
    starts = [anchor] + [rng.uniform(lower, upper) for _ in range(attempts - 1)]
    joint_weights = np.ones(len(indices)) if weights is None else np.asarray(weights, dtype=float)[indices]
    if np.any(joint_weights < 0) or not np.any(joint_weights > 0):
        raise ValueError("IK weights must be non-negative and not all zero over the moved joints")
    pull = np.sqrt(joint_weights / joint_weights.max())
    best_q, best_error, reached = base.copy(), np.inf, False
    chosen: tuple[float, np.ndarray, float] | None = None   # (distance to base, configuration, residual)
    for x0 in starts:
        if nearest:
            x = x0
            for step in _RELAXATION:
                x = least_squares(residuals.pulled, x, jac=residuals.pulled_jacobian, bounds=(lower, upper),
                                  args=(anchor, regularization * step * pull)).x
        else:
            x = least_squares(residuals.pulled, x0, jac=residuals.pulled_jacobian, bounds=(lower, upper),
                              args=(x0, regularization)).x
        solution = least_squares(residuals.plain, x, jac=residuals.jacobian, bounds=(lower, upper),
                                 xtol=1e-10, ftol=1e-10)
        error = float(np.linalg.norm(solution.fun))
        q = residuals.configuration(solution.x)
        if error < best_error:
            best_q, best_error = q, error
        if error > tolerance:
            continue
        reached = True
        if target.faces(residuals.pose(q)) and (is_valid is None or is_valid(q)):
            if not nearest:
                return IKResult(True, q, error, "solved", len(starts))
            distance = float(np.abs(solution.x - anchor) @ joint_weights)
            if chosen is None or distance < chosen[0]:
                chosen = (distance, q, error)
    if chosen is not None:
        return IKResult(True, chosen[1], chosen[2], "solved", len(starts))
    return IKResult(False, best_q, best_error, "rejected" if reached else "unreachable", len(starts))


_RELAXATION = (2.0, 0.6, 0.2, 0.06, 0.02)   # the pull toward the base of a ``nearest`` search, times regularization


class _Residuals:
    """Residuals of a target and their forward-difference Jacobian (one batched FK call)."""

    def __init__(self, robot: Robot, target: Target, base: np.ndarray, indices: np.ndarray, base_pose):
        self.robot, self.base, self.indices = robot, base, indices
        self.base_pose = base_pose
        self.link = robot.link_index[target.link]
        self.point = np.append(np.asarray(target.point, dtype=float), 1.0)
        self.goal = np.asarray(target.position, dtype=float)
        self.axes = [(np.asarray(axis, dtype=float), np.asarray(direction, dtype=float), float(weight))
                     for axis, direction, weight in target.axes]

    def configuration(self, x: np.ndarray) -> np.ndarray:
        q = self.base.copy()
        q[self.indices] = x
        return q

    def pose(self, q: np.ndarray) -> np.ndarray:
        return self.robot.fk(q[None, :], self.base_pose)[0, self.link]

    def _of_poses(self, poses: np.ndarray) -> np.ndarray:
        """Residual rows of a batch of link poses (n, 4, 4) -> (n, m)."""
        rows = [poses @ self.point - np.append(self.goal, 1.0)]
        rows[0] = rows[0][:, :3]
        for axis, direction, weight in self.axes:
            bound = ~np.isnan(direction)
            rows.append(weight * ((poses[:, :3, :3] @ axis) - np.nan_to_num(direction))[:, bound])
        return np.concatenate(rows, axis=1)

    def plain(self, x: np.ndarray) -> np.ndarray:
        return self._of_poses(self.pose(self.configuration(x))[None])[0]

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        Q = np.repeat(self.configuration(x)[None, :], len(x) + 1, axis=0)
        Q[np.arange(1, len(x) + 1), self.indices] += _STEP
        values = self._of_poses(self.robot.fk(Q, self.base_pose)[:, self.link])
        return ((values[1:] - values[0]) / _STEP).T

    def pulled(self, x: np.ndarray, x0: np.ndarray, weight) -> np.ndarray:
        """The residuals and ``weight`` (a number or one per joint) times the offset from ``x0``."""
        return np.concatenate([self.plain(x), weight * (x - x0)])

    def pulled_jacobian(self, x: np.ndarray, x0: np.ndarray, weight) -> np.ndarray:
        return np.vstack([self.jacobian(x), np.diag(np.broadcast_to(weight, x.shape).astype(float))])
