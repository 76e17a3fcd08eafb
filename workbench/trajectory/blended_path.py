"""A waypoint path with its corners rounded off: straight pieces joined by quartic blends.

Each corner ``w`` between the unit directions ``u_in`` and ``u_out`` (joint space) is replaced,
over a radius ``r`` on either side, by the quartic Bézier curve with control points
``w - r u_in``, ``w - r/2 u_in``, ``w``, ``w + r/2 u_out``, ``w + r u_out``. It meets both lines
with their direction and with zero curvature, so the path's first *and* second derivatives are
continuous: a trajectory passes the corner without stopping (the lines alone would make it stop)
and its joint accelerations do not jump where a blend begins or ends, which is also where
TOPP-RA's grid would otherwise misjudge them. It lies in the triangle of its control points, so
it keeps inside the joint limits, and comes closest to the corner at its middle,
``3 r |u_out - u_in| / 16`` away. It is not on the planner's validated lines, so
:mod:`workbench.trajectory.blending` checks it before it is used.

Every piece is a polynomial ``q(σ) = c0 + c1 σ + ... + c4 σ⁴`` in its own path parameter
``σ ∈ [0, length]``: on a line only ``c0`` and ``c1``; on a blend ``σ`` runs over ``2 r``, and
``|q'| = 1`` at both ends. That is what TOPP-RA needs: ``q(s)``, ``q'(s)`` and ``q''(s)`` at any s.
"""

from __future__ import annotations

import numpy as np

DEGREE = 4


def blend_coefficients(corner: np.ndarray, u_in: np.ndarray, u_out: np.ndarray, radius: float) -> np.ndarray:
    """The blend's power coefficients ``c0..c4`` (5, n) in ``σ ∈ [0, 2 r]``: the Bézier curve of
    the module docstring is ``P0 + 2r u_in t + 2r Δu t³ - r Δu t⁴`` with ``t = σ / 2r`` and
    ``Δu = u_out - u_in``."""
    turn = u_out - u_in
    return np.stack([corner - radius * u_in, u_in, np.zeros_like(u_in), turn / (4.0 * radius ** 2),
                     -turn / (16.0 * radius ** 3)])


def line_coefficients(start: np.ndarray, direction: np.ndarray) -> np.ndarray:
    zero = np.zeros_like(start)
    return np.stack([start, direction, zero, zero, zero])


def polynomial(coefficients: np.ndarray, sigma: np.ndarray, order: int) -> np.ndarray:
    """The ``order``-th derivative of ``Σ c_k σ^k`` (coefficients (..., 5, n), σ (...)) by Horner."""
    if order not in (0, 1, 2):
        raise ValueError(f"order {order}: a path has derivatives of order 0, 1 and 2")
    sigma = np.asarray(sigma, dtype=float)[..., None]
    factors = {0: [1, 1, 1, 1, 1], 1: [0, 1, 2, 3, 4], 2: [0, 0, 2, 6, 12]}[order]
    result = factors[DEGREE] * coefficients[..., DEGREE, :]
    for k in range(DEGREE - 1, order - 1, -1):
        result = result * sigma + factors[k] * coefficients[..., k, :]
    return result


class BlendedPath:
    """Lines and blends through ``waypoints`` (K, n) with blend radii ``radii`` (K,; 0 at the
    ends and wherever the path stops; a radius never exceeds half of either adjacent segment).
    Joint-space lengths parameterise it (``s`` from 0 to :attr:`length`)."""

    def __init__(self, waypoints: np.ndarray, radii: np.ndarray):
        waypoints = np.asarray(waypoints, dtype=float)
        radii = np.asarray(radii, dtype=float)
        steps = np.diff(waypoints, axis=0)
        lengths = np.linalg.norm(steps, axis=1)
        if np.any(lengths <= 0):
            raise ValueError("waypoints repeat: drop repeated waypoints first")
        directions = steps / lengths[:, None]
        coefficients, sizes, blend = [], [], []
        for i in range(len(steps)):
            if i > 0 and radii[i] > 0:           # the blend into segment i, around waypoint i
                coefficients.append(blend_coefficients(waypoints[i], directions[i - 1], directions[i], radii[i]))
                sizes.append(2.0 * radii[i])
                blend.append(True)
            line = lengths[i] - radii[i] - radii[i + 1]
            if line > 1e-12 * lengths[i]:        # two blends may take a whole segment
                coefficients.append(line_coefficients(waypoints[i] + radii[i] * directions[i], directions[i]))
                sizes.append(line)
                blend.append(False)
        self.coefficients = np.array(coefficients)
        self.sizes = np.array(sizes)
        self.is_blend = np.array(blend, dtype=bool)
        self.starts = np.concatenate([[0.0], np.cumsum(self.sizes)[:-1]])
        self.length = float(np.sum(self.sizes))
        self.start, self.end = waypoints[0].copy(), waypoints[-1].copy()

    @property
    def dof(self) -> int:
        return self.coefficients.shape[2]

    def piece_at(self, s: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.starts, s, side="right") - 1, 0, len(self.sizes) - 1)

    def evaluate(self, s, order: int = 0, pieces: np.ndarray | None = None) -> np.ndarray:
        """``q``, ``q'`` or ``q''`` (order 0, 1, 2) at path positions ``s`` (any shape S; result
        S + (n,)), on ``pieces`` if given (an interval's own piece, also at its ends)."""
        s = np.asarray(s, dtype=float)
        piece = self.piece_at(s) if pieces is None else np.broadcast_to(pieces, s.shape)
        return polynomial(self.coefficients[piece], s - self.starts[piece], order)


class ToppraPath:
    """A :class:`BlendedPath` as toppra's geometric path (``toppra.interpolator``'s interface:
    ``path(s, order)``, ``dof``, ``path_interval``); the ends return the waypoints exactly."""

    def __init__(self, path: BlendedPath):
        self.path = path

    @property
    def dof(self) -> int:
        return self.path.dof

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, self.path.length])

    def __call__(self, path_positions, order: int = 0) -> np.ndarray:
        scalar = np.ndim(path_positions) == 0
        s = np.clip(np.atleast_1d(np.asarray(path_positions, dtype=float)), 0.0, self.path.length)
        values = self.path.evaluate(s, order)
        if order == 0:                  # the rest positions bit for bit, not a sum of rounded terms
            values[s <= 0.0] = self.path.start
            values[s >= self.path.length] = self.path.end
        return values[0] if scalar else values
