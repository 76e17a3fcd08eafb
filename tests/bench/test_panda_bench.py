"""The mesh-robot benchmark's scenes: seeded, MoveIt-style, with a valid non-trivial problem."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.bench.panda import KINDS, generate_scene
from workbench.scenes.world import build_world


@pytest.mark.parametrize("kind", KINDS)
def test_scenes_are_seeded_and_hold_a_real_problem(kind):
    scene = generate_scene(kind, seed=3)
    again = generate_scene(kind, seed=3)
    assert scene.model_dump() == again.model_dump()
    assert 20 <= len(scene.obstacles) <= 45
    world = build_world(scene)
    start, goal = world.configuration(scene.start), world.configuration(scene.goal)
    assert world.checker.is_valid(start) and world.checker.is_valid(goal)
    assert not world.local.check_motion(start, goal)        # a straight line does not do it
    assert not np.array_equal(start, goal)


def test_unknown_kind_is_named():
    with pytest.raises(ValueError, match="kitchen"):
        generate_scene("kitchen", seed=0)
