"""The blended path's geometry: lines joined by quartic blends with continuous first and second
derivatives, inside the triangle of each corner, as far from the corner as the docstring says,
and through the exact waypoints at its ends."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.trajectory.blended_path import BlendedPath, ToppraPath

WAYPOINTS = np.array([[0.0, 0.0, 0.0], [1.0, 0.2, 0.0], [1.4, 1.0, -0.3], [0.5, 1.5, 0.4]])
RADII = np.array([0.0, 0.3, 0.25, 0.0])


@pytest.fixture
def path():
    return BlendedPath(WAYPOINTS, RADII)


def test_value_and_first_two_derivatives_are_continuous_at_every_piece_boundary(path):
    for boundary in path.starts[1:]:
        for order in (0, 1, 2):
            before = path.evaluate(boundary - 1e-9, order)
            after = path.evaluate(boundary + 1e-9, order)
            np.testing.assert_allclose(before, after, atol=1e-6)


def test_derivatives_are_those_of_the_positions(path):
    s = np.linspace(0.01, path.length - 0.01, 400)
    h = 1e-6
    np.testing.assert_allclose((path.evaluate(s + h) - path.evaluate(s - h)) / (2 * h), path.evaluate(s, 1), atol=1e-6)
    np.testing.assert_allclose((path.evaluate(s + h, 1) - path.evaluate(s - h, 1)) / (2 * h), path.evaluate(s, 2),
                               atol=1e-5)


def test_a_blend_stays_in_its_corner_triangle_and_passes_the_corner_at_the_stated_distance(path):
    for index, corner in ((1, 0), (2, 1)):
        piece = np.flatnonzero(path.is_blend)[corner]
        s = path.starts[piece] + np.linspace(0, 1, 201) * path.sizes[piece]
        points = path.evaluate(s, pieces=np.full(len(s), piece))
        w, r = WAYPOINTS[index], RADII[index]
        u_in = (WAYPOINTS[index] - WAYPOINTS[index - 1]) / np.linalg.norm(WAYPOINTS[index] - WAYPOINTS[index - 1])
        u_out = (WAYPOINTS[index + 1] - w) / np.linalg.norm(WAYPOINTS[index + 1] - w)
        np.testing.assert_allclose(points[0], w - r * u_in, atol=1e-12)
        np.testing.assert_allclose(points[-1], w + r * u_out, atol=1e-12)
        middle = points[100]
        assert np.linalg.norm(middle - w) == pytest.approx(3 * r * np.linalg.norm(u_out - u_in) / 16)
        # barycentric coordinates in the triangle (w - r u_in, w, w + r u_out) are all >= 0
        basis = np.column_stack([-r * u_in, r * u_out])
        coordinates, *_ = np.linalg.lstsq(basis, (points - w).T, rcond=None)
        lam_in, lam_out = coordinates
        np.testing.assert_allclose(basis @ coordinates, (points - w).T, atol=1e-12)   # in the corner's plane
        assert np.all(lam_in >= -1e-12) and np.all(lam_out >= -1e-12) and np.all(lam_in + lam_out <= 1 + 1e-12)


def test_unit_speed_on_lines_and_at_blend_ends(path):
    speeds = np.linalg.norm(path.evaluate(path.starts, 1), axis=1)
    np.testing.assert_allclose(speeds, 1.0)


def test_toppra_sees_the_exact_waypoints_at_the_ends(path):
    geometric = ToppraPath(path)
    np.testing.assert_array_equal(geometric(0.0), WAYPOINTS[0])
    np.testing.assert_array_equal(geometric(path.length), WAYPOINTS[-1])
    assert geometric(np.array([0.0, 1.0])).shape == (2, 3) and geometric.dof == 3


def test_repeated_waypoints_are_refused():
    with pytest.raises(ValueError, match="repeat"):
        BlendedPath(np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]), np.zeros(3))
