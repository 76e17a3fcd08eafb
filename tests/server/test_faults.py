"""Faults, injected for real: a job that outgrows its memory budget; a data directory on a
file system that fills up while a job runs; ``kill -9`` of a real server
process during scene saves and a running job; cancels racing with jobs that finish."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import pytest
from fastapi.testclient import TestClient

from tests.server.api_fixtures import SCENE, TEST_KINDS, WAIT_S, blocked_scene, engine_kinds, free_port, wait_for
from workbench.server.api import Settings, create_app
from workbench.server.engine import Engine
from workbench.server.jobs import JobState, JobStateError
from workbench.server.limits import Limits
from workbench.server.store import Store


def finished(engine: Engine, job_id: str) -> dict:
    job = engine.wait(job_id, timeout=WAIT_S)
    assert job["state"] not in ("queued", "running"), f"job {job_id} still {job['state']}"
    return job


# ---------------------------------------------------------------------- memory budget
def test_a_job_beyond_its_memory_budget_fails_and_its_worker_lives_on(tmp_path):
    limits = Limits(max_job_memory_mb=256)
    with Engine(Store(tmp_path), max_concurrent_jobs=1, warmup_scene=None, worker_niceness=0,
                kinds=engine_kinds(), limits=limits) as engine:
        before = engine.result(finished(engine, engine.submit("test-pid")["id"])["id"])["pid"]
        hog = finished(engine, engine.submit("test-hog", {"megabytes": 2048})["id"])
        assert hog["state"] == "failed" and "memory budget of 256 MiB" in hog["error"], hog["error"]
        small = engine.submit("test-hog", {"megabytes": 64})
        assert finished(engine, small["id"])["state"] == "succeeded"
        assert engine.result(small["id"])["pid"] == before  # the same worker process


# ---------------------------------------------------------------------- a failing file system
@pytest.fixture
def small_file_system(tmp_path):
    """A 16 MiB tmpfs of our own (needs the right to mount, as root in CI's container)."""
    mount_point = tmp_path / "fs"
    mount_point.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16m", "tmpfs", str(mount_point)],
                             capture_output=True, text=True, check=False)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.strip()}")
    try:
        yield mount_point
    finally:
        subprocess.run(["umount", "-l", str(mount_point)], check=False)


def test_a_full_file_system_gives_503_and_the_server_recovers(small_file_system, caplog):
    settings = Settings(data_dir=small_file_system / "data", max_concurrent_jobs=1, warmup=False, gui_port=1,
                        worker_niceness=0, allowed_hosts=["testserver"])
    with TestClient(create_app(settings, TEST_KINDS)) as http:
        saved = blocked_scene()
        assert http.post("/api/scenes", json=saved).status_code == 201
        job = http.post("/api/jobs", json={"kind": "test-wait", "params": {"seconds": 60}}).json()["id"]
        wait_for(lambda: http.get(f"/api/jobs/{job}").json()["progress"])
        filler = small_file_system / "filler"
        subprocess.run(["dd", "if=/dev/zero", f"of={filler}", "bs=1M", "count=64"], capture_output=True, check=False)
        time.sleep(0.3)  # the running job's progress events meet the full disk
        other = blocked_scene()
        other["name"] = "during_the_fault"
        refused = 0
        for response in (http.post("/api/scenes", json=other),
                         http.post("/api/jobs", json={"kind": "test-wait", "params": {"seconds": 1}})):
            assert response.status_code == 503, response.text
            assert "cannot write its database" in response.json()["detail"]
            refused += 1
        health = http.get("/api/health").json()
        assert health["status"] == "degraded" and health["store"]["writable"] is False
        assert http.get(f"/api/scenes/{saved['name']}").status_code == 200  # reads still work
        filler.unlink()
        assert http.post("/api/scenes", json=other).status_code == 201  # and writes again
        assert http.get("/api/health").json()["store"]["writable"] is True
        assert refused == 2
        assert http.post(f"/api/jobs/{job}/cancel").status_code == 202
        assert wait_for(lambda: http.get(f"/api/jobs/{job}").json()["state"] == "cancelled")
    assert any("cannot write its database" in record.getMessage() for record in caplog.records)


# ---------------------------------------------------------------------- kill -9 of a real server
def _serve(data_dir: Path, port: int) -> subprocess.Popen:
    environment = dict(os.environ, NUMBA_NUM_THREADS="1")
    return subprocess.Popen([sys.executable, "-m", "workbench.cli", "serve", "--port", str(port), "--data-dir",
                             str(data_dir), "--no-gui", "--jobs", "1", "--log-level", "warning"],
                            env=environment, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    found.append(int(entry.name))
            except (OSError, IndexError, ValueError):
                pass
    return found


def _alive(pid: int) -> bool:
    try:
        return (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_kill_9_loses_nothing_saved_and_takes_the_workers_down(tmp_path):
    port = free_port()
    server = _serve(tmp_path, port)
    url = f"http://127.0.0.1:{port}"
    try:
        http = httpx.Client(base_url=url, timeout=10)
        wait_for(lambda: _up(http), timeout=120)
        wait_for(lambda: http.get("/api/health").json()["engine"]["workers_ready"] == 1, timeout=120)
        scenes = []
        for i in range(5):
            scene = blocked_scene()
            scene["name"] = f"kept_{i}"
            assert http.post("/api/scenes", json=scene).status_code == 201
            scenes.append(scene)
        done = http.post("/api/jobs", json={"kind": "plan", "scene": SCENE, "params": {"time_limit": 2.0}}).json()["id"]
        wait_for(lambda: http.get(f"/api/jobs/{done}").json()["state"] == "succeeded", timeout=WAIT_S)
        result = http.get(f"/api/jobs/{done}/result").json()
        running = http.post("/api/jobs", json={"kind": "bench", "scene": "kept_0",
                                               "params": {"runs": 5, "time_limit": 20}}).json()["id"]
        wait_for(lambda: http.get(f"/api/jobs/{running}").json()["state"] == "running")
        workers = _children(server.pid)
        assert workers, "no worker process"

        acknowledged, stop = [], threading.Event()

        def save_versions() -> None:
            with httpx.Client(base_url=url, timeout=5) as saver:
                version = 0
                while not stop.is_set():
                    scene = dict(scenes[1], description=f"version {version}")
                    try:
                        if saver.put("/api/scenes/kept_1", json=scene).status_code == 200:
                            acknowledged.append(version)
                    except httpx.HTTPError:
                        return
                    version += 1

        saver = threading.Thread(target=save_versions)
        saver.start()
        wait_for(lambda: len(acknowledged) >= 5)
        time.sleep(random.uniform(0, 0.05))
        server.send_signal(signal.SIGKILL)
        server.wait(10)
        stop.set()
        saver.join(10)
        wait_for(lambda: not any(_alive(pid) for pid in workers), timeout=5)  # workers follow their server

        store = Store(tmp_path)  # as the next server opens it
        try:
            assert {s["id"] for s in store.list_scenes(500)[0]} >= {s["name"] for s in scenes}
            version = int(store.get_scene("kept_1")["scene"]["description"].split()[1])
            assert version >= acknowledged[-1]  # every acknowledged save survived (maybe one more)
            assert store.get_result(done) == result
            assert store.get_job(running)["state"] == JobState.INTERRUPTED
        finally:
            store.close()
    finally:
        if server.poll() is None:
            server.kill()


def _up(http: httpx.Client) -> bool:
    try:
        return http.get("/api/health").status_code == 200
    except httpx.HTTPError:
        return False


# ---------------------------------------------------------------------- cancel under load
def test_a_cancelled_job_never_reports_success_or_full_progress(tmp_path):
    """Cancels that race with plans finishing: the job either succeeded before the cancel
    took effect, or it is cancelled without a successful result and below 100 %."""
    rng = random.Random(7)
    with Engine(Store(tmp_path), max_concurrent_jobs=2, warmup_scene=SCENE, worker_niceness=0,
                kinds=engine_kinds()) as engine:
        wait_for(lambda: engine.status()["workers_ready"] == 2, timeout=120)
        jobs = []
        for i in range(12):
            job = engine.submit("plan", {"time_limit": 2.0, "seed": i}, SCENE)
            # every third at once (these plans take milliseconds: a later cancel may find it done)
            time.sleep(0.0 if i % 3 == 0 else rng.uniform(0, 0.08))
            try:
                engine.cancel(job["id"])
            except JobStateError:  # finished already: nothing to cancel
                pass
            jobs.append(job["id"])
        states = {}
        for job_id in jobs:
            job = finished(engine, job_id)
            states[job["state"]] = states.get(job["state"], 0) + 1
            if job["state"] == JobState.CANCELLED:
                assert job["summary"].get("status") in (None, "cancelled"), job
                assert (job["progress"].get("fraction") or 0) < 1.0, job
            else:
                assert job["state"] == JobState.SUCCEEDED, job
        assert states.get(JobState.CANCELLED, 0) > 0, states
