"""Inputs the second hardening round found accepted: a robot with a NaN inside, a stored robot
that no longer loads (it hid every other robot behind a 500), ``"yes"`` for a boolean, a
probability of 2, a PUT whose scene names another id."""

from __future__ import annotations

import base64
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from tests.model.test_robot_file_numbers import one_joint_arm
from tests.server.api_fixtures import TEST_KINDS, blocked_scene
from tests.server.test_access_and_limits import settings_for
from workbench.model.robot import MAX_LINKS
from workbench.server.api import create_app


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("inputs")


@pytest.fixture(scope="module")
def client(data_dir):
    with TestClient(create_app(settings_for(data_dir), TEST_KINDS)) as test_client:
        yield test_client


def test_an_uploaded_robot_with_a_nan_origin_is_refused(client, tmp_path):
    urdf = Path(one_joint_arm(tmp_path, xyz="nan 0 0")).read_text()
    refused = client.post("/api/robots", json={"name": "nan_arm", "urdf": urdf, "files": {}})
    assert refused.status_code == 422 and "<origin>" in refused.json()["detail"] and "nan" in refused.json()["detail"]
    box = Path(one_joint_arm(tmp_path, geometry="<box size='nan 1 1'/>")).read_text()
    assert client.post("/api/robots", json={"name": "nan_box", "urdf": box, "files": {}}).status_code == 422
    assert "nan_arm" not in {robot["name"] for robot in client.get("/api/robots").json()}


def test_an_uploaded_mesh_with_huge_vertices_is_refused(client):
    obj = b"v 0 0 0\nv 3e38 0 0\nv 0 3e38 0\nf 1 2 3\n"
    refused = client.post("/api/meshes", json={"name": "sliver.obj", "data": base64.b64encode(obj).decode()})
    assert refused.status_code == 422 and "beyond" in refused.json()["detail"]


def test_a_stored_robot_that_no_longer_loads_is_listed_with_its_error(client, data_dir):
    folder = data_dir / "uploads" / "robots" / "chain"
    folder.mkdir(parents=True)
    count = 2000
    links = "".join(f'<link name="l{i}"/>' for i in range(count))
    joints = "".join(f'<joint name="j{i}" type="fixed"><parent link="l{i}"/><child link="l{i + 1}"/></joint>'
                     for i in range(count - 1))
    (folder / "chain.urdf").write_text(f'<robot name="chain">{links}{joints}</robot>')
    listed = client.get("/api/robots")
    assert listed.status_code == 200
    robots = {robot["name"]: robot for robot in listed.json()}
    assert robots["kr16"]["dof"] == 6 and robots["kr16"]["error"] is None
    assert robots["chain"]["dof"] is None and f"MAX_LINKS={MAX_LINKS}" in robots["chain"]["error"]
    assert str(data_dir) not in robots["chain"]["error"]
    described = client.get("/api/robots/chain")
    assert described.status_code == 422 and "MAX_LINKS" in described.json()["detail"]


@pytest.mark.parametrize("params", [{"include_graph": "yes"}, {"bidirectional": "true"}, {"use_via": 1},
                                    {"options": {"goal_bias": 2.0}}])
def test_booleans_must_be_booleans_and_probabilities_at_most_one(client, params):
    refused = client.post("/api/jobs", json={"kind": "plan", "scene": "kr16_cell_pillar",
                                             "params": {"time_limit": 1.0, **params}})
    assert refused.status_code == 422, refused.text
    assert next(iter(params)) in refused.json()["detail"] or "goal_bias" in refused.json()["detail"]


def test_a_scene_field_yes_is_not_true(client):
    scene = blocked_scene()
    scene["name"] = "yes_scene"
    scene["obstacles"][0]["static"] = "yes"
    refused = client.post("/api/scenes", json=scene)
    assert refused.status_code == 422 and "static" in refused.json()["detail"]


def test_a_put_whose_scene_names_another_id_stores_it_under_the_id_and_says_so(client):
    scene = blocked_scene()  # named kr16_blocked
    stored = client.put("/api/scenes/renamed_copy", json=scene)
    assert stored.status_code == 201
    record = stored.json()
    assert record["scene"]["name"] == "renamed_copy" and "kr16_blocked" in record["warnings"][0]
    listed = {s["id"]: s for s in client.get("/api/scenes").json()}
    assert listed["renamed_copy"]["name"] == "renamed_copy" and "kr16_blocked" not in listed
    again = client.put("/api/scenes/renamed_copy", json=record["scene"])
    assert again.status_code == 200 and again.json().get("warnings") is None
