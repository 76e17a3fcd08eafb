"""Roadmap job runners (tasks/jobs.py) and the ``roadmap`` job kind's runner."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.collision.reference import ReferenceChecker
from workbench.scenes.files import load_scene
from workbench.scenes.request import PlanSettings, resolve_plan_request
from workbench.scenes.world import build_world
from workbench.tasks.jobs import ROADMAP_FILE, build_roadmap_job, plan_on_roadmap
from workbench.tasks.roadmaps import RoadmapError

from .test_roadmaps import scene_file


def test_roadmap_job_builds_an_artefact_that_a_plan_can_use(tmp_path):
    scene = load_scene(scene_file(tmp_path))
    world = build_world(scene)
    summary = build_roadmap_job(world, tmp_path / "job", samples=400, seed=1)
    assert summary["file"] == ROADMAP_FILE and summary["vertices"] > 0
    request = resolve_plan_request(scene, PlanSettings(seed=2), world)
    result = plan_on_roadmap(request, tmp_path / "job" / ROADMAP_FILE)
    assert result.details["roadmap"]["vertices"] == summary["vertices"]
    if result.solved:
        assert np.all(ReferenceChecker(world.checker).is_valid_batch(world.local.densify(result.path)))
    other = load_scene(scene_file(tmp_path, block_position=(0.3, 1.1, 1.6)))
    with pytest.raises(RoadmapError, match="stale"):
        plan_on_roadmap(resolve_plan_request(other), tmp_path / "job" / ROADMAP_FILE)
