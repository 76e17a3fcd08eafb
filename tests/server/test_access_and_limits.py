"""What a hostile or careless client cannot do: numbers that are not finite, bodies and scenes
beyond the limits, requests without the token, with a foreign Host, from another site or as a
form, scenes that point at files outside the server's folders; and that no answer echoes a
server path. Every class of bad input gets a clear 4xx, never a 500 or a wrong answer."""

from __future__ import annotations

import json

import pytest
from fastapi.testclient import TestClient

from tests.server.api_fixtures import SCENE, TEST_KINDS, WAIT_S, blocked_scene, wait_for
from workbench.scenes.files import load_scene
from workbench.server.access import Access, host_of, token_matches
from workbench.server.api import Settings, create_app
from workbench.server.limits import Limits

TOKEN = "s3cret-token-of-the-test"


def settings_for(data_dir, **overrides) -> Settings:
    values = {"data_dir": data_dir, "max_concurrent_jobs": 1, "max_queued_jobs": 20, "warmup": False, "gui_port": 1,
                  "worker_niceness": 0, "allowed_hosts": ["testserver"],
                  "limits": Limits(max_body_bytes=200_000, max_obstacles=50, max_time_limit_s=30, max_bench_runs=10,
                                max_queued_per_client=3)}
    return Settings(**{**values, **overrides})


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with TestClient(create_app(settings_for(tmp_path_factory.mktemp("limits")), TEST_KINDS)) as test_client:
        yield test_client


def finished(http, job_id: str) -> dict:
    return wait_for(lambda: (job := http.get(f"/api/jobs/{job_id}").json())["state"]
                    not in ("queued", "running") and job, timeout=WAIT_S)


def kr16_in_a_box(size: str) -> str:
    """The issue's reproduction as raw JSON text: a box around the KR16, ``size`` verbatim."""
    scene = load_scene(SCENE).model_dump(mode="json", exclude_none=True)
    scene["name"], scene["obstacles"] = "kr16_boxed", [{"name": "cage", "shape": "box", "size": [1, 1, 1],
                                                       "position": [0, 0, 1]}]
    text = json.dumps({"kind": "plan", "scene": scene, "params": {"time_limit": 2.0}})
    return text.replace('"size": [1, 1, 1]', f'"size": {size}')


# ---------------------------------------------------------------------- numbers
def test_a_nan_box_is_refused_and_the_finite_box_blocks_the_start(client):
    """Issue 12: a NaN size used to switch collision checking off (``success`` through the box)."""
    headers = {"content-type": "application/json"}
    for size in ("[NaN, 10, 10]", "[Infinity, 10, 10]", "[-Infinity, 10, 10]", "[1e999, 10, 10]"):
        refused = client.post("/api/jobs", content=kr16_in_a_box(size), headers=headers)
        assert refused.status_code == 422, (size, refused.text)
        assert "finite" in refused.json()["detail"]
    boxed = client.post("/api/jobs", content=kr16_in_a_box("[10, 10, 10]"), headers=headers)
    assert boxed.status_code == 202, boxed.text
    assert finished(client, boxed.json()["id"])["summary"]["status"] == "invalid_start"


@pytest.mark.parametrize("params, field", [
    ({"time_limit": "NaN"}, "params.time_limit"),
    ({"seed": -5}, "params.seed"),
    ({"growth_interval": 0}, "params.growth_interval"),
])
def test_bad_numbers_in_job_parameters_are_refused_at_submission(client, params, field):
    response = client.post("/api/jobs", json={"kind": "plan", "scene": SCENE, "params": params})
    assert response.status_code == 422 and field in response.json()["detail"], response.text


# ---------------------------------------------------------------------- limits
def test_limits_are_enforced_and_reported(client):
    limits = client.get("/api/health").json()["limits"]
    assert limits["max_time_limit_s"] == 30 and limits["max_obstacles"] == 50
    too_long = client.post("/api/jobs", json={"kind": "plan", "scene": SCENE, "params": {"time_limit": 31}})
    assert too_long.status_code == 422 and "max_time_limit_s=30" in too_long.json()["detail"]
    scene = blocked_scene()
    scene["planner"]["time_limit"] = 3000  # the scene's own time limit counts too
    sneaky = client.post("/api/jobs", json={"kind": "plan", "scene": scene})
    assert sneaky.status_code == 422 and "scene.planner.time_limit" in sneaky.json()["detail"]
    runs = client.post("/api/jobs", json={"kind": "bench", "params": {"planners": ["rdt-connect", "prm-classic"],
                                                                       "runs": 6}})
    assert runs.status_code == 422 and "max_bench_runs=10" in runs.json()["detail"]
    crowded = blocked_scene()
    crowded["obstacles"] = [{"name": f"b{i}", "shape": "sphere", "radius": 0.01, "position": [2, 2, i]}
                            for i in range(51)]
    for response in (client.post("/api/scenes", json=crowded), client.post("/api/jobs", json={"kind": "plan",
                                                                                               "scene": crowded})):
        assert response.status_code == 422 and "max_obstacles=50" in response.json()["detail"]
    big = client.post("/api/scenes", content=b'{"name": "' + b"x" * 300_000 + b'"}',
                      headers={"content-type": "application/json"})
    assert big.status_code == 413 and "max_body_bytes" in big.json()["detail"]


def test_jobs_queued_per_client_are_bounded(client):
    blocker = client.post("/api/jobs", json={"kind": "test-wait", "params": {"seconds": 30}}).json()["id"]
    wait_for(lambda: client.get(f"/api/jobs/{blocker}").json()["state"] == "running")
    queued = [client.post("/api/jobs", json={"kind": "test-wait", "params": {"seconds": 1}}) for _ in range(4)]
    assert [r.status_code for r in queued] == [202, 202, 202, 503]
    assert "max_queued_per_client=3" in queued[-1].json()["detail"]
    for response in queued[:3]:
        client.post(f"/api/jobs/{response.json()['id']}/cancel")
    client.post(f"/api/jobs/{blocker}/cancel")


def test_scene_lists_are_paged_summaries(client):
    for i in range(3):
        scene = blocked_scene()
        scene["name"] = f"paged_{i}"
        assert client.post("/api/scenes", json=scene).status_code == 201
    everything = client.get("/api/scenes", params={"limit": 500})
    total = int(everything.headers["x-total-count"])
    assert total == len(everything.json()) and all("scene" not in s and "obstacles" in s for s in everything.json())
    pages = [client.get("/api/scenes", params={"limit": 2, "offset": o}).json() for o in range(0, total, 2)]
    assert [s["id"] for page in pages for s in page] == [s["id"] for s in everything.json()]
    assert client.get("/api/scenes", params={"offset": 2**62}).json() == []
    assert client.get("/api/jobs", params={"offset": 9223372036854775808}).status_code == 422


# ---------------------------------------------------------------------- files a scene may name
@pytest.mark.parametrize("change, field", [
    (lambda s: s["robot"].update(urdf="/etc/passwd.urdf"), "robot.urdf"),
    (lambda s: s["robot"].update(urdf="../../../../etc/robot.urdf"), "robot.urdf"),
    (lambda s: s["obstacles"].append({"name": "m", "shape": "mesh", "mesh": "/etc/hostname"}), "obstacles.4.mesh"),
    (lambda s: s["obstacles"].append({"name": "m", "shape": "mesh", "mesh": "/no/such/file.stl"}), "obstacles.4.mesh"),
])
def test_scenes_may_name_only_files_in_the_server_folders_and_errors_show_no_paths(client, change, field):
    scene = blocked_scene()
    change(scene)
    answers = [client.post("/api/scenes", json=scene), client.post("/api/jobs", json={"kind": "plan", "scene": scene})]
    for response in answers:
        assert response.status_code == 422, response.text
        detail = response.json()["detail"]
        assert field in detail and "outside the server's robot and scene folders" in detail
        assert "/work" not in detail and "exist" not in detail


def test_health_and_errors_show_no_server_paths(client, tmp_path):
    health = client.get("/api/health").text
    assert str(tmp_path.parent) not in health and "data_dir" not in health
    missing = client.get("/api/jobs/0123456789abcdef/artefacts/graph.json")
    assert missing.status_code == 404 and "/" not in missing.json()["detail"].replace("GET /api", "")


# ---------------------------------------------------------------------- access
def test_state_changing_requests_must_be_json_from_this_site(client):
    form = client.post("/api/jobs", content="kind=plan", headers={"content-type": "application/x-www-form-urlencoded"})
    assert form.status_code == 415
    plain = client.post("/api/jobs/0123456789abcdef/cancel", content="x", headers={"content-type": "text/plain"})
    assert plain.status_code == 415
    cross_site = client.post("/api/jobs", json={"kind": "plan"}, headers={"origin": "http://evil.example"})
    assert cross_site.status_code == 403
    same_site = client.post("/api/jobs/0123456789abcdef/cancel", headers={"origin": "http://testserver"})
    assert same_site.status_code == 404  # reached the route


def test_a_foreign_host_header_is_refused(client):
    rebinding = client.get("/api/jobs", headers={"host": "attacker.example"})
    assert rebinding.status_code == 400 and "Host" in rebinding.json()["detail"]


def test_a_token_is_required_off_loopback(tmp_path):
    with pytest.raises(ValueError, match="needs an access token"):
        create_app(settings_for(tmp_path, host="0.0.0.0"))
    app = create_app(settings_for(tmp_path, host="0.0.0.0", token=TOKEN), TEST_KINDS)
    with TestClient(app) as http:
        assert http.get("/api/health").status_code == 200  # container health checks
        assert http.get("/api/health").json()["token_required"] is True
        for path in ("/api/jobs", "/api/scenes", "/api/robots", "/api/jobs/0123456789abcdef/events"):
            refused = http.get(path)
            assert refused.status_code == 401 and refused.headers["www-authenticate"] == "Bearer", path
        assert http.get("/api/jobs", headers={"authorization": "Bearer wrong-token-wrong-token"}).status_code == 401
        assert http.get("/api/jobs", headers={"authorization": f"Bearer {TOKEN}"}).status_code == 200
        assert http.get("/api/jobs", params={"token": TOKEN}).status_code == 200  # EventSource
        assert http.post("/api/jobs", json={"kind": "plan"}).status_code == 401
        page = http.get("/", params={"token": TOKEN})
        assert page.status_code == 200 and "workbench_token" in page.headers["set-cookie"]
        assert http.get("/api/jobs").status_code == 200  # the landing page's cookie


def test_access_helpers():
    assert token_matches(None, None) and token_matches(TOKEN, TOKEN)
    assert not token_matches(TOKEN, None) and not token_matches(TOKEN, TOKEN[:-1])
    assert host_of("[::1]:8000") == "::1" and host_of("Example.org:80") == "example.org" and host_of("::1") == "::1"
    access = Access.for_bind("0.0.0.0", TOKEN, ("workbench.lan",))
    assert access.host_allowed("workbench.lan:8000") and access.host_allowed("localhost:8000")
    assert not access.host_allowed("evil.example") and not access.host_allowed(None)
    assert Access.for_bind("127.0.0.1", None).token is None


@pytest.mark.parametrize("body", [
    "[" * 1_000 + "]" * 1_000,
    "[" * 100_000 + "]" * 100_000,
    '{"kind": "plan", "params": ' + '{"a": ' * 2_000 + "1" + "}" * 2_000 + "}",
    '{"kind": "plan", "params": {"options": ' + "[" * 65 + "]" * 65 + "}}",
])
def test_deeply_nested_bodies_are_refused_by_name(client, body):
    for path in ("/api/scenes", "/api/jobs"):
        answer = client.post(path, content=body, headers={"content-type": "application/json"})
        assert answer.status_code == 422, answer.text
        assert answer.json()["detail"] == "body: arrays and objects are nested more than 64 levels deep (at most 64)"


def test_a_scene_with_a_long_list_in_its_extensions_is_stored_and_planned(client):
    scene = load_scene(SCENE).model_dump(mode="json", exclude_none=True)
    scene["name"] = "long_extension_list"
    scene["extensions"] = {"notes": list(range(20_000)), "nested": json.loads("[" * 50 + "]" * 50)}   # within max_body_bytes
    assert client.post("/api/scenes", json=scene).status_code == 201
    assert client.get("/api/scenes/long_extension_list").json()["scene"]["extensions"]["notes"][-1] == 19_999
    job = client.post("/api/jobs", json={"kind": "plan", "scene": "long_extension_list"}).json()
    assert finished(client, job["id"])["state"] == "succeeded"


def test_huge_headers_are_431(client):
    answer = client.get("/api/health", headers={"x-padding": "x" * 65_536})
    assert answer.status_code == 431 and "at most 32,768" in answer.json()["detail"]
    assert client.get("/api/health", headers={"x-padding": "x" * 4_000}).status_code == 200
