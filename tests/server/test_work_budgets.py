"""Work budgets through REST: every extreme the hostile probes sent (a scan of 3e7 poses, 1e10
poses, a spacing of 1e-309, a corner at 1e300, 0, 1.5 or true poses, 2-D points; a 40 m
exploration box at 2 cm voxels, an outer box at 1e300, a density of 1e308) is refused at
submission with a 422 naming the field and the limit: never a 500, never a job that runs, and
the server does not grow while refusing."""

from __future__ import annotations

import resource

import pytest
from fastapi.testclient import TestClient

from tests.server.api_fixtures import TEST_KINDS
from tests.server.test_access_and_limits import settings_for
from workbench.scenes.files import load_scene
from workbench.server.api import create_app

LINE = {"from": [1.2, -1.0, 0.4], "to": [1.2, 1.0, 0.4]}


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with TestClient(create_app(settings_for(tmp_path_factory.mktemp("budgets")), TEST_KINDS)) as test_client:
        yield test_client


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


@pytest.mark.parametrize("trajectory, named", [
    ({"lines": [LINE], "poses_per_line": 30_000_000}, "max_scan_poses=10,000"),
    ({"lines": [LINE], "poses_per_line": 1e10}, "poses_per_line"),
    ({"lines": [LINE], "poses_per_line": 0}, "poses_per_line"),
    ({"lines": [LINE], "poses_per_line": 1.5}, "poses_per_line"),
    ({"lines": [LINE], "poses_per_line": True}, "poses_per_line"),
    ({"lines": [{"from": [1.2, -1.0], "to": [1.2, 1.0]}], "poses_per_line": 5}, "lines[0].from"),
    ({"lines": [{"from": [1e300, 0, 0], "to": [1.2, 1.0, 0.4]}], "poses_per_line": 5}, "lines[0].from"),
    ({"polyline": [[0, 0, 0], [1, 0, 0]], "spacing": 1e-309}, "spacing"),
    ({"polyline": [[0, 0, 0], [1e300, 0, 0]]}, "polyline[1]"),
])
def test_a_scan_beyond_its_budget_is_refused_at_submission(client, trajectory, named):
    before = peak_rss_mb()
    refused = client.post("/api/jobs", json={"kind": "scan", "scene": "kr16_cell_pillar_scan",
                                             "params": {"trajectory": trajectory}})
    assert refused.status_code == 422, refused.text
    assert "params.trajectory" in refused.json()["detail"] and named in refused.json()["detail"]
    assert peak_rss_mb() - before < 100


def explore_scene(outer_min, outer_max) -> dict:
    data = load_scene("kr16_explore_open").model_dump(mode="json", exclude_none=True)
    data["name"] = "kr16_explore_wide"
    data["extensions"]["exploration"]["outer_box"] = {"min": outer_min, "max": outer_max}
    return data


@pytest.mark.parametrize("scene, params, named", [
    (explore_scene([-20, -20, 0], [20, 20, 40]), {"voxel_size": 0.02}, "max_voxels="),
    (explore_scene([-1e300, -1, 0], [1, 1, 2]), {}, "outer_box"),
    ("kr16_explore_open", {"density": 1e308}, "density"),
    ("kr16_explore_open", {"voxel_size": 0.01}, "max_voxels="),  # 18.75 million voxels
])
def test_an_exploration_beyond_its_budget_is_refused_at_submission(client, scene, params, named):
    before = peak_rss_mb()
    refused = client.post("/api/jobs", json={"kind": "explore", "scene": scene, "params": params})
    assert refused.status_code == 422, refused.text
    assert named in refused.json()["detail"]
    assert peak_rss_mb() - before < 100


def test_the_budgets_are_reported_and_configurable(tmp_path):
    from workbench.server.limits import Limits

    settings = settings_for(tmp_path, limits=Limits(max_scan_poses=20))
    with TestClient(create_app(settings, TEST_KINDS)) as http:
        assert http.get("/api/health").json()["limits"]["max_scan_poses"] == 20
        refused = http.post("/api/jobs", json={"kind": "scan", "scene": "kr16_cell_pillar_scan", "params": {}})
        assert refused.status_code == 422 and "153 poses" in refused.json()["detail"]
        assert "max_scan_poses=20" in refused.json()["detail"]
