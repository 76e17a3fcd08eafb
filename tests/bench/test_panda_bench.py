"""The mesh-robot benchmark's scenes: seeded, MoveIt-style, with a valid non-trivial problem
that RDT-connect solves."""

from __future__ import annotations

import numpy as np
import pytest

from workbench import problem_from_scene
from workbench.bench.panda import KINDS, PLANNER_OPTIONS, SOLVABLE_WITHIN, generate_scene
from workbench.planning.problem import Termination
from workbench.planning.solve import solve
from workbench.scenes.world import build_world


@pytest.mark.parametrize("kind", KINDS)
def test_scenes_are_seeded_and_hold_a_real_problem(kind):
    scene = generate_scene(kind, seed=2)      # (table seed 3 draws eight pairs it cannot solve first: a minute)
    again = generate_scene(kind, seed=2)
    assert scene.model_dump() == again.model_dump()
    assert 20 <= len(scene.obstacles) <= 45
    world = build_world(scene)
    start, goal = world.configuration(scene.start), world.configuration(scene.goal)
    assert world.checker.is_valid(start) and world.checker.is_valid(goal)
    assert not world.local.check_motion(start, goal)        # a straight line does not do it
    assert not np.array_equal(start, goal)
    assert scene.planner.options == PLANNER_OPTIONS
    result = solve(world.space, world.checker, problem_from_scene(world), "rdt-connect",
                   options=scene.planner.options, time_limit=None, termination=Termination.iterations(SOLVABLE_WITHIN))
    assert result.solved


def test_unknown_kind_is_named():
    with pytest.raises(ValueError, match="kitchen"):
        generate_scene("kitchen", seed=0)
