"""The engine: job life cycles of each kind, events, cancellation, failures, the queue bound,
persistence across restarts; the store; growth batches. The tests that take the ``engine``
fixture run twice: on this machine's worker processes and on Ray actors (a local Ray
instance, docs/architecture.md "Jobs on Ray"), which must behave the same."""

from __future__ import annotations

import time

import numpy as np
import pytest

from tests.server.api_fixtures import SCENE, WAIT_S, blocked_scene, engine_kinds, wait_for
from workbench.server.engine import Engine
from workbench.server.jobs import JobRequestError, JobStateError, QueueFullError
from workbench.server.kinds.plan import GrowthEvents
from workbench.server.store import NotFoundError, Store


@pytest.fixture(scope="module", params=["processes", "ray"])
def engine(tmp_path_factory, request):
    store = Store(tmp_path_factory.mktemp("engine"))
    # niceness 0: the timing assertions must not depend on what else the machine runs
    engine = Engine(store, max_concurrent_jobs=1, max_queued_jobs=10, warmup_scene=None, worker_niceness=0,
                    kinds=engine_kinds(), backend=request.param).start()
    yield engine
    engine.stop()
    store.close()


def finished(engine: Engine, job_id: str) -> dict:
    job = engine.wait(job_id, timeout=WAIT_S)
    assert job["state"] not in ("queued", "running"), f"job {job_id} still {job['state']}"
    return job


def running(engine: Engine, job_id: str) -> dict:
    """Wait until the job runs and has reported progress once."""
    return wait_for(lambda: (job := engine.job(job_id))["state"] == "running" and job["progress"] and job)


# ---------------------------------------------------------------------- life cycles
def test_plan_job_life_cycle_events_and_result(engine):
    job = engine.submit("plan", {"time_limit": 2.0, "seed": 1}, SCENE)
    assert job["state"] in ("queued", "running") and job["kind"] == "plan" and job["scene"] == SCENE
    done = finished(engine, job["id"])
    assert done["state"] == "succeeded", done["error"]
    result = engine.result(job["id"])
    assert result["status"] == "success" and result["seed"] == 1 and result["scene"] == SCENE
    assert len(result["path"]) >= 2 and result["path_length"] > 0 and result["collision_checks"] > 0
    assert done["summary"]["status"] == "success" and done["progress"]["fraction"] == 1.0
    assert [a["name"] for a in done["artefacts"]] == ["graph.json"]

    events = engine.events(job["id"])
    assert [e["index"] for e in events] == list(range(len(events)))
    states = [e["data"]["state"] for e in events if e["type"] == "state"]
    assert states == ["queued", "running", "succeeded"] and events[-1]["type"] == "state"
    growth = [e["data"] for e in events if e["type"] == "growth"]
    assert growth, "no growth batch"
    first = 0
    for batch in growth:  # vertex ids are contiguous across batches
        assert batch["first"] == first and len(batch["vertices"]) == len(batch["component"])
        first += len(batch["vertices"])
    assert first == result["graph_vertices"] == growth[-1]["total_vertices"]
    # the stream also carries the edge that joined the trees, which graph() leaves out
    assert sum(len(b["edges"]) for b in growth) == growth[-1]["total_edges"] >= result["graph_edges"]
    assert all(len(b["parents"]) == len(b["vertices"]) for b in growth)
    assert engine.events(job["id"], after=2) == events[3:]


def test_subscribers_get_every_event_in_order_as_it_is_recorded(engine):
    import queue

    everything, only_this = queue.Queue(), queue.Queue()
    stop_all = engine.subscribe(everything.put)
    job = engine.submit("plan", {"time_limit": 2.0, "seed": 2, "growth_interval": 0.02}, SCENE)
    stop_one = engine.subscribe(only_this.put, job["id"])
    finished(engine, job["id"])
    stop_all(), stop_one()
    seen = [everything.get_nowait() for _ in range(everything.qsize())]
    mine = [e for e in seen if e["job_id"] == job["id"]]
    recorded = engine.events(job["id"])
    assert [e["index"] for e in mine] == [e["index"] for e in recorded] == list(range(len(recorded)))
    assert [(e["type"], e["data"]) for e in mine] == [(e["type"], e["data"]) for e in recorded]
    assert all(set(e) == {"job_id", "index", "type", "data", "progress"} for e in mine)
    assert all(e["progress"] == e["data"] for e in mine if e["type"] == "progress")
    late = [only_this.get_nowait() for _ in range(only_this.qsize())]
    assert late and all(e["job_id"] == job["id"] for e in late) and late[-1]["data"]["state"] == "succeeded"
    growth = next(e["data"] for e in mine if e["type"] == "growth")
    assert set(growth) == {"first", "vertices", "component", "parents", "edges", "total_vertices", "total_edges"}
    engine.submit("test-wait", {"seconds": 0.01})  # after unsubscribing: nothing more arrives
    time.sleep(0.2)
    assert everything.empty() and only_this.empty()


def test_plan_job_task_and_planner_parameters(engine):
    job = engine.submit("plan", {"planner": "prm-visibility", "time_limit": 2.0, "include_graph": True}, SCENE)
    result = engine.result(finished(engine, job["id"])["id"])
    assert result["planner"] == "prm-visibility" and "graph" in result
    assert len(result["graph"]["vertices"]) == result["graph_vertices"]


def test_bench_job_writes_artefacts(engine):
    job = engine.submit("bench", {"planners": ["rdt-connect"], "runs": 2, "time_limit": 1.0}, SCENE)
    done = finished(engine, job["id"])
    assert done["state"] == "succeeded", done["error"]
    result = engine.result(job["id"])
    assert len(result["runs"]) == 2 and result["summaries"][0]["planner"] == "rdt-connect"
    names = {a["name"] for a in done["artefacts"]}
    assert {"bench.json", "bench.csv", "bench_summary.csv", "bench.log"} <= names
    path, media_type = engine.artefact(job["id"], "bench.csv")
    assert media_type == "text/csv" and path.read_text().startswith("scene,planner")
    path.unlink()  # a file lost from the store: a clear 404, not a 500
    with pytest.raises(NotFoundError, match="the file of artefact 'bench.csv' .* is missing"):
        engine.artefact(job["id"], "bench.csv")


def test_analyse_job(engine):
    job = engine.submit("analyse", {"analysis": "free_ratio", "samples": 2000}, SCENE)
    done = finished(engine, job["id"])
    assert done["state"] == "succeeded", done["error"]
    result = engine.result(job["id"])
    assert result["analysis"] == "free_ratio" and result["samples"] == 2000
    diagonal = engine.result(finished(engine, engine.submit("analyse", {"analysis": "diagonal"}, SCENE)["id"])["id"])
    assert diagonal["diagonal"] > 0


# ---------------------------------------------------------------------- cancellation
def test_cancel_stops_a_running_plan_long_before_its_time_limit(engine):
    """The latency itself (about 100 ms on a quiet machine) is a benchmark figure, not a test:
    here only that a 30 s plan stops at once rather than at its limit, even on a loaded machine."""
    job = engine.submit("plan", {"time_limit": 30.0}, blocked_scene())
    running(engine, job["id"])
    asked = time.perf_counter()
    engine.cancel(job["id"])
    done = engine.wait(job["id"], timeout=10)
    stopped_after = time.perf_counter() - asked
    assert done["state"] == "cancelled" and stopped_after < 5.0, stopped_after
    assert engine.result(job["id"])["status"] == "cancelled"
    with pytest.raises(JobStateError, match="finished already"):
        engine.cancel(job["id"])


def test_cancel_queued_job_and_queue_bound(engine):
    blocker = engine.submit("test-wait", {"seconds": 30})
    running(engine, blocker["id"])
    engine.max_queued_jobs = 1
    try:
        queued = engine.submit("plan", {"time_limit": 1.0})
        with pytest.raises(QueueFullError, match="queue is full"):
            engine.submit("plan", {"time_limit": 1.0})
        assert engine.cancel(queued["id"])["state"] == "cancelled"
        with pytest.raises(JobStateError, match="no result"):
            engine.result(queued["id"])
    finally:
        engine.max_queued_jobs = 10
    engine.cancel(blocker["id"])
    assert finished(engine, blocker["id"])["state"] == "cancelled"
    assert engine.result(blocker["id"])["cancelled"] is True


def test_job_that_ignores_cancel_is_stopped_and_the_worker_replaced(engine):
    job = engine.submit("test-stubborn", {"seconds": 60})
    running(engine, job["id"])
    cancelled = engine.cancel(job["id"])
    assert cancelled["state"] == "cancelled" and "worker was stopped" in cancelled["error"]
    after = engine.submit("plan", {"time_limit": 2.0})
    assert finished(engine, after["id"])["state"] == "succeeded"


# ---------------------------------------------------------------------- failures
def test_job_that_raises_fails_and_the_engine_keeps_serving(engine):
    job = engine.submit("test-explode")
    done = finished(engine, job["id"])
    assert done["state"] == "failed" and done["error"] == "RuntimeError: deliberate failure in the job"
    with pytest.raises(JobStateError, match="deliberate failure"):
        engine.result(job["id"])
    scene = blocked_scene()
    scene["obstacles"].append({"name": "part", "shape": "mesh", "mesh": "no/such/part.stl"})
    with pytest.raises(JobRequestError, match="obstacles.4.mesh: file 'no/such/part.stl' not found"):
        engine.submit("plan", {"time_limit": 1.0}, scene)
    junk = engine.uploads.meshes_dir / "junk.stl"  # a file, but not a mesh: building the world fails
    junk.parent.mkdir(parents=True, exist_ok=True)
    junk.write_text("solid nothing here\n")
    scene["obstacles"][-1]["mesh"] = "meshes/junk.stl"
    not_a_mesh = finished(engine, engine.submit("plan", {"time_limit": 1.0}, scene)["id"])
    assert not_a_mesh["state"] == "failed" and not_a_mesh["error"]
    assert str(engine.store.data_dir) not in not_a_mesh["error"] and "meshes/junk.stl" in not_a_mesh["error"]
    missing = finished(engine, engine.submit("test-missing-file")["id"])
    assert missing["state"] == "failed" and missing["error"] == "FileNotFoundError: No such file or directory"
    assert finished(engine, engine.submit("plan", {"time_limit": 2.0})["id"])["state"] == "succeeded"


def test_worker_crash_fails_the_job_and_a_new_worker_takes_over(engine):
    job = engine.submit("test-crash", {"exit_code": 3})
    done = finished(engine, job["id"])
    if engine.backend == "ray":      # Ray tells a worker's death from nothing else: the job is interrupted
        assert done["state"] == "interrupted" and "its Ray worker was lost" in done["error"]
    else:
        assert done["state"] == "failed" and "exit code 3" in done["error"]
    assert finished(engine, engine.submit("plan", {"time_limit": 2.0})["id"])["state"] == "succeeded"
    assert engine.status()["workers"] == 1


def test_invalid_submissions_are_refused_with_the_field_named(engine):
    with pytest.raises(JobRequestError, match="kind: unknown job kind 'sleep'"):
        engine.submit("sleep")
    with pytest.raises(JobRequestError, match=r"unknown parameter\(s\) \['colour'\]"):
        engine.submit("plan", {"colour": "red"})
    with pytest.raises(JobRequestError, match="params.time_limit"):
        engine.submit("plan", {"time_limit": 0})
    with pytest.raises(JobRequestError, match="params.planner: unknown planner 'rrt-magic'"):
        engine.submit("plan", {"planner": "rrt-magic"})
    with pytest.raises(JobRequestError, match="params.task: .* has no task 'nope'"):
        engine.submit("plan", {"task": "nope"})
    with pytest.raises(NotFoundError, match="scene 'atlantis'"):
        engine.submit("plan", {}, "atlantis")
    bad = blocked_scene()
    bad["obstacles"][0]["shape"] = "pyramid"
    with pytest.raises(JobRequestError, match="obstacles.0.shape"):
        engine.submit("plan", {}, bad)
    bad = blocked_scene()
    bad["start"] = {"A9": 0.0}
    with pytest.raises(JobRequestError, match=r"start: unknown joint\(s\) \['A9'\]"):
        engine.submit("plan", {}, bad)
    with pytest.raises(NotFoundError):
        engine.job("0123456789abcdef")


# ---------------------------------------------------------------------- persistence
def test_restart_keeps_results_and_interrupts_running_jobs(tmp_path):
    engine = Engine(Store(tmp_path), max_concurrent_jobs=1, warmup_scene=None, kinds=engine_kinds()).start()
    done = engine.submit("test-wait", {"seconds": 0.05})
    assert finished(engine, done["id"])["state"] == "succeeded"
    long = engine.submit("test-wait", {"seconds": 60})
    running(engine, long["id"])
    queued = engine.submit("test-wait", {"seconds": 1})
    engine.stop()
    engine.store.close()

    store = Store(tmp_path)
    assert store.get_job(done["id"])["state"] == "succeeded" and store.get_result(done["id"])["cancelled"] is False
    for job_id, where in ((long["id"], "running"), (queued["id"], "queued")):
        job = store.get_job(job_id)
        assert job["state"] == "interrupted" and where in job["error"]
        assert store.events_since(job_id)[0][-1]["data"]["state"] == "interrupted"
    store.close()


def test_store_marks_jobs_left_active_by_a_dead_server_interrupted(tmp_path):
    store = Store(tmp_path)
    job = store.create_job("plan", {}, None)
    store.set_running(job["id"])
    store.close()  # no engine.stop(): as if the process had been killed
    reopened = Store(tmp_path)
    assert reopened.interrupted_at_open == [job["id"]]
    assert reopened.get_job(job["id"])["state"] == "interrupted"
    reopened.close()


def test_store_scenes_builtin_read_only_and_user_crud(tmp_path):
    from workbench.scenes.schema import parse_scene
    from workbench.server.store import ConflictError

    store = Store(tmp_path)
    ids = {s["id"]: s["builtin"] for s in store.list_scenes()[0]}
    assert ids[SCENE] is True
    scene = parse_scene(blocked_scene())
    with pytest.raises(ConflictError, match="built-in"):
        store.put_scene(SCENE, scene)
    assert store.create_scene(scene)["id"] == "kr16_blocked"
    with pytest.raises(ConflictError, match="exists already"):
        store.create_scene(scene)
    assert store.load_scene("kr16_blocked").obstacles[-1].name == "stop"
    store.delete_scene("kr16_blocked")
    with pytest.raises(NotFoundError):
        store.get_scene("kr16_blocked")
    store.close()


# ---------------------------------------------------------------------- growth events
def _batch(first: int, count: int, parents: list[int], edges: list[tuple[int, int]], totals: tuple[int, int]):
    from workbench.planning.planners.base import GrowthBatch

    return GrowthBatch(first, np.arange(first, first + count, dtype=float)[:, None] * np.ones((1, 2)),
                       np.zeros(count, dtype=np.int64), np.array(parents, dtype=np.int64),
                       np.array(edges, dtype=np.int64).reshape(-1, 2), {"vertices": totals[0], "edges": totals[1]})


def test_growth_events_gather_the_batches_since_the_last_event():
    growth = GrowthEvents()
    assert growth.take() is None
    growth.add(_batch(0, 2, [-1, 0], [(0, 1)], (2, 1)))
    growth.add(_batch(2, 1, [1], [(1, 2), (0, 2)], (3, 3)))
    event = growth.take()
    assert event["first"] == 0 and event["vertices"] == [[0, 0], [1, 1], [2, 2]]
    assert event["parents"] == [-1, 0, 1] and event["component"] == [0, 0, 0]
    assert event["edges"] == [[0, 1], [1, 2], [0, 2]] and (event["total_vertices"], event["total_edges"]) == (3, 3)
    assert growth.take() is None
    growth.add(_batch(3, 0, [], [(2, 3)], (3, 4)))  # an edge between old vertices only
    assert growth.take() == {"first": 3, "vertices": [], "component": [], "parents": [], "edges": [[2, 3]],
                             "total_vertices": 3, "total_edges": 4}


def test_importing_the_engine_does_not_load_the_geometry_stack():
    """Workers build worlds; the server process validates scenes without building them."""
    import json
    import subprocess
    import sys

    code = ("import json, sys, workbench.server.engine, workbench.server.store; "
            "print(json.dumps(sorted(m for m in ('fcl', 'numba', 'trimesh') if m in sys.modules)))")
    loaded = json.loads(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout)
    assert loaded == []


def test_a_lost_worker_ends_its_job_and_is_replaced(engine):
    """A worker killed from outside (a Ray node lost, a process killed): its job ends, never
    left running, and a new worker takes over."""
    job = engine.submit("test-wait", {"seconds": 60})
    running(engine, job["id"])
    slot = next(slot for slot in engine._slots if slot.job_id == job["id"])
    if engine.backend == "ray":
        import ray

        ray.kill(slot.process.actor)
    else:
        slot.process.kill()
    done = finished(engine, job["id"])
    if engine.backend == "ray":
        assert done["state"] == "interrupted" and "its Ray worker was lost" in done["error"]
    else:
        assert done["state"] == "failed" and "exited unexpectedly" in done["error"]
    assert finished(engine, engine.submit("plan", {"time_limit": 2.0})["id"])["state"] == "succeeded"
