"""The ``roadmap`` job kind and the ``plan`` kind's task and roadmap parameters, through the
engine: plans on a stored roadmap; a task planned through its via or, with ``use_via`` false,
undivided (what ``workbench plan --no-via`` plans); ``use_via`` validated and described in the
kinds' parameter schema."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from tests.tasks import test_subdivided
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


def test_plan_job_with_a_filter_sampler_and_its_own_resolution(engine, scene_data):
    """The bridge sampler from the request, with parameters, in a world of the request's own
    resolution (the worker's world of the scene has another)."""
    job = engine.submit("plan", {"planner": "prm-visibility", "sampler": "bridge", "time_limit": 20.0,
                                 "sampler_options": {"source": "halton", "max_candidates_per_sample": 50},
                                 "resolution": 8.0, "seed": 3}, scene_data)
    done = engine.wait(job["id"], timeout=300)
    assert done["state"] == "succeeded", done["error"]
    result = engine.result(job["id"])
    assert result["details"]["sampler"] == "bridge" and result["samples"] > 0
    assert result["details"]["sampler_options"] == {"source": "halton", "max_candidates_per_sample": 50}


def test_plan_job_naming_a_missing_roadmap_is_refused(engine, scene_data):
    with pytest.raises(JobRequestError, match="roadmap.npz"):
        engine.submit("plan", {"roadmap": "0123456789abcdef"}, scene_data)
    with pytest.raises(JobRequestError, match="roadmap"):
        engine.submit("plan", {"roadmap": "../../etc"}, scene_data)


@pytest.fixture(scope="module")
def chain_data(tmp_path_factory):
    path = test_subdivided.scene_file(tmp_path_factory.mktemp("chain_scene"), segments=test_subdivided.SEGMENTS)
    return yaml.safe_load(path.read_text())


def planned(engine, chain_data, params: dict) -> dict:
    job = engine.submit("plan", params, chain_data)
    done = engine.wait(job["id"], timeout=300)
    assert done["state"] == "succeeded", done["error"]
    result = engine.result(job["id"])
    assert result["status"] == "success", result["message"]
    world = build_world(parse_scene(chain_data))
    assert np.all(ReferenceChecker(world.checker).is_valid_batch(world.local.densify(np.asarray(result["path"]))))
    return result


def test_a_task_is_planned_divided_at_its_via_or_undivided(engine, chain_data):
    divided = planned(engine, chain_data, {"task": "chain", "seed": 1})
    assert [s["name"] for s in divided["details"]["segments"]] == ["start → via 1", "via 1 → goal"]
    assert [s["planner"] for s in divided["details"]["segments"]] == ["rdt-connect", "rdt-visibility"]
    undivided = planned(engine, chain_data, {"task": "chain", "seed": 1, "use_via": False})
    assert "segments" not in undivided["details"] and undivided["planner"] == "rdt-connect"
    assert undivided["task"] == "chain"


def test_use_via_needs_a_task_and_is_described(engine, chain_data):
    with pytest.raises(JobRequestError, match="params.use_via: only a task"):
        engine.submit("plan", {"use_via": False}, chain_data)
    with pytest.raises(JobRequestError, match="use_via"):
        engine.submit("plan", {"task": "chain", "use_via": "sometimes"}, chain_data)
    schema = next(k for k in engine.kind_descriptions() if k["name"] == "plan")["params"]
    assert schema["properties"]["use_via"]["default"] is True
    assert "--no-via" in schema["properties"]["use_via"]["description"]
