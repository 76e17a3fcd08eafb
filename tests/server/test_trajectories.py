"""Plan jobs with ``params.trajectory`` through the REST API: the result's summary, and
``GET /api/jobs/{id}/trajectory`` in every format, parsed back; a job without one (planned
without the option, a failed plan, another kind) is 409 saying why; bad settings and unknown
formats are 422 naming the field."""

from __future__ import annotations

import numpy as np
import pytest
from fastapi.testclient import TestClient

from tests.server.api_fixtures import SCENE, blocked_scene
from tests.server.test_api import finished, settings_for, submit
from workbench.server.api import create_app
from workbench.trajectory.formats import FORMATS, parse


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    app = create_app(settings=settings_for(tmp_path_factory.mktemp("trajectories")))
    with TestClient(app) as test_client:
        yield test_client


@pytest.fixture(scope="module")
def planned(client):
    job_id = submit(client, params={"trajectory": {"max_velocity_scaling_factor": 0.5,
                                                   "max_acceleration_scaling_factor": 0.5, "sample_rate": 50}})
    assert finished(client, job_id)["state"] == "succeeded"
    return job_id, client.get(f"/api/jobs/{job_id}/result").json()


def test_the_result_summarises_the_trajectory(planned):
    _, result = planned
    summary = result["trajectory"]
    assert summary["method"] == "toppra" and summary["sample_rate"] == 50
    assert summary["max_velocity_scaling_factor"] == 0.5 and summary["duration_s"] > 0
    assert summary["limits"]["velocity"][0] == pytest.approx(2.72 * 0.5)


@pytest.mark.parametrize("name", FORMATS)
def test_every_format_parses_back_to_the_same_samples(client, planned, name):
    job_id, result = planned
    response = client.get(f"/api/jobs/{job_id}/trajectory", params={"format": name})
    assert response.status_code == 200, response.text
    samples = parse(response.text, name)
    assert samples.joint_names == result["joint_names"] and len(samples) == result["trajectory"]["samples"]
    np.testing.assert_allclose(samples.positions[0], result["path"][0])
    np.testing.assert_allclose(samples.positions[-1], result["path"][-1], atol=1e-12)
    assert samples.duration == pytest.approx(result["trajectory"]["duration_s"], abs=1e-9)
    expected = {"json": "application/json", "csv": "text/csv", "moveit": "application/yaml", "ros2": "application/yaml"}
    assert response.headers["content-type"].startswith(expected[name])


def test_json_is_the_default_format(client, planned):
    job_id, _ = planned
    data = client.get(f"/api/jobs/{job_id}/trajectory").json()
    assert {"joint_names", "time_from_start", "positions", "velocities", "accelerations"} <= set(data)


def test_an_unknown_format_is_422_naming_it(client, planned):
    job_id, _ = planned
    response = client.get(f"/api/jobs/{job_id}/trajectory", params={"format": "xml"})
    assert response.status_code == 422 and response.json()["detail"].startswith("query.format:")


def test_a_plan_without_the_option_has_no_trajectory(client):
    job_id = submit(client)
    assert finished(client, job_id)["state"] == "succeeded"
    response = client.get(f"/api/jobs/{job_id}/trajectory")
    assert response.status_code == 409 and "planned without params.trajectory" in response.json()["detail"]


def test_a_failed_plan_has_no_trajectory(client):
    job_id = submit(client, params={"time_limit": 0.2, "trajectory": {}}, scene=blocked_scene())
    assert finished(client, job_id)["state"] == "succeeded"
    result = client.get(f"/api/jobs/{job_id}/result").json()
    assert result["status"] == "timeout" and "error" in result["trajectory"]
    response = client.get(f"/api/jobs/{job_id}/trajectory", params={"format": "moveit"})
    assert response.status_code == 409 and "found no path (status timeout)" in response.json()["detail"]


def test_unknown_jobs_are_404(client):
    assert client.get("/api/jobs/0123456789abcdef/trajectory").status_code == 404


@pytest.mark.parametrize("trajectory, field", [
    ({"max_velocity_scaling_factor": 0}, "params.trajectory.max_velocity_scaling_factor"),
    ({"max_acceleration_scaling_factor": 1.01}, "params.trajectory.max_acceleration_scaling_factor"),
    ({"acceleration_limits": {"A1": -2.0}}, "params.trajectory.acceleration_limits.A1"),
    ({"velocity_limits": {"A1": "NaN"}}, "params.trajectory.velocity_limits.A1"),
    ({"sample_rate": 1e9}, "params.trajectory.sample_rate"),
    ({"acceleration_limits": {"A7": 2.0}}, "params.trajectory.acceleration_limits: unknown joint(s) ['A7']"),
    ({"speed": 2.0}, "params.trajectory.speed"),
])
def test_bad_settings_are_422_at_submission_naming_the_field(client, trajectory, field):
    response = client.post("/api/jobs", json={"kind": "plan", "scene": SCENE, "params": {"trajectory": trajectory}})
    assert response.status_code == 422 and field in response.json()["detail"], response.text
