"""The ``scan`` and ``explore`` job kinds on the engine: events, results, the map artefact."""

from __future__ import annotations

import numpy as np
import pytest

from tests.server.test_engine import engine  # noqa: F401  (the engine fixture: built-in kinds, one worker)
from workbench.exploration.voxels import VoxelMap
from workbench.server.jobs import JobRequestError

JOB_WAIT_S = 300.0   # a fresh worker may compile the ray-casting and collision kernels first


def finished(engine, job_id):
    job = engine.wait(job_id, timeout=JOB_WAIT_S)
    assert job["state"] == "succeeded", job["error"]
    return job


def test_scan_job_streams_poses_and_voxels(engine):
    line = {"polyline": [[1.2, 0.5, 1.4], [1.2, -0.5, 1.4]], "spacing": 0.25}
    job = finished(engine, engine.submit("scan", {"trajectory": line}, "kr16_cell_empty")["id"])
    result = engine.result(job["id"])
    assert result["poses"] == 5 and result["reached"] == 5 and result["path_length"] > 0
    events = engine.events(job["id"])
    initial = next(e["data"] for e in events if e["type"] == "map")
    poses = [e["data"] for e in events if e["type"] == "scan_pose"]
    assert [p["index"] for p in poses] == list(range(5))
    assert sum(len(p["changed"]) for p in poses) > 0 and all(len(p["changed"]) == len(p["states"]) for p in poses)
    path, _ = engine.artefact(job["id"], "map.npz")
    grid = VoxelMap.from_bytes(path.read_bytes())
    assert list(grid.shape) == initial["shape"]
    last = {i: s for p in poses for i, s in zip(p["changed"], p["states"])}
    assert all(grid.states.reshape(-1)[i] == s for i, s in last.items())


def test_explore_job_reports_iterations_and_the_map(engine):
    params = {"method": "M0", "iterations": 1, "candidates": 10, "visits": 2, "seed": 3}
    job = finished(engine, engine.submit("explore", params, "kr16_explore_open")["id"])
    result = engine.result(job["id"])
    assert [r["iteration"] for r in result["iterations"]] == [0, 1]
    assert result["iterations"][1]["known_fraction"] >= result["iterations"][0]["known_fraction"]
    types = [e["type"] for e in engine.events(job["id"])]
    assert {"map", "candidates", "visit", "iteration"} <= set(types)
    path, _ = engine.artefact(job["id"], "map.npz")
    grid = VoxelMap.from_bytes(path.read_bytes())
    assert np.isclose(grid.known_volume(), result["map"]["known_volume_m3"])


def test_bad_requests_are_named(engine):
    with pytest.raises(JobRequestError, match="exploration region"):
        engine.submit("explore", {}, "kr16_cell_empty")
    with pytest.raises(JobRequestError, match="trajectory"):
        engine.submit("scan", {}, "kr16_explore_open")
    with pytest.raises(JobRequestError, match="planner"):
        engine.submit("scan", {"planner": "teleport"}, "kr16_cell_empty")


def test_cancelling_an_exploration_stops_it(engine):
    from tests.server.api_fixtures import wait_for

    params = {"method": "M1", "iterations": 50, "limit": 10.0, "seed": 4}   # tight limit: slow candidates
    job = engine.submit("explore", params, "kr16_explore_open")
    wait_for(lambda: engine.job(job["id"])["state"] == "running", timeout=JOB_WAIT_S)
    engine.cancel(job["id"])
    done = engine.wait(job["id"], timeout=60)
    assert done["state"] == "cancelled"
