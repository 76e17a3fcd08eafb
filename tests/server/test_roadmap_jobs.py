"""The ``roadmap`` job kind and ``plan`` jobs that name a stored roadmap, through the engine."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from tests.tasks.test_roadmaps import scene_file
from workbench.collision.reference import ReferenceChecker
from workbench.scenes.schema import parse_scene
from workbench.scenes.world import build_world
from workbench.server.engine import Engine
from workbench.server.jobs import JobRequestError
from workbench.server.store import Store


@pytest.fixture(scope="module")
def engine(tmp_path_factory):
    store = Store(tmp_path_factory.mktemp("roadmap_engine"))
    engine = Engine(store, max_concurrent_jobs=1, max_queued_jobs=10, warmup_scene=None, worker_niceness=0).start()
    yield engine
    engine.stop()
    store.close()


@pytest.fixture(scope="module")
def scene_data(tmp_path_factory):
    return yaml.safe_load(scene_file(tmp_path_factory.mktemp("roadmap_scene")).read_text())


def test_plan_job_on_a_roadmap_job_returns_a_checked_path(engine, scene_data):
    built = engine.submit("roadmap", {"samples": 400, "seed": 1}, scene_data)
    done = engine.wait(built["id"], timeout=300)
    assert done["state"] == "succeeded", done["error"]
    assert [a["name"] for a in done["artefacts"]] == ["roadmap.npz"]
    summary = engine.result(built["id"])
    assert summary["vertices"] > 0

    job = engine.submit("plan", {"roadmap": built["id"], "seed": 2}, scene_data)
    done = engine.wait(job["id"], timeout=300)
    assert done["state"] == "succeeded", done["error"]
    result = engine.result(job["id"])
    assert result["details"]["roadmap"]["vertices"] == summary["vertices"]
    if result["status"] == "success":
        world = build_world(parse_scene(scene_data))
        path = world.local.densify(np.asarray(result["path"]))
        assert np.all(ReferenceChecker(world.checker).is_valid_batch(path))
    else:
        assert result["status"] == "no_path_in_roadmap"


def test_plan_job_naming_a_missing_roadmap_is_refused(engine, scene_data):
    with pytest.raises(JobRequestError, match="roadmap.npz"):
        engine.submit("plan", {"roadmap": "0123456789abcdef"}, scene_data)
    with pytest.raises(JobRequestError, match="roadmap"):
        engine.submit("plan", {"roadmap": "../../etc"}, scene_data)
