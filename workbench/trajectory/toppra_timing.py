"""Time-optimal timing of a blended path under joint velocity and acceleration limits, by
TOPP-RA (H. Pham, Q.-C. Pham, "A New Approach to Time-Optimal Path Parameterization Based on
Reachability Analysis", IEEE Transactions on Robotics 34(3), 2018) as the ``toppra`` library
implements it, and a check of its answer between its grid points.

TOPP-RA keeps the limits at the grid points it is given; between them its output (constant
path acceleration per grid interval, toppra's ``ParametrizeConstAccel``) can exceed them by a
little where the path bends. So the timing's largest velocity and acceleration are bounded on
every interval (:func:`limit_ratios`), and where a bound exceeds a limit the whole piece is
slowed uniformly until none does: time stretched by ``k`` divides velocities by ``k`` and
accelerations by ``k²``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from workbench.trajectory.blended_path import BlendedPath, ToppraPath, polynomial

LINE_INTERVALS = 60      # grid intervals over the piece's lines, spread by length
BLEND_INTERVALS = 24     # grid intervals on every blend (where the limits bind most)
SAFETY = 1e-9            # relative margin of a slow-down, against rounding


@dataclass
class ToppraTiming:
    """A path's timing: ``trajectory`` evaluates joint positions, velocities and accelerations at
    times in [0, duration] (toppra's ``ParametrizeConstAccel``); ``optimal_duration`` is what
    TOPP-RA found before any slow-down, ``slowdown`` the factor ``k >= 1`` applied."""

    path: BlendedPath
    trajectory: object
    duration: float
    optimal_duration: float
    slowdown: float
    gridpoints: int

    def state(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and accelerations (T, n) at ``times`` in [0, duration]."""
        times = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        if len(times) == 0:
            empty = np.zeros((0, self.path.dof))
            return empty, empty, empty
        return self.trajectory(times, 0), self.trajectory(times, 1), self.trajectory(times, 2)


def gridpoints(path: BlendedPath, line_intervals: int = LINE_INTERVALS,
               blend_intervals: int = BLEND_INTERVALS) -> np.ndarray:
    """Grid points with every piece boundary among them (the path's second derivative jumps
    there), ``blend_intervals`` per blend and about ``line_intervals`` over the lines."""
    line_length = float(np.sum(path.sizes[~path.is_blend])) or path.length
    grid = []
    for start, size, is_blend in zip(path.starts, path.sizes, path.is_blend, strict=True):
        count = blend_intervals if is_blend else max(1, math.ceil(line_intervals * size / line_length))
        grid.append(start + size * np.arange(count) / count)
    grid.append([path.length])
    return np.concatenate(grid)


def toppra_timing(path: BlendedPath, velocity: np.ndarray, acceleration: np.ndarray,
                  grid: np.ndarray | None = None, check: bool = True) -> ToppraTiming:
    """Rest-to-rest time-optimal timing of ``path`` within ``velocity`` and ``acceleration``
    (n,) limits (symmetric), checked and slowed as the module docstring says (``check=False``:
    TOPP-RA's answer as it is, for comparisons)."""
    import toppra
    import toppra.algorithm
    import toppra.constraint
    import toppra.parametrizer

    grid = gridpoints(path) if grid is None else grid
    geometric = ToppraPath(path)
    constraints = [toppra.constraint.JointVelocityConstraint(np.stack([-velocity, velocity], axis=1)),
                   toppra.constraint.JointAccelerationConstraint(np.stack([-acceleration, acceleration], axis=1))]
    instance = toppra.algorithm.TOPPRA(constraints, geometric, gridpoints=grid, solver_wrapper="seidel",
                                       parametrizer="ParametrizeConstAccel")
    _, sd, _ = instance.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        raise ArithmeticError(f"TOPP-RA found no timing ({instance.problem_data.return_code})")
    sd = np.maximum(sd, 0.0)
    sd[0] = sd[-1] = 0.0
    slowdown = 1.0
    if check:
        ratio_v, ratio_a = limit_ratios(path, grid, sd, velocity, acceleration)
        slowdown = max(1.0, ratio_v, math.sqrt(ratio_a))
        if slowdown > 1.0:
            slowdown *= 1.0 + SAFETY
    trajectory = toppra.parametrizer.ParametrizeConstAccel(geometric, grid, sd / slowdown)
    duration = float(trajectory.duration)
    return ToppraTiming(path, trajectory, duration, duration / slowdown, slowdown, len(grid))


def bernstein_from_samples(degree: int) -> np.ndarray:
    """The matrix taking a polynomial's values at ``θ = k / degree`` (k = 0..degree) to its
    Bernstein coefficients on [0, 1]; their largest magnitude bounds the polynomial's (the curve
    lies in the convex hull of its coefficients), from above and closely on short intervals."""
    theta = np.arange(degree + 1) / degree
    to_power = np.linalg.inv(np.vander(theta, degree + 1, increasing=True))
    to_bernstein = np.array([[math.comb(i, m) / math.comb(degree, m) if m <= i else 0.0
                              for m in range(degree + 1)] for i in range(degree + 1)])
    return to_bernstein @ to_power


SQUARED_VELOCITY = bernstein_from_samples(7)   # q'(s)² ṡ²: (cubic)² times linear in s on a blend
ACCELERATION = bernstein_from_samples(3)       # q'(s) u + q''(s) ṡ²: cubic, quadratic times linear


def limit_ratios(path: BlendedPath, grid: np.ndarray, sd: np.ndarray, velocity: np.ndarray,
                 acceleration: np.ndarray) -> tuple[float, float]:
    """Bounds of the largest |joint velocity| / limit and |joint acceleration| / limit of the
    timing ``sd`` (path velocities at ``grid``) over every grid interval, not only at its ends.

    On an interval toppra's output has a constant path acceleration ``u = (x1 - x0) / 2Δ``, and
    ``x = ṡ²`` is linear in s (``ParametrizeConstAccel``). On a line ``q'`` is constant and
    ``q'' = 0``: the squared velocity is linear, the acceleration constant, both largest at an
    end. On a blend (a quartic) each joint's squared velocity is a polynomial of degree 7 in the
    position within the interval and its acceleration one of degree 3: sampled at degree + 1
    points each (on the interval's own piece, its ends included), their Bernstein coefficients
    bound them."""
    x = sd ** 2
    delta = np.diff(grid)
    u = (x[1:] - x[:-1]) / (2.0 * delta)
    pieces = path.piece_at(0.5 * (grid[:-1] + grid[1:]))
    coefficients = path.coefficients[pieces]                   # (intervals, 5, n)
    offsets = grid[:-1] - path.starts[pieces]
    ratio_v2 = ratio_a = 0.0
    lines = np.flatnonzero(~path.is_blend[pieces])
    if len(lines):
        slope = coefficients[lines, 1]                          # q', constant along a line
        ratio_v2 = np.max(slope ** 2 * np.maximum(x[lines], x[lines + 1])[:, None] / velocity ** 2)
        ratio_a = np.max(np.abs(slope * u[lines, None]) / acceleration)
    blends = np.flatnonzero(path.is_blend[pieces])
    if len(blends):
        coefficients, offsets = coefficients[blends][:, None], offsets[blends][:, None]
        delta, u, x0, x1 = delta[blends][:, None], u[blends][:, None, None], x[blends][:, None], x[blends + 1][:, None]

        def along(degree: int):
            theta = np.arange(degree + 1) / degree
            xs = (x0 + theta * (x1 - x0))[..., None]
            return polynomial(coefficients, offsets + theta * delta, 1), xs

        first, xs = along(7)
        squared_velocity = np.matmul(SQUARED_VELOCITY, first ** 2 * xs)
        first, xs = along(3)
        second = polynomial(coefficients, offsets + np.arange(4) / 3 * delta, 2)
        joint_acceleration = np.matmul(ACCELERATION, first * u + second * xs)
        ratio_v2 = max(ratio_v2, np.max(squared_velocity / velocity ** 2))
        ratio_a = max(ratio_a, np.max(np.abs(joint_acceleration) / acceleration))
    return math.sqrt(max(0.0, float(ratio_v2))), float(ratio_a)
