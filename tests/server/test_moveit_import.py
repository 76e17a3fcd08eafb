"""MoveIt planning scenes in through the API (POST /api/scenes/import/moveit): the stored scene
has the source's obstacles and poses, its meshes become uploads, what is not imported is named
in warnings; bad input is refused with a message naming the problem, and nothing is kept."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from fastapi.testclient import TestClient

from workbench.scenes.moveit import import_moveit
from workbench.scenes.schema import pose_matrix
from workbench.scenes.world import build_world
from workbench.server.api import Settings, create_app
from workbench.server.limits import Limits

FIXTURES = Path(__file__).parents[1] / "scenes" / "moveit"
ROUTE = "/api/scenes/import/moveit"
MAX_BODY = 64 * 1024


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("moveit_import")


@pytest.fixture(scope="module")
def client(data_dir):
    settings = Settings(data_dir=data_dir, max_concurrent_jobs=1, warmup=False, gui_port=1, worker_niceness=0,
                        allowed_hosts=["testserver"], limits=Limits(max_body_bytes=MAX_BODY))
    with TestClient(create_app(settings)) as test_client:
        yield test_client


def text(name: str) -> str:
    return (FIXTURES / name).read_text()


def stored(client) -> tuple[list[str], list[str]]:
    """Ids of the user scenes and names of the uploaded meshes."""
    scenes = [s["id"] for s in client.get("/api/scenes", params={"limit": 500}).json() if not s["builtin"]]
    return scenes, [m["name"] for m in client.get("/api/meshes").json()]


def poses(scene: dict) -> dict[str, np.ndarray]:
    return {o["name"]: pose_matrix(o["position"], o["rpy"]) for o in scene["obstacles"]}


def test_the_imported_scene_has_the_obstacles_and_poses_of_its_source(client):
    answer = client.post(ROUTE, json={"name": "shelf_from_yaml", "planning_scene": text("shelf.yaml"),
                                      "motion_plan_request": text("request.yaml")})
    assert answer.status_code == 201, answer.text
    assert answer.headers["location"] == "/api/scenes/shelf_from_yaml"
    body = answer.json()
    scene = client.get("/api/scenes/shelf_from_yaml").json()["scene"]
    assert body["scene"] == scene and not body["builtin"]
    obstacles = {o["name"]: o for o in scene["obstacles"]}
    assert sorted(obstacles) == ["ball", "table/0", "table/1", "tetra"]
    # by hand from shelf.yaml: the table turned 90 degrees about z, its board 0.1 m above its origin
    board = pose_matrix(obstacles["table/0"]["position"], obstacles["table/0"]["rpy"])
    assert obstacles["table/0"]["size"] == pytest.approx([1.2, 0.8, 0.05])
    assert board[:3, 3] == pytest.approx([0.6, 0.0, 0.5])
    assert board[:3, :3] == pytest.approx(np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]]), abs=1e-12)
    leg = pose_matrix(obstacles["table/1"]["position"], obstacles["table/1"]["rpy"])
    assert (obstacles["table/1"]["radius"], obstacles["table/1"]["length"]) == pytest.approx((0.05, 0.8))
    assert leg[:3, 3] == pytest.approx([0.3, 0.5, 0.1]) and leg[:3, 2] == pytest.approx([1, 0, 0], abs=1e-12)
    assert obstacles["ball"]["radius"] == pytest.approx(0.1) and obstacles["ball"]["position"] == pytest.approx([0, 0.5, 1])
    # the same as the file importer's (workbench import moveit)
    from_file = import_moveit(FIXTURES / "shelf.yaml", FIXTURES / "request.yaml").scene
    for name, pose in poses(from_file).items():
        assert poses(scene)[name] == pytest.approx(pose, abs=1e-12), name
    assert (scene["start"], scene["goal"], scene["active_joints"]) == (from_file["start"], from_file["goal"], "arm")
    # the mesh part is an uploaded mesh with the source's vertices and triangles
    assert obstacles["tetra"]["mesh"] == "meshes/shelf_from_yaml_tetra.obj"
    assert body["meshes"] == ["meshes/shelf_from_yaml_tetra.obj"]
    assert "shelf_from_yaml_tetra.obj" in stored(client)[1]
    engine = client.app.state.engine
    mesh = trimesh.load(engine.uploads.meshes_dir / "shelf_from_yaml_tetra.obj", force="mesh", process=False)
    assert mesh.vertices == pytest.approx(np.array([[0, 0, 0], [0.2, 0, 0], [0, 0.2, 0], [0, 0, 0.2]]))
    assert mesh.faces.tolist() == [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]
    assert any("path_constraints" in w for w in body["warnings"])
    world = build_world(engine.load_scene("shelf_from_yaml"))  # the stored scene builds, meshes included
    assert len(world.scene.obstacles) == 4


def test_the_scene_text_format_gives_the_same_scene(client):
    answer = client.post(ROUTE, json={"name": "shelf_from_text", "planning_scene": text("shelf.scene"),
                                      "robot": "kr16"})
    assert answer.status_code == 201, answer.text
    from_text, from_yaml = answer.json()["scene"], client.get("/api/scenes/shelf_from_yaml").json()["scene"]
    assert poses(from_text).keys() == poses(from_yaml).keys()
    for name, pose in poses(from_yaml).items():
        assert poses(from_text)[name] == pytest.approx(pose, abs=1e-12), name
    assert answer.json()["meshes"] == ["meshes/shelf_from_text_tetra.obj"]


def test_unsupported_parts_are_named_in_the_warnings(client):
    message = ("robot_model_name: kr16\n"
               "robot_state:\n  attached_collision_objects:\n    - {link_name: tool0, object: {id: gripper_cup}}\n"
               "world:\n  octomap: {octomap: {data: [1, 2, 3]}}\n")
    answer = client.post(ROUTE, json={"name": "with_unsupported_parts", "planning_scene": message})
    assert answer.status_code == 201, answer.text
    warnings = " ".join(answer.json()["warnings"])
    assert "gripper_cup" in warnings and "octomap" in warnings


@pytest.mark.parametrize("body, status, message", [
    ({"name": "broken", "planning_scene": "robot_model_name: kr16\nworld: [unclosed"}, 422,
     "planning_scene: not YAML or JSON"),
    ({"name": "a_list", "planning_scene": "- 1\n- 2\n"}, 422, "planning_scene: expected a YAML or JSON mapping"),
    ({"name": "other_robot", "planning_scene": text("shelf.yaml"), "robot": "pr2"}, 422, "unknown robot 'pr2'"),
    ({"name": "no_robot", "planning_scene": text("shelf.scene")}, 422, "robot: MoveIt's .scene format names no robot"),
    ({"name": "ragged", "planning_scene": "robot_model_name: kr16\nworld: {collision_objects: oops}\n"}, 422,
     "world.collision_objects: expected a list"),
    ({"name": "bad_request", "planning_scene": text("shelf.yaml"), "motion_plan_request": "start_state: {"}, 422,
     "motion_plan_request: not YAML or JSON"),
    ({"name": "unknown_joint", "planning_scene": text("shelf.yaml"),
      "motion_plan_request": "goal_constraints: [{joint_constraints: [{joint_name: elbow, position: 1.0}]}]"}, 422,
     "elbow"),
    ({"name": "cone", "planning_scene": "robot_model_name: kr16\nworld:\n  collision_objects:\n"
      "    - {id: c, primitives: [{type: 4, dimensions: [1, 1]}], primitive_poses: [{position: {x: 0}}]}\n"}, 422,
     "cones are not supported"),
    ({"name": "kr16_cell_pillar", "planning_scene": text("shelf.yaml")}, 409,
     "'kr16_cell_pillar' is a built-in scene"),
    ({"name": "shelf_from_yaml", "planning_scene": text("shelf.yaml")}, 409,
     "scene 'shelf_from_yaml' exists already"),
    ({"name": "../escape", "planning_scene": text("shelf.yaml")}, 422, "body.name: String should match pattern"),
    ({"name": "extra", "planning_scene": text("shelf.yaml"), "octomap": "yes"}, 422, "octomap"),
])
def test_bad_input_is_refused_by_name_and_keeps_nothing(client, data_dir, body, status, message):
    before = stored(client)
    answer = client.post(ROUTE, json=body)
    assert answer.status_code == status, answer.text
    detail = answer.json()["detail"]
    assert message in detail
    assert str(data_dir) not in detail and str(FIXTURES.parents[1]) not in detail  # no server paths
    assert stored(client) == before  # no scene and no mesh was kept (meshes written before a refusal are gone)


def test_a_mesh_name_that_is_taken_is_not_overwritten(client):
    first = client.post(ROUTE, json={"name": "taken_mesh", "planning_scene": text("shelf.yaml")})
    assert first.status_code == 201, first.text
    assert client.delete("/api/scenes/taken_mesh").status_code == 204  # its mesh stays among the uploads
    again = client.post(ROUTE, json={"name": "taken_mesh", "planning_scene": text("shelf.yaml")})
    assert again.status_code == 201, again.text
    assert again.json()["meshes"] == ["meshes/taken_mesh_tetra-2.obj"]


def test_the_access_rules_of_changes_apply(client):
    body = {"name": "from_elsewhere", "planning_scene": text("shelf.yaml")}
    assert client.post(ROUTE, json=body, headers={"Origin": "https://elsewhere.example"}).status_code == 403
    big = {"name": "too_big", "planning_scene": "robot_model_name: kr16\n" + "#" * MAX_BODY}
    answer = client.post(ROUTE, json=big)
    assert answer.status_code == 413 and "max_body_bytes" in answer.json()["detail"]
    assert client.post(ROUTE, content=text("shelf.yaml"), headers={"Content-Type": "application/x-yaml"}).status_code \
        == 415
    assert "from_elsewhere" not in stored(client)[0] and "too_big" not in stored(client)[0]
