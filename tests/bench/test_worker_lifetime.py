"""``workbench bench --workers 2`` killed with ``kill -9`` takes its worker processes with it,
also while they are busy planning (a killed parent leaves them no pipe to notice)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from tests.server.api_fixtures import blocked_scene
from tests.server.test_faults import _alive, _children


def test_bench_workers_die_with_their_parent_after_kill_9(tmp_path):
    environment = dict(os.environ, NUMBA_NUM_THREADS="1")
    scene = tmp_path / "kr16_blocked.json"  # no path exists: every run plans for its whole time limit
    scene.write_text(json.dumps(blocked_scene()))
    bench = subprocess.Popen([sys.executable, "-m", "workbench.cli", "bench", str(scene), "--workers", "2",
                              "--runs", "4", "--time-limit", "60", "--planner", "rdt-connect"],
                             env=environment, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp_path)
    try:
        deadline = time.monotonic() + 120
        workers: list[int] = []
        while time.monotonic() < deadline and len(workers) < 2:
            time.sleep(0.2)
            workers = [pid for pid in _children(bench.pid)
                       if "resource_tracker" not in Path(f"/proc/{pid}/cmdline").read_text(errors="replace")]
        assert len(workers) >= 2, "the benchmark started no workers"
        time.sleep(5.0)  # the workers load their worlds and plan
        os.kill(bench.pid, signal.SIGKILL)
        bench.wait(10)
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline and any(_alive(pid) for pid in workers):
            time.sleep(0.2)
        survivors = [pid for pid in workers if _alive(pid)]
        for pid in survivors:
            os.kill(pid, signal.SIGKILL)
        assert survivors == []
    finally:
        if bench.poll() is None:
            bench.kill()
