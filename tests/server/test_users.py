"""A lab server's users (workbench/server/users.py, user_view.py; docs/security.md#users): every
request names its user by a token, on loopback too; a user reads and changes their own jobs
and scenes, reads the shared and built-in scenes, and finds nothing of anybody else's (404,
as for an id that does not exist); a viewer changes nothing; an admin, and the server's own
token, see everything; scenes are shared read-only."""

from __future__ import annotations

import re

import pytest
from fastapi.testclient import TestClient

from tests.server.api_fixtures import SCENE, WAIT_S, wait_for
from workbench.scenes.files import load_scene
from workbench.server.api import Settings, create_app
from workbench.server.store import Store
from workbench.server.users import Users

SERVER_TOKEN = "the-server-token-of-the-users-test"


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A server with four users; ``tokens`` by name, ``http(name)`` a client for that user,
    ``ids``: alice's job, scene and artefact."""
    data = tmp_path_factory.mktemp("lab")
    store = Store(data)
    users = Users(store)
    tokens = {name: users.add(name, role) for name, role in
              (("alice", "planner"), ("bob", "planner"), ("vera", "viewer"), ("ada", "admin"))}
    store.close()
    settings = Settings(data_dir=data, max_concurrent_jobs=1, warmup=False, gui_port=1, worker_niceness=0,
                        allowed_hosts=["testserver"], token=SERVER_TOKEN)
    with TestClient(create_app(settings)) as client:
        def headers(name: str) -> dict:
            return {"Authorization": f"Bearer {tokens[name] if name != 'server' else SERVER_TOKEN}"}

        scene = load_scene(SCENE).model_dump(mode="json", exclude_none=True)
        scene["name"] = "alices_cell"
        assert client.post("/api/scenes", json=scene, headers=headers("alice")).status_code == 201
        job = client.post("/api/jobs", json={"kind": "plan", "scene": "alices_cell"}, headers=headers("alice")).json()
        wait_for(lambda: client.get(f"/api/jobs/{job['id']}", headers=headers("alice")).json()["state"]
                 not in ("queued", "running"), timeout=WAIT_S)
        yield {"client": client, "headers": headers, "tokens": tokens, "job": job["id"], "scene": "alices_cell"}


def test_every_request_names_its_user_on_loopback_too(lab):
    client = lab["client"]
    assert client.get("/api/health").status_code == 200
    refused = client.get("/api/jobs")
    assert refused.status_code == 401 and "a user's access token" in refused.json()["detail"]
    assert client.get("/api/jobs", headers={"Authorization": "Bearer not-a-token-of-anybody"}).status_code == 401
    for name in ("alice", "bob", "vera", "ada", "server"):
        assert client.get("/api/jobs", headers=lab["headers"](name)).status_code == 200


def test_the_owner_sees_their_job_and_scene(lab):
    client, alice = lab["client"], lab["headers"]("alice")
    assert lab["job"] in [job["id"] for job in client.get("/api/jobs", headers=alice).json()["data"]]
    job = client.get(f"/api/jobs/{lab['job']}", headers=alice).json()
    assert job["owner"] == "alice" and job["state"] == "succeeded"
    assert client.get(f"/api/jobs/{lab['job']}/result", headers=alice).json()["status"] == "success"
    scene = client.get(f"/api/scenes/{lab['scene']}", headers=alice).json()
    assert scene["owner"] == "alice" and scene["shared"] is False


def _routes_with_ids(client, headers) -> list[tuple[str, str]]:
    """(method, path template) of every operation whose path names a job or a scene."""
    paths = client.get("/api/openapi.json", headers=headers).json()["paths"]
    return [(method.upper(), path) for path, operations in paths.items() for method in operations
            if "{job_id}" in path or "{scene_id}" in path]


def test_another_users_ids_find_nothing_on_any_route(lab):
    """bob, a planner, tries every route that takes an id with alice's (and a viewer and
    alice's scene): never an answer that holds alice's data; 404 as for an unknown id, or 403
    for a change of an id that is taken."""
    client, bob = lab["client"], lab["headers"]("bob")
    routes = _routes_with_ids(client, bob)
    assert len(routes) >= 9
    scene = load_scene(SCENE).model_dump(mode="json", exclude_none=True)
    bodies = {"PUT": scene, "POST": {}}
    for viewer in ("bob", "vera"):
        for method, template in routes:
            path = template.replace("{job_id}", lab["job"]).replace("{scene_id}", lab["scene"])
            path = re.sub(r"\{name\}", "graph.json", path)
            if template.endswith("/sharing"):
                body = {"shared": True}
            else:
                body = bodies.get(method)
            answer = client.request(method, path, headers=lab["headers"](viewer),
                                    json=body if method in ("PUT", "POST") else None)
            assert answer.status_code in (403, 404), (viewer, method, path, answer.status_code, answer.text[:200])
            assert "alice" not in answer.text.replace("alices_cell", ""), (method, path, answer.text[:200])
    assert lab["job"] not in client.get("/api/jobs", headers=bob).text
    assert lab["scene"] not in client.get("/api/scenes", headers=bob).text
    # a job of bob's cannot read alice's roadmap artefact through its parameters
    answer = client.post("/api/jobs", headers=bob, json={"kind": "plan", "scene": lab["scene"]})
    assert answer.status_code == 404 and "not found" in answer.json()["detail"]
    # alice's things are still hers and unchanged
    assert client.get(f"/api/scenes/{lab['scene']}", headers=lab["headers"]("alice")).json()["scene"]["name"] == \
        "alices_cell"
    assert client.get(f"/api/jobs/{lab['job']}", headers=lab["headers"]("alice")).json()["state"] == "succeeded"


def test_a_viewer_changes_nothing(lab):
    client, vera = lab["client"], lab["headers"]("vera")
    scene = load_scene(SCENE).model_dump(mode="json", exclude_none=True)
    scene["name"] = "veras_cell"
    for method, path, body in (("POST", "/api/scenes", scene), ("PUT", "/api/scenes/veras_cell", scene),
                               ("POST", "/api/jobs", {"kind": "plan", "scene": SCENE})):
        answer = client.request(method, path, headers=vera, json=body)
        assert answer.status_code == 403 and "viewer" in answer.json()["detail"], (method, path)
    assert client.get(f"/api/scenes/{SCENE}", headers=vera).status_code == 200   # built-in scenes: everybody's


def test_a_shared_scene_is_read_only_for_the_others(lab):
    client, alice, bob = lab["client"], lab["headers"]("alice"), lab["headers"]("bob")
    assert client.put(f"/api/scenes/{lab['scene']}/sharing", json={"shared": True}, headers=bob).status_code == 404
    shared = client.put(f"/api/scenes/{lab['scene']}/sharing", json={"shared": True}, headers=alice)
    assert shared.status_code == 200 and shared.json()["links"]["gui"] == f"/gui/?scene={lab['scene']}"
    try:
        for name in ("bob", "vera"):
            assert client.get(f"/api/scenes/{lab['scene']}", headers=lab["headers"](name)).json()["shared"] is True
            assert lab["scene"] in client.get("/api/scenes", headers=lab["headers"](name)).text
        changed = client.put(f"/api/scenes/{lab['scene']}", headers=bob,
                             json=client.get(f"/api/scenes/{lab['scene']}", headers=bob).json()["scene"])
        assert changed.status_code == 403 and "shared read-only" in changed.json()["detail"]
        assert client.delete(f"/api/scenes/{lab['scene']}", headers=bob).status_code == 403
        # bob plans on it: his job, not alice's
        job = client.post("/api/jobs", json={"kind": "plan", "scene": lab["scene"]}, headers=bob).json()
        assert job["owner"] == "bob"
        assert client.get(f"/api/jobs/{job['id']}", headers=alice).status_code == 404
    finally:
        client.put(f"/api/scenes/{lab['scene']}/sharing", json={"shared": False}, headers=alice)
    assert client.get(f"/api/scenes/{lab['scene']}", headers=bob).status_code == 404


def test_an_admin_and_the_server_token_see_everything(lab):
    client = lab["client"]
    for name in ("ada", "server"):
        assert client.get(f"/api/jobs/{lab['job']}", headers=lab["headers"](name)).json()["owner"] == "alice"
        assert lab["scene"] in client.get("/api/scenes", headers=lab["headers"](name)).text


def test_a_server_without_users_is_one_persons(tmp_path):
    settings = Settings(data_dir=tmp_path, max_concurrent_jobs=1, warmup=False, gui_port=1, worker_niceness=0,
                        allowed_hosts=["testserver"])
    with TestClient(create_app(settings)) as client:
        assert client.get("/api/jobs").status_code == 200          # loopback, no token: as before
        scene = load_scene(SCENE).model_dump(mode="json", exclude_none=True)
        scene["name"] = "mine"
        assert client.post("/api/scenes", json=scene).json()["owner"] is None
