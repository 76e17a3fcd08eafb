"""Start-up benchmark (``workbench bench startup``): what a new user's first contact costs.

Each measurement runs the product as a user would, in a new process, with an empty compile
cache of its own (a temporary ``NUMBA_CACHE_DIR``, and a temporary ``WORKBENCH_CACHE`` for the
allowed-collision matrices):

* **prepare**: ``workbench prepare --json``: every compiled kernel, CPU and wall seconds per
  step (what each step compiled), the process's CPU seconds and peak memory;
* **plan**: ``workbench plan kr16_cell_pillar --json``: wall and CPU seconds of the command,
  the plan's status and its planning time (which must not include compiling);
* **serve**: ``workbench serve``: seconds until ``/api/health`` answers, until the 3D
  workbench's port serves its page (the scene is shown from then on), until the kernels are
  prepared, until the GUI's panels are open and a worker is ready, until a plan job submitted
  as soon as the server answered has finished, and that job's end after preparation ended;
  then a second job's latency;
* the same **warm**: ``plan`` and ``serve`` again on the caches the cold runs left, ``runs``
  times (medians).

CPU seconds and peak memory of a command include its own child processes (the server's
preparing process and workers), as the kernel accounts them when they end.
"""

from __future__ import annotations

import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

SCENE = "kr16_cell_pillar"
SERVE_TIMEOUT_S = 900.0   # a cold start on a very busy machine


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _environment(cache: Path) -> dict:
    return dict(os.environ, NUMBA_CACHE_DIR=str(cache / "numba"), WORKBENCH_CACHE=str(cache / "workbench"))


def _command(*args: str) -> list[str]:
    return [sys.executable, "-m", "workbench.cli", *args]


def _finish(process: subprocess.Popen, started: float) -> dict:
    """Wait for ``process``: its exit code, wall and CPU seconds, peak memory (MB), with the
    children it waited for."""
    _, status, usage = os.wait4(process.pid, 0)
    process.returncode = os.waitstatus_to_exitcode(status)
    return {"exit_code": process.returncode, "wall_s": round(time.perf_counter() - started, 2),
            "cpu_s": round(usage.ru_utime + usage.ru_stime, 2), "peak_rss_mb": round(usage.ru_maxrss / 1024, 1)}


def _run(cache: Path, *args: str) -> tuple[dict, str]:
    started = time.perf_counter()
    process = subprocess.Popen(_command(*args), env=_environment(cache), stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True)
    out = process.stdout.read()
    process.stdout.close()
    return _finish(process, started), out


def measure_prepare(cache: Path) -> dict:
    figures, out = _run(cache, "prepare", "--json")
    figures["steps"] = json.loads(out)["steps"] if figures["exit_code"] == 0 else []
    return figures


def measure_plan(cache: Path) -> dict:
    figures, out = _run(cache, "plan", SCENE, "--json")
    if figures["exit_code"] in (0, 2, 3):
        result = json.loads(out)
        figures.update(status=result["status"], planning_time_s=round(result["planning_time_s"], 4))
    return figures


def measure_serve(cache: Path, data_dir: Path) -> dict:
    """Start ``workbench serve`` and follow it (see the module docstring); then stop it."""
    port, gui_port = _free_port(), _free_port()
    api, gui = f"http://127.0.0.1:{port}", f"http://127.0.0.1:{gui_port}"
    started = time.perf_counter()
    process = subprocess.Popen(
        _command("serve", "--port", str(port), "--gui-port", str(gui_port), "--data-dir", str(data_dir),
                 "--scene", SCENE, "--jobs", "1", "--log-level", "warning"),
        env=_environment(cache), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    seen: dict[str, float] = {}
    job = status = None
    with httpx.Client(timeout=2.0) as http:
        try:
            while time.perf_counter() - started < SERVE_TIMEOUT_S and "job_done_s" not in seen:
                if process.poll() is not None:
                    break
                now = time.perf_counter() - started
                try:
                    health = http.get(f"{api}/api/health").json()
                except (httpx.HTTPError, ValueError):
                    time.sleep(0.05)
                    continue
                seen.setdefault("health_s", now)
                if job is None:
                    job = http.post(f"{api}/api/jobs", json={"kind": "plan", "scene": SCENE}).json()["id"]
                if "gui_page_s" not in seen:
                    try:
                        if http.get(f"{gui}/").status_code == 200:
                            seen["gui_page_s"] = now
                    except httpx.HTTPError:
                        pass
                preparation = health["engine"]["preparation"] or {}
                if preparation.get("state") != "preparing":
                    seen.setdefault("prepared_s", now)
                if health["gui"]["ready"]:
                    seen.setdefault("gui_ready_s", now)
                if health["engine"]["workers_ready"]:
                    seen.setdefault("worker_ready_s", now)
                record = http.get(f"{api}/api/jobs/{job}").json()
                if record["state"] in ("succeeded", "failed", "cancelled", "interrupted"):
                    seen["job_done_s"] = now
                    status = http.get(f"{api}/api/jobs/{job}/result").json().get("status")
                time.sleep(0.05)
            figures = {key: round(value, 2) for key, value in seen.items()}
            figures["first_job_status"] = status
            if "job_done_s" in seen and "prepared_s" in seen:
                figures["job_after_prepared_s"] = round(seen["job_done_s"] - seen["prepared_s"], 2)
            if status is not None:
                second = time.perf_counter()
                next_job = http.post(f"{api}/api/jobs", json={"kind": "plan", "scene": SCENE}).json()["id"]
                while http.get(f"{api}/api/jobs/{next_job}").json()["state"] in ("queued", "running"):
                    time.sleep(0.01)
                figures["next_job_s"] = round(time.perf_counter() - second, 3)
        finally:
            process.terminate()
    figures.update(_finish(process, started))
    return figures


def _median(runs: list[dict]) -> dict:
    numbers = {key for run in runs for key, value in run.items() if isinstance(value, (int, float))}
    merged = {key: round(statistics.median(run[key] for run in runs if key in run), 3) for key in numbers}
    merged.update({key: value for key, value in runs[-1].items() if not isinstance(value, (int, float))})
    merged["runs"] = len(runs)
    return merged


def run_startup_benchmark(runs: int = 3, progress=None) -> dict:
    """Cold prepare, plan and serve, then ``runs`` warm plans and serves (medians)."""
    say = progress or (lambda text: None)
    with tempfile.TemporaryDirectory(prefix="workbench-startup-") as folder:
        root = Path(folder)
        say("cold: workbench prepare")
        prepare = measure_prepare(root / "prepare")
        say("cold: workbench plan")
        plan_cold = measure_plan(root / "plan")
        say("cold: workbench serve")
        serve_cold = measure_serve(root / "serve", root / "data-cold")
        plans, serves = [], []
        for run in range(runs):
            say(f"warm: workbench plan and serve ({run + 1} of {runs})")
            plans.append(measure_plan(root / "plan"))
            serves.append(measure_serve(root / "serve", root / f"data-{run}"))
    return {"scene": SCENE, "machine": f"{os.cpu_count()} cores", "prepare": prepare,
            "plan": {"cold": plan_cold, "warm": _median(plans)},
            "serve": {"cold": serve_cold, "warm": _median(serves)}}


def format_report(report: dict) -> str:
    prepare = report["prepare"]
    lines = [f"start-up benchmark ({report['machine']}), each in a new process with an empty compile cache",
             "",
             (f"prepare everything: {prepare['cpu_s']:.1f} CPU-s, {prepare['wall_s']:.1f} s wall, "
              f"peak {prepare['peak_rss_mb']:.0f} MB"),
             f"  {'step':<20} {'CPU s':>7} {'wall s':>7} {'compiled':>9}"]
    for step in prepare["steps"]:
        lines.append(f"  {step['name']:<20} {step['cpu_s']:>7.2f} {step['wall_s']:>7.2f} {step['compiled']:>9}")
    lines.append("")
    lines.append(f"{'workbench plan ' + report['scene']:<34} {'cold':>10} {'warm':>10}")
    for key, label in (("wall_s", "wall s"), ("cpu_s", "CPU s"), ("peak_rss_mb", "peak MB"),
                       ("status", "status"), ("planning_time_s", "planning time s")):
        cold, warm = report["plan"]["cold"].get(key, "-"), report["plan"]["warm"].get(key, "-")
        lines.append(f"  {label:<32} {cold!s:>10} {warm!s:>10}")
    lines.append("")
    lines.append(f"{'workbench serve (seconds from start)':<34} {'cold':>10} {'warm':>10}")
    for key, label in (("health_s", "/api/health answers"), ("gui_page_s", "GUI serves the scene"),
                       ("prepared_s", "kernels prepared"), ("gui_ready_s", "GUI panels open"),
                       ("worker_ready_s", "a worker ready"), ("job_done_s", "first plan job done"),
                       ("job_after_prepared_s", "  ... after preparation ended"),
                       ("first_job_status", "  its status"), ("next_job_s", "next plan job (latency)"),
                       ("cpu_s", "CPU s (with its processes)"), ("peak_rss_mb", "peak MB (one process)")):
        cold, warm = report["serve"]["cold"].get(key, "-"), report["serve"]["warm"].get(key, "-")
        lines.append(f"  {label:<32} {cold!s:>10} {warm!s:>10}")
    return "\n".join(lines)
