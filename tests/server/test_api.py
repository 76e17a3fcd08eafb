"""The REST API, through FastAPI's TestClient and through a real uvicorn server on a free
loopback port: robots, scenes, the job life cycle of each kind, events, cancel, errors, and
persistence across a server restart."""

from __future__ import annotations

import socket

import httpx
import pytest
from fastapi.testclient import TestClient

from tests.server.api_fixtures import (
    SCENE,
    TEST_KINDS,
    WAIT_S,
    ThreadedServer,
    blocked_scene,
    iter_sse,
    parse_sse,
    wait_for,
)
from workbench.server.api import Settings, create_app


def settings_for(data_dir, **overrides) -> Settings:
    values = {"data_dir": data_dir, "max_concurrent_jobs": 1, "max_queued_jobs": 20, "warmup": False, "gui_port": 1,
                  "worker_niceness": 0, "allowed_hosts": ["testserver"]}  # the TestClient's Host
    return Settings(**{**values, **overrides})


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    app = create_app(extra_kinds=TEST_KINDS, settings=settings_for(tmp_path_factory.mktemp("api")))
    with TestClient(app) as test_client:
        yield test_client


def submit(http, kind: str = "plan", params: dict | None = None, scene=SCENE) -> str:
    response = http.post("/api/jobs", json={"kind": kind, "scene": scene, "params": params or {}})
    assert response.status_code == 202, response.text
    assert response.headers["location"] == f"/api/jobs/{response.json()['id']}"
    return response.json()["id"]


def finished(http, job_id: str) -> dict:
    return wait_for(lambda: (job := http.get(f"/api/jobs/{job_id}").json())["state"]
                    not in ("queued", "running") and job, timeout=WAIT_S)


def running(http, job_id: str) -> dict:
    return wait_for(lambda: (job := http.get(f"/api/jobs/{job_id}").json())["state"] == "running"
                    and job["progress"] and job, timeout=WAIT_S)


# ---------------------------------------------------------------------- robots, health, pages
def test_robots(client):
    robots = {r["name"]: r for r in client.get("/api/robots").json()}
    assert robots["kr16"]["dof"] == 6
    kr16 = client.get("/api/robots/kr16").json()
    assert [j["name"] for j in kr16["joints"]][:2] == ["A1", "A2"]
    assert kr16["joints"][0]["lower"] < 0 < kr16["joints"][0]["upper"]
    assert "arm" in kr16["groups"] and "arm" in kr16["presets"] and "home" in kr16["named_configurations"]
    missing = client.get("/api/robots/r2d2")
    assert missing.status_code == 404 and "robot 'r2d2' not found" in missing.json()["detail"]


def test_health_landing_page_and_docs(client):
    health = client.get("/api/health").json()
    assert health["status"] == "ok" and health["engine"]["workers"] == 1
    assert health["gui"] == {"host": "127.0.0.1", "port": 1, "running": False, "ready": False,
                             "message": "not started (workbench serve --no-gui, or the API alone)"}
    assert "plan" in health["engine"]["kinds"]
    page = client.get("/")
    assert page.status_code == 200 and "Planning Workbench" in page.text and "/docs" in page.text
    assert client.get("/static/app.js").status_code == 200
    assert client.get("/docs").status_code == 200
    paths = client.get("/api/openapi.json").json()["paths"]
    assert {"/api/jobs", "/api/jobs/{job_id}/events", "/api/scenes/{scene_id}", "/api/robots/{name}"} <= set(paths)
    kinds = {k["name"]: k for k in client.get("/api/jobs/kinds").json()}
    assert "time_limit" in kinds["plan"]["params"]["properties"]


# ---------------------------------------------------------------------- scenes
def test_builtin_scenes_are_listed_and_read_only(client):
    listed = {s["id"]: s for s in client.get("/api/scenes").json()}
    assert listed[SCENE]["builtin"] is True and listed[SCENE]["robot"] == "kr16"
    scene = client.get(f"/api/scenes/{SCENE}").json()
    assert scene["builtin"] is True and scene["scene"]["name"] == SCENE
    for method in ("put", "delete"):
        kwargs = {"json": scene["scene"]} if method == "put" else {}
        response = getattr(client, method)(f"/api/scenes/{SCENE}", **kwargs)
        assert response.status_code == 409 and "read-only" in response.json()["detail"]
    assert client.get("/api/scenes/schema").json()["title"] == "Scene"


def test_user_scene_crud(client):
    scene = blocked_scene()
    created = client.post("/api/scenes", json=scene)
    assert created.status_code == 201 and created.json()["id"] == "kr16_blocked" and not created.json()["builtin"]
    assert client.post("/api/scenes", json=scene).status_code == 409
    assert client.get("/api/scenes/kr16_blocked").json()["scene"]["obstacles"][-1]["name"] == "stop"
    scene["description"] = "changed"
    assert client.put("/api/scenes/kr16_blocked", json=scene).status_code == 200
    assert client.get("/api/scenes/kr16_blocked").json()["scene"]["description"] == "changed"
    assert client.put("/api/scenes/kr16_copy", json=scene).status_code == 201
    assert {"kr16_blocked", "kr16_copy"} <= {s["id"] for s in client.get("/api/scenes").json()}
    assert client.delete("/api/scenes/kr16_copy").status_code == 204
    missing = client.get("/api/scenes/kr16_copy")
    assert missing.status_code == 404 and "scene 'kr16_copy' not found" in missing.json()["detail"]
    assert client.delete("/api/scenes/kr16_copy").status_code == 404


@pytest.mark.parametrize("change, field", [
    (lambda s: s["obstacles"][0].update(shape="pyramid"), "obstacles.0.shape"),
    (lambda s: s.pop("robot"), "robot: Field required"),
    (lambda s: s.update(version=7), "unsupported version 7"),
    (lambda s: s["obstacles"][1].pop("size"), "needs size"),
    (lambda s: s.update(start={"A9": 0.0}), "start: unknown joint(s) ['A9']"),
    (lambda s: s.update(goal={"A1": 9.0}), "goal: joint(s) ['A1'] outside their limits"),
    (lambda s: s.update(active_joints="legs"), "active_joints: unknown joint group 'legs'"),
    (lambda s: s["robot"].update(urdf="r2d2"), "robot.urdf: unknown robot 'r2d2'"),
])
def test_invalid_scenes_are_422_naming_the_field(client, change, field):
    scene = blocked_scene()
    change(scene)
    for response in (client.post("/api/scenes", json=scene), client.put("/api/scenes/broken", json=scene),
                     client.post("/api/jobs", json={"kind": "plan", "scene": scene})):
        assert response.status_code == 422, response.text
        assert field in response.json()["detail"]
    assert client.get("/api/scenes/broken").status_code == 404


# ---------------------------------------------------------------------- jobs
def test_plan_job_life_cycle_with_events(client):
    job_id = submit(client, params={"time_limit": 2.0, "seed": 4})
    done = finished(client, job_id)
    assert done["state"] == "succeeded" and done["summary"]["status"] == "success"
    result = client.get(f"/api/jobs/{job_id}/result").json()
    assert result["status"] == "success" and result["seed"] == 4 and len(result["path"]) >= 2
    assert any(j["id"] == job_id for j in client.get("/api/jobs").json()["data"])
    assert client.get("/api/jobs", params={"state": "succeeded", "kind": "plan"}).json()["count"] >= 1

    with client.stream("GET", f"/api/jobs/{job_id}/events") as stream:
        assert stream.headers["content-type"].startswith("text/event-stream")
        events = parse_sse(stream.iter_lines())
    assert [e["id"] for e in events] == list(range(done["event_count"]))
    assert events[0]["data"]["state"] == "queued" and events[-1]["data"]["state"] == "succeeded"
    assert any(e["event"] == "growth" for e in events) and any(e["event"] == "progress" for e in events)
    with client.stream("GET", f"/api/jobs/{job_id}/events", params={"after": 2}) as stream:
        assert [e["id"] for e in parse_sse(stream.iter_lines())] == list(range(3, len(events)))
    with client.stream("GET", f"/api/jobs/{job_id}/events", headers={"Last-Event-ID": str(len(events) - 2)}) as stream:
        assert [e["id"] for e in parse_sse(stream.iter_lines())] == [len(events) - 1]

    artefacts = client.get(f"/api/jobs/{job_id}/artefacts").json()
    assert [a["name"] for a in artefacts] == ["graph.json"]
    graph = client.get(f"/api/jobs/{job_id}/artefacts/graph.json").json()
    assert len(graph["vertices"]) == result["graph_vertices"]
    assert client.get(f"/api/jobs/{job_id}/artefacts/nothing.txt").status_code == 404


def test_cancel_a_running_job(client):
    job_id = submit(client, params={"time_limit": 30.0, "growth_interval": 0.05}, scene=blocked_scene())
    running(client, job_id)
    unfinished = client.get(f"/api/jobs/{job_id}/result")
    assert unfinished.status_code == 409 and "running" in unfinished.json()["detail"]
    wait_for(lambda: client.get(f"/api/jobs/{job_id}").json()["progress"]["nodes"] > 10)
    cancelled = client.post(f"/api/jobs/{job_id}/cancel")
    assert cancelled.status_code == 202
    assert finished(client, job_id)["state"] == "cancelled"
    with client.stream("GET", f"/api/jobs/{job_id}/events") as stream:
        events = parse_sse(stream.iter_lines())
    assert events[-1]["data"]["state"] == "cancelled" and any(e["event"] == "growth" for e in events)
    assert client.get(f"/api/jobs/{job_id}/result").json()["status"] == "cancelled"
    again = client.post(f"/api/jobs/{job_id}/cancel")
    assert again.status_code == 409 and "finished already" in again.json()["detail"]


def test_bench_job(client):
    job_id = submit(client, "bench", {"planners": ["rdt-connect"], "runs": 2, "time_limit": 1.0})
    assert finished(client, job_id)["state"] == "succeeded"
    result = client.get(f"/api/jobs/{job_id}/result").json()
    assert result["summaries"][0]["runs"] == 2
    log = client.get(f"/api/jobs/{job_id}/artefacts/bench.log")
    assert log.status_code == 200 and "Experiment" in log.text


def test_analyse_job(client):
    job_id = submit(client, "analyse", {"analysis": "connectivity", "samples": 200})
    assert finished(client, job_id)["state"] == "succeeded"
    assert client.get(f"/api/jobs/{job_id}/result").json()["analysis"] == "connectivity"


def test_failing_job_is_failed_and_the_server_keeps_serving(client):
    job_id = submit(client, "test-explode", scene=None)
    done = finished(client, job_id)
    assert done["state"] == "failed" and "deliberate failure" in done["error"]
    no_result = client.get(f"/api/jobs/{job_id}/result")
    assert no_result.status_code == 409 and "deliberate failure" in no_result.json()["detail"]
    assert client.get("/api/health").json()["status"] == "ok"
    assert finished(client, submit(client, params={"time_limit": 2.0}))["state"] == "succeeded"


@pytest.mark.parametrize("body, status, message", [
    ({"kind": "sleep"}, 422, "kind: unknown job kind 'sleep'"),
    ({"kind": "plan", "params": {"colour": "red", "seed": 1}}, 422, "unknown parameter(s) ['colour']"),
    ({"kind": "plan", "params": {"time_limit": -1}}, 422, "params.time_limit"),
    ({"kind": "plan", "params": {"seed": "abc"}}, 422, "params.seed"),
    ({"kind": "plan", "params": {"planner": "rrt-magic"}}, 422, "unknown planner 'rrt-magic'"),
    ({"kind": "bench", "params": {"planners": ["prm-classic:uni"]}}, 422, "no unidirectional"),
    ({"kind": "plan", "scene": "atlantis"}, 404, "scene 'atlantis' (field 'scene') not found"),
    ({"kind": "plan", "params": {"sampler": "sobol"}}, 422, "params.sampler: unknown sampler 'sobol'"),
    ({"kind": "plan", "params": {"sampler": "grid", "sampler_options": {"per_axis": 0}}}, 422,
     "params.sampler_options.per_axis: Input should be greater than or equal to 1"),
    ({"kind": "plan", "params": {"sampler_options": {"length": 3}}}, 422,
     "params: sampler_options.length: sampler 'uniform' has no such parameter; its parameters: none"),
    ({"kind": "roadmap", "params": {"planner": "rdt-connect"}}, 422, "'rdt-connect' is a tree planner"),
    ({"kind": "plan", "params": {"resolution": 0.0}}, 422, "params.resolution"),
    ({"kind": "plan", "params": {"options": {"colour": 1}}}, 422, "colour"),
    ({"kind": "plan", "params": {"seed": -5}}, 422, "params.seed: Input should be greater than or equal to 0"),
    ({"kind": "plan", "scene": {"name": "x"}}, 422, "robot: Field required"),
    ({"kind": "plan", "scene": 7}, 422, "body.scene"),
    ({"scene": SCENE}, 422, "body.kind: Field required"),
    ({"kind": "plan", "priority": 1}, 422, "body.priority: Extra inputs are not permitted"),
])
def test_invalid_job_requests(client, body, status, message):
    response = client.post("/api/jobs", json=body)
    assert response.status_code == status, response.text
    assert message in response.json()["detail"]


def test_a_stored_scene_with_an_unknown_planner_is_refused_at_submission(client):
    scene = blocked_scene()
    scene["name"], scene["planner"] = "bogus_planner", {"planner": "bogus"}
    stored = client.post("/api/scenes", json=scene)
    if stored.status_code == 201:  # the schema may let the name through; submission must not
        refused = client.post("/api/jobs", json={"kind": "plan", "scene": "bogus_planner"})
        assert refused.status_code == 422 and "unknown planner 'bogus'" in refused.json()["detail"], refused.text
    else:
        assert stored.status_code == 422 and "bogus" in stored.json()["detail"]


def test_unknown_jobs_are_404(client):
    for method, path in (("get", ""), ("get", "/result"), ("post", "/cancel"), ("get", "/events"),
                         ("get", "/artefacts")):
        response = getattr(client, method)(f"/api/jobs/0123456789abcdef{path}")
        assert response.status_code == 404 and "job '0123456789abcdef' not found" in response.json()["detail"]
    assert client.get("/api/jobs", params={"state": "lost"}).status_code == 422


def test_full_queue_is_503(tmp_path):
    with TestClient(create_app(extra_kinds=TEST_KINDS, settings=settings_for(tmp_path, max_queued_jobs=1))) as http:
        blocker = submit(http, "test-wait", {"seconds": 30}, scene=None)
        running(http, blocker)
        submit(http, "test-wait", {"seconds": 1}, scene=None)
        refused = http.post("/api/jobs", json={"kind": "test-wait", "params": {"seconds": 1}})
        assert refused.status_code == 503 and "queue is full" in refused.json()["detail"]
        assert refused.headers["retry-after"] == "1"
        http.post(f"/api/jobs/{blocker}/cancel")


# ---------------------------------------------------------------------- a real server
def test_real_server_life_cycle_and_restart_persistence(tmp_path):
    settings = settings_for(tmp_path)
    with ThreadedServer(create_app(settings, TEST_KINDS)) as server, httpx.Client(base_url=server.url, timeout=10) as http:
        assert http.get("/api/health").json()["status"] == "ok"
        done_id = submit(http, params={"time_limit": 2.0})
        assert finished(http, done_id)["state"] == "succeeded"
        with http.stream("GET", f"/api/jobs/{done_id}/events") as stream:
            events = parse_sse(stream.iter_lines())
        assert events[-1]["data"]["state"] == "succeeded"
        bench_id = submit(http, "bench", {"planners": ["rdt-connect"], "runs": 1, "time_limit": 1.0})
        assert finished(http, bench_id)["state"] == "succeeded"
        failed_id = submit(http, "test-explode", scene=None)
        assert finished(http, failed_id)["state"] == "failed"
        # live events: growth batches arrive while the planner runs; a cancel ends the stream
        live_id = submit(http, params={"time_limit": 60.0, "growth_interval": 0.05}, scene=blocked_scene())
        seen, cancelled = [], False
        with http.stream("GET", f"/api/jobs/{live_id}/events") as stream:
            for event in iter_sse(stream.iter_lines()):
                seen.append(event)
                if not cancelled and sum(e["event"] == "growth" for e in seen) == 3:
                    answer = http.post(f"/api/jobs/{live_id}/cancel")
                    assert answer.status_code == 202, (answer.json(), http.get(f"/api/jobs/{live_id}").json())
                    cancelled = True
        assert [e["id"] for e in seen] == list(range(len(seen))) and seen[-1]["data"]["state"] == "cancelled"
        # resumable: reconnecting after any index gives the rest
        with http.stream("GET", f"/api/jobs/{live_id}/events", headers={"Last-Event-ID": "3"}) as stream:
            assert parse_sse(stream.iter_lines()) == seen[4:]

        long_id = submit(http, params={"time_limit": 60.0}, scene=blocked_scene())
        running(http, long_id)
        # a reader that goes away mid-stream leaves no subscription behind
        engine = server.server.config.app.state.engine
        with http.stream("GET", f"/api/jobs/{long_id}/events") as stream:
            next(iter_sse(stream.iter_lines()))
            assert len(engine._subscribers) == 1
        wait_for(lambda: not engine._subscribers, timeout=10)
        result = http.get(f"/api/jobs/{done_id}/result").json()

    with ThreadedServer(create_app(settings, TEST_KINDS)) as server, httpx.Client(base_url=server.url, timeout=10) as http:
        assert http.get(f"/api/jobs/{done_id}/result").json() == result
        assert http.get(f"/api/jobs/{bench_id}/artefacts/bench.json").status_code == 200
        assert http.get(f"/api/jobs/{failed_id}").json()["error"] == "RuntimeError: deliberate failure in the job"
        interrupted = http.get(f"/api/jobs/{long_id}").json()
        assert interrupted["state"] == "interrupted" and "stopped" in interrupted["error"]
        with http.stream("GET", f"/api/jobs/{long_id}/events") as stream:
            assert parse_sse(stream.iter_lines())[-1]["data"]["state"] == "interrupted"
        assert finished(http, submit(http, params={"time_limit": 2.0}))["state"] == "succeeded"


def test_serve_refuses_a_port_in_use(tmp_path, capsys):
    from workbench.cli import EXIT_ERROR, main

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["serve", "--port", str(port), "--data-dir", str(tmp_path)]) == EXIT_ERROR
    assert f"cannot listen on 127.0.0.1:{port}" in capsys.readouterr().err


def test_serve_refuses_an_unusable_data_dir_an_open_bind_without_token_and_a_bad_port(tmp_path, capsys):
    from workbench.cli import EXIT_ERROR, main

    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert main(["serve", "--data-dir", str(blocker / "data"), "--no-gui"]) == EXIT_ERROR
    assert "cannot use the data directory" in capsys.readouterr().err
    assert main(["serve", "--host", "0.0.0.0", "--data-dir", str(tmp_path), "--no-gui"]) == EXIT_ERROR
    assert "needs an access token" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["serve", "--port", "99999"])
    assert "not a port number" in capsys.readouterr().err
