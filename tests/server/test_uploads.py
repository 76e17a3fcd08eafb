"""Robots and meshes uploaded through the API: checked before they are kept (names, sizes,
parsing, a URDF's mesh references, no XML entities), then usable by scenes, and the only
files outside the server's folders a scene may name."""

from __future__ import annotations

import base64

import pytest
import trimesh
from fastapi.testclient import TestClient

from tests.server.api_fixtures import WAIT_S, blocked_scene, wait_for
from workbench.paths import ROBOTS_DIR
from workbench.scenes.files import load_scene
from workbench.server.api import Settings, create_app
from workbench.server.limits import Limits


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    settings = Settings(data_dir=tmp_path_factory.mktemp("uploads"), max_concurrent_jobs=1, warmup=False, gui_port=1,
                        worker_niceness=0, allowed_hosts=["testserver"], limits=Limits(max_mesh_bytes=100_000))
    with TestClient(create_app(settings)) as test_client:
        yield test_client


def encoded(data: bytes) -> str:
    return base64.b64encode(data).decode()


def box_stl(extent: float = 0.2) -> bytes:
    return trimesh.creation.box(extents=[extent] * 3).export(file_type="stl")


def finished(http, job_id: str) -> dict:
    """Generous: the first mesh obstacle of a fresh checkout compiles the mesh kernels."""
    return wait_for(lambda: (job := http.get(f"/api/jobs/{job_id}").json())["state"]
                    not in ("queued", "running") and job, timeout=5 * WAIT_S)


def test_an_uploaded_mesh_is_an_obstacle_of_scenes(client):
    uploaded = client.post("/api/meshes", json={"name": "crate.stl", "data": encoded(box_stl(0.3))})
    assert uploaded.status_code == 201, uploaded.text
    assert uploaded.json()["reference"] == "meshes/crate.stl" and uploaded.json()["faces"] == 12
    assert [m["name"] for m in client.get("/api/meshes").json()] == ["crate.stl"]
    scene = blocked_scene()
    scene["name"] = "with_a_crate"
    scene["obstacles"].append({"name": "crate", "shape": "mesh", "mesh": "meshes/crate.stl", "position": [2, 2, 0.2]})
    assert client.post("/api/scenes", json=scene).status_code == 201
    job = client.post("/api/jobs", json={"kind": "plan", "scene": "with_a_crate", "params": {"time_limit": 0.5}})
    done = finished(client, job.json()["id"])
    assert done["state"] == "succeeded", done["error"]  # the world was built with the mesh (no path: blocked)


@pytest.mark.parametrize("body, message", [
    ({"name": "../escape.stl", "data": encoded(box_stl())}, "name: '../escape.stl' is not a plain name"),
    ({"name": "big.stl", "data": encoded(b"x" * 100_001)}, "max_mesh_bytes=100000"),
    ({"name": "junk.stl", "data": encoded(b"solid nothing here")}, "junk.stl"),
    ({"name": "notes.txt", "data": encoded(b"hello")}, "is not a mesh file"),
    ({"name": "crate.stl", "data": "***"}, "data: not valid base64"),
])
def test_bad_mesh_uploads_are_refused(client, body, message):
    response = client.post("/api/meshes", json=body)
    assert response.status_code == 422 and message in response.json()["detail"], response.text


def test_an_uploaded_robot_plans_in_a_scene(client):
    urdf = (ROBOTS_DIR / "lwr" / "lwr.urdf").read_text()
    link = urdf.index("</link>")  # give the first link a mesh of its own, uploaded with it
    urdf = urdf[:link] + ('<visual><geometry><mesh filename="meshes/cover.stl"/></geometry></visual>' + urdf[link:])
    uploaded = client.post("/api/robots", json={"name": "my_lwr", "urdf": urdf,
                                                "files": {"meshes/cover.stl": encoded(box_stl(0.05))}})
    assert uploaded.status_code == 201, uploaded.text
    assert uploaded.json() == {"name": "my_lwr", "reference": "robots/my_lwr/my_lwr.urdf", "dof": 7}
    listed = {r["name"]: r for r in client.get("/api/robots").json()}
    assert listed["my_lwr"]["reference"] == "robots/my_lwr/my_lwr.urdf" and listed["kr16"]["reference"] == "kr16"
    assert client.get("/api/robots/my_lwr").json()["dof"] == 7
    assert client.post("/api/robots", json={"name": "my_lwr", "urdf": urdf}).status_code == 409
    scene = load_scene("lwr_boxes").model_dump(mode="json", exclude_none=True)
    scene.update(name="my_lwr_boxes", active_joints=None, robot={"urdf": "robots/my_lwr/my_lwr.urdf"})
    job = client.post("/api/jobs", json={"kind": "plan", "scene": scene, "params": {"time_limit": 5.0}})
    assert job.status_code == 202, job.text
    done = finished(client, job.json()["id"])
    assert done["state"] == "succeeded" and done["summary"]["status"] == "success", done


@pytest.mark.parametrize("change, message", [
    (lambda u: u.replace("<robot", '<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot', 1),
     "DOCTYPE or ENTITY"),
    (lambda u: u.replace("</link>", '<visual><geometry><mesh filename="/etc/x.stl"/></geometry></visual></link>', 1),
     "must be one of the uploaded files"),
    (lambda u: u.replace("</link>", '<visual><geometry><mesh filename="package://x/../../y.stl"/></geometry>'
                         '</visual></link>', 1), "must be one of the uploaded files"),
    (lambda u: u[:len(u) // 2], "malformed"),
])
def test_bad_robot_uploads_are_refused(client, change, message):
    urdf = change((ROBOTS_DIR / "lwr" / "lwr.urdf").read_text())
    response = client.post("/api/robots", json={"name": "bad_robot", "urdf": urdf})
    assert response.status_code == 422 and message in response.json()["detail"], response.text
    assert "/work" not in response.json()["detail"]
    assert client.post("/api/robots", json={"name": "kr16", "urdf": urdf}).status_code == 422  # built-in name
