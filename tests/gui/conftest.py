"""A live ``workbench serve`` (API and 3D workbench on free loopback ports, its own data
directory) for the browser tests of the GUI (the ``browser`` fixture: ``tests/conftest.py``).
Screenshots go to ``$WORKBENCH_TEST_ARTEFACTS/gui`` (default: pytest's temporary folder)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

START_S = 240.0  # a cold start compiles the kernels (about 40 s quiet) and warms a worker up; longer when busy


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class LiveServer:
    """``workbench serve`` in a subprocess; ``url`` (API) and ``gui_url`` (3D workbench)."""

    def __init__(self, data_dir: Path, scene: str = "kr16_cell_pillar", env: dict | None = None,
                 host: str = "127.0.0.1", token: str | None = None):
        """``host``: the API's address (127.0.0.2 stands for a remote one); ``token``: its token."""
        self.port, self.gui_port = free_port(), free_port()
        self.token = token
        self.url, self.gui_url = f"http://{host}:{self.port}", f"http://127.0.0.1:{self.gui_port}"
        self.log = data_dir / "serve.log"
        data_dir.mkdir(parents=True, exist_ok=True)
        env = dict(os.environ if env is None else env, NUMBA_NUM_THREADS="1")
        self.process = subprocess.Popen(
            [sys.executable, "-m", "workbench.cli", "serve", "--host", host, "--port", str(self.port),
             "--gui-port", str(self.gui_port), "--data-dir", str(data_dir / "data"), "--scene", scene, "--jobs", "1",
             "--log-level", "warning", *(["--token", token] if token else [])],
            stdout=self.log.open("w"), stderr=subprocess.STDOUT, env=env)

    def wait_answering(self, timeout: float = 60.0) -> dict:
        """Wait until ``/api/health`` answers (the kernels may still be being prepared); its answer."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"workbench serve exited ({self.process.returncode}):\n{self.log.read_text()}")
            try:
                return httpx.get(self.url + "/api/health", timeout=2).json()
            except (httpx.HTTPError, ValueError):
                time.sleep(0.1)
        raise RuntimeError(f"workbench serve did not answer in {timeout:g} s:\n{self.log.read_text()}")

    def wait_ready(self) -> None:
        deadline = time.monotonic() + START_S
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"workbench serve exited ({self.process.returncode}):\n{self.log.read_text()}")
            try:
                health = httpx.get(self.url + "/api/health", timeout=2).json()
                if health["gui"]["ready"] and health["engine"]["workers_ready"] >= 1:
                    return
            except (httpx.HTTPError, KeyError, ValueError):
                pass
            time.sleep(0.5)
        raise RuntimeError(f"workbench serve did not become ready in {START_S:g} s:\n{self.log.read_text()}")

    def stop(self) -> None:
        self.process.terminate()
        try:
            self.process.wait(15)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(5)


@pytest.fixture(scope="module")
def live_server(tmp_path_factory):
    server = LiveServer(tmp_path_factory.mktemp("serve"))
    try:
        server.wait_ready()
        yield server
    finally:
        server.stop()


@pytest.fixture(scope="module")
def artefacts(tmp_path_factory) -> Path:
    root = os.environ.get("WORKBENCH_TEST_ARTEFACTS")
    folder = Path(root) / "gui" if root else tmp_path_factory.mktemp("gui-screenshots")
    folder.mkdir(parents=True, exist_ok=True)
    return folder
