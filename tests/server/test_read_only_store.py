"""A store that cannot write, for real (tmpfs folders of our own, remounted read-only or
filled up): uploads answer 503 as the database's writes do; a job that ends meanwhile does
not stay ``running``: its final write is retried, then it is marked failed in memory, in
``/api/jobs`` and its event stream, a cancel answers that it has finished, and the store
records it once it writes again. A job no worker runs any more is cancelled by a cancel."""

from __future__ import annotations

import base64
import subprocess

import pytest
from fastapi.testclient import TestClient

from tests.server.api_fixtures import TEST_KINDS, WAIT_S, wait_for
from workbench.server.api import Settings, create_app

CUBE_OBJ = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"


def remount(mount_point, mode: str) -> None:
    subprocess.run(["mount", "-o", f"remount,{mode}", str(mount_point)], check=True, capture_output=True)


def mount_tmpfs(mount_point, size: str) -> None:
    mount_point.mkdir(parents=True, exist_ok=True)
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mount_point)],
                             capture_output=True, text=True, check=False)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.strip()}")


@pytest.fixture
def data_dir(tmp_path):
    """A data folder on a 16 MiB tmpfs of our own, its ``uploads/`` on another (nothing holds a
    file open there, so it can be remounted read-only); needs the right to mount (root in CI)."""
    data = tmp_path / "data"
    mount_tmpfs(data, "16m")
    try:
        mount_tmpfs(data / "uploads", "16m")
        yield data
    finally:
        subprocess.run(["umount", "-l", str(data / "uploads")], check=False)
        subprocess.run(["umount", "-l", str(data)], check=False)


@pytest.fixture
def http(data_dir):
    settings = Settings(data_dir=data_dir, max_concurrent_jobs=1, warmup=False, gui_port=1,
                        worker_niceness=0, allowed_hosts=["testserver"])
    with TestClient(create_app(settings, TEST_KINDS)) as client:
        yield client


def test_uploads_to_a_read_only_folder_answer_503(http, data_dir):
    mesh = {"name": "cube.obj", "data": base64.b64encode(CUBE_OBJ).decode()}
    robot = {"name": "arm", "urdf": "<robot name='arm'><link name='base'/></robot>", "files": {}}
    remount(data_dir / "uploads", "ro")
    try:
        for response in (http.post("/api/meshes", json=mesh), http.post("/api/robots", json=robot)):
            assert response.status_code == 503, (response.request.url, response.text)
            detail = response.json()["detail"]
            assert "cannot write its uploads folder" in detail and str(data_dir) not in detail
        assert http.get("/api/meshes").status_code == 200  # reads still work
    finally:
        remount(data_dir / "uploads", "rw")
    assert http.post("/api/meshes", json=mesh).status_code == 201


def test_a_job_that_ends_while_the_store_cannot_write_is_marked_failed(http, data_dir):
    job = http.post("/api/jobs", json={"kind": "test-wait", "params": {"seconds": 2}}).json()["id"]
    wait_for(lambda: http.get(f"/api/jobs/{job}").json()["state"] == "running", timeout=WAIT_S)
    filler = data_dir / "filler"
    subprocess.run(["dd", "if=/dev/zero", f"of={filler}", "bs=1M", "count=64"], capture_output=True, check=False)
    try:
        record = wait_for(lambda: (j := http.get(f"/api/jobs/{job}").json())["state"] != "running" and j,
                          timeout=WAIT_S)
        assert record["state"] == "failed" and "could not record it" in record["error"], record
        listed = {j["id"]: j for j in http.get("/api/jobs").json()["data"]}
        assert listed[job]["state"] == "failed"
        assert job not in {j["id"] for j in http.get("/api/jobs", params={"state": "running"}).json()["data"]}
        with http.stream("GET", f"/api/jobs/{job}/events") as stream:
            text = "".join(stream.iter_text())
        assert '"state": "failed"' in text.split("event: state")[-1]
        cancelled = http.post(f"/api/jobs/{job}/cancel")
        assert cancelled.status_code == 409 and "finished already" in cancelled.json()["detail"]
        assert http.get(f"/api/jobs/{job}/result").status_code == 409
    finally:
        filler.unlink()
    engine = http.app.state.engine
    assert wait_for(lambda: engine.store.job_state(job) == "failed", timeout=WAIT_S)  # recorded once it writes


def test_cancel_finishes_a_job_no_worker_runs(http):
    app_engine = http.app.state.engine
    orphan = app_engine.store.create_job("test-wait", {"seconds": 1})["id"]
    app_engine.store.set_running(orphan)  # as if its worker had lost it
    assert http.post(f"/api/jobs/{orphan}/cancel").status_code == 202
    assert http.get(f"/api/jobs/{orphan}").json()["state"] == "cancelled"
