"""The growth observer and the planner factory (planning/planners/base.py, __init__.py)."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.model.robot import Robot
from workbench.planning import catalog
from workbench.planning.planners import GrowthBatch, make_planner
from workbench.planning.problem import Problem, Termination
from workbench.planning.sampling import HaltonSampler
from workbench.planning.space import ConfigurationSpace
from workbench.planning.union_find import UnionFind


@pytest.fixture(scope="module")
def kr16_world():
    robot = Robot.load("kr16")
    space = ConfigurationSpace(robot)
    checker = CollisionChecker(robot, [Obstacle.box("pillar", (0.25, 0.25, 2.0), (1.0, 0.0, 1.0)),
                                       Obstacle.box("block", (0.3, 0.3, 0.3), (0.0, 1.1, 1.6))],
                               padding=space.padding)
    return robot, space, checker


def problem(robot: Robot) -> Problem:
    start = robot.configuration({"A1": -0.6, "A2": -1.0, "A3": 0.9})
    goal = robot.configuration({"A1": 0.6, "A2": -1.0, "A3": 0.9, "A5": 0.5})
    return Problem(start, goal, seed=4)


class Collect:
    def __init__(self):
        self.batches: list[GrowthBatch] = []

    def __call__(self, batch: GrowthBatch) -> None:
        self.batches.append(batch)

    @property
    def vertices(self) -> np.ndarray:
        return np.concatenate([b.vertices for b in self.batches])


@pytest.mark.parametrize("name", catalog.planner_names())
def test_observer_sees_every_vertex_and_does_not_change_the_plan(kr16_world, name):
    robot, space, checker = kr16_world
    plain = make_planner(name, space, checker, sampler="halton").solve(problem(robot), Termination.iterations(3000))
    seen = Collect()
    watched = make_planner(name, space, checker, sampler="halton", options={"observer_batch": 16}, observer=seen)
    result = watched.solve(problem(robot), Termination.iterations(3000))
    assert result.solved and np.array_equal(result.path, plain.path)
    assert (result.samples, result.collision_checks) == (plain.samples, plain.collision_checks)
    # consecutive global ids, batches of at most 16 additions, the last flushed before solve returned
    first = [b.first_vertex for b in seen.batches]
    sizes = [len(b.vertices) for b in seen.batches]
    assert first == list(np.cumsum([0] + sizes[:-1]))
    assert all(len(b.vertices) + len(b.edges) <= 16 + 1 for b in seen.batches)
    last = seen.batches[-1].counters
    assert last["vertices"] == sum(sizes) == result.graph_size
    assert last["samples"] >= 1 and last["collision_checks"] <= result.collision_checks
    # the same configurations as the exported graph
    order = np.lexsort(seen.vertices.T)
    graph_order = np.lexsort(result.graph.vertices.T)
    np.testing.assert_array_equal(seen.vertices[order], result.graph.vertices[graph_order])
    edges = np.concatenate([b.edges for b in seen.batches])
    assert len(edges) >= len(result.graph.edges)
    assert edges.max() < sum(sizes)
    parents = np.concatenate([b.parents for b in seen.batches])
    ids = np.arange(sum(sizes))
    assert np.all(parents < ids)


def test_tree_observer_reports_trees_and_parents(kr16_world):
    robot, space, checker = kr16_world
    seen = Collect()
    result = make_planner("rdt-connect", space, checker, observer=seen).solve(problem(robot), Termination.time(5.0))
    assert result.solved
    trees = np.concatenate([b.trees for b in seen.batches])
    parents = np.concatenate([b.parents for b in seen.batches])
    assert trees[0] == 0 and trees[1] == 1 and parents[0] == -1 and parents[1] == -1
    has_parent = parents >= 0
    assert np.all(trees[parents[has_parent]] == trees[has_parent]), "a parent lies in its child's tree"


def test_factory_rejects_unknown_names_and_options(kr16_world):
    _, space, checker = kr16_world
    with pytest.raises(ValueError, match="unknown planner 'rrt'"):
        make_planner("rrt", space, checker)
    with pytest.raises(ValueError, match="unknown sampler 'sobol'"):
        make_planner("rdt-connect", space, checker, sampler="sobol")
    with pytest.raises(ValueError, match=r"no option\(s\) \['radius'\]"):
        make_planner("rdt-connect", space, checker, options={"radius": 1.0})
    with pytest.raises(ValueError, match="'max_samples': 'many' is not a whole number"):
        make_planner("prm-classic", space, checker, options={"max_samples": "many"})
    planner = make_planner("prm-classic", space, checker, options={"max_samples": 10, "radius": 2})
    assert planner.options.max_samples == 10 and planner.options.radius == 2


def test_every_catalogue_entry_names_a_class_of_its_kind():
    from workbench.planning import sampling
    from workbench.planning.planners.base import GivenParts

    for entry in catalog.PLANNERS.values():
        assert issubclass(entry.planner_class(), GivenParts) and entry.planner_class().Options is entry.options, \
            entry.name
    for entry in catalog.SAMPLERS.values():
        assert entry.sampler_class().__module__ == sampling.__name__, entry.name


def test_halton_sampler_reaches_the_planner(kr16_world):
    robot, space, checker = kr16_world
    planner = make_planner("prm-classic", space, checker, sampler="halton", options={"max_samples": 64})
    planner.construct(Termination.time(5.0), seed=0)
    expected = HaltonSampler(space, base=robot.home(), seed=0).sample(64)
    free = expected[checker.is_valid_batch(expected)]
    np.testing.assert_allclose(planner.roadmap.vertices[:len(planner.roadmap)], free)


def test_union_find():
    sets = UnionFind(4)
    assert sets.components == 4
    sets.union(0, 1)
    sets.union(2, 3)
    assert sets.connected(0, 1) and not sets.connected(1, 2) and sets.components == 2
    extra = sets.add()
    sets.union(extra, 3)
    assert sets.connected(2, extra) and sets.size(2) == 3 and sets.components == 2
