"""Configuration space metric and local planner."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import random_boxes
from workbench.collision.checker import CollisionChecker
from workbench.collision.reference import ReferenceChecker
from workbench.planning.local_planner import LocalPlanner, bisection_order
from workbench.planning.space import ConfigurationSpace


def test_weights_bound_the_motion_of_every_point(kr16):
    """A step of length d (metric units) moves no collision-shape corner by more than d."""
    space = ConfigurationSpace(kr16)
    rng = np.random.default_rng(0)
    probe = {s.link: s for s in kr16.shapes}
    for _ in range(200):
        a = rng.uniform(kr16.lower, kr16.upper)
        b = a + rng.normal(0, 0.01, kr16.dof)
        pa, pb = kr16.fk_reference(a), kr16.fk_reference(b)
        moved = max(
            np.linalg.norm((pa[link] @ item.origin)[:3, 3] - (pb[link] @ item.origin)[:3, 3])
            + item.shape.bounding_radius() * np.linalg.norm((pa[link] - pb[link])[:3, :3], 2)
            for link, item in probe.items()
        )
        assert moved / kr16.metric_unit <= space.distance(a, b) + 1e-9


def test_metric_diagonal_and_padding(kr16):
    space = ConfigurationSpace(kr16)
    assert space.resolution == 5.0 and space.padding == pytest.approx(0.025)
    assert space.distance(kr16.lower, kr16.upper) == pytest.approx(space.diagonal())
    assert space.checks_to_cross_diagonal() == int(np.ceil(space.diagonal() / 5.0))
    custom = ConfigurationSpace(kr16, weights=np.ones(6))
    assert custom.distance(np.zeros(6), np.ones(6)) == pytest.approx(600.0)
    with pytest.raises(ValueError):
        ConfigurationSpace(kr16, resolution=0)


def test_line_spacing_never_exceeds_the_resolution(kr16):
    space = ConfigurationSpace(kr16)
    rng = np.random.default_rng(4)
    a, b = rng.uniform(kr16.lower, kr16.upper, (2, kr16.dof))
    points = np.vstack([a, space.line(a, b)])
    steps = space.distance(points[:-1], points[1:])
    assert steps.max() <= space.resolution + 1e-9
    np.testing.assert_allclose(points[-1], b)


@pytest.mark.parametrize("n", [1, 2, 3, 8, 17, 100])
def test_bisection_order_is_a_permutation_ending_first(n):
    order = bisection_order(n)
    assert sorted(order) == list(range(n)) and order[0] == n - 1


def test_local_planner_agrees_with_a_dense_sweep(kr16):
    space = ConfigurationSpace(kr16)
    checker = CollisionChecker(kr16, random_boxes(15, seed=3), padding=space.padding)
    reference = ReferenceChecker(checker)
    local = LocalPlanner(space, checker)
    rng = np.random.default_rng(8)
    starts = rng.uniform(kr16.lower, kr16.upper, (400, kr16.dof))
    starts = starts[checker.is_valid_batch(starts)][:40]
    for q0 in starts:
        q1 = q0 + rng.normal(0, 0.5, kr16.dof)
        q1 = space.clip(q1)
        sweep = reference.is_valid_batch(space.line(q0, q1))
        assert local.check_motion(q0, q1) == bool(sweep.all())
        q, fraction = local.farthest_free(q0, q1)
        first_bad = np.flatnonzero(~sweep)
        if len(first_bad) == 0:
            assert fraction == 1.0
        else:
            assert fraction == pytest.approx(first_bad[0] / len(sweep))
            assert local.path_is_valid(np.array([q0, q]))
