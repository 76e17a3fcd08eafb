"""A bounded load test of the REST API (``workbench bench load``), on loopback only.

Starts ``workbench serve`` in a subprocess on a free port with a temporary data directory,
then ``clients`` concurrent HTTP clients submit ``jobs`` small plan jobs between them
(kr16_cell_pillar, seeds 0, 1, ..., short time limits) and poll each until it ends, while
``readers`` event-stream readers follow jobs' server-sent events to their end. Checks: no
request failed, every job finished with a result, every stream was complete (indices 0..n-1
ending in a final ``state`` event). Reports latency percentiles of ``GET /api/jobs/{id}``
measured while planning runs (target: p95 <= 50 ms), and stops the server.

With ``users`` the server is a lab server (docs/security.md#users): that many planners, each
client a user's (in turn), every request with that user's token; afterwards each user asks for
another user's job (which must be "not found") and lists the jobs (which must all be theirs):
the cross-user leaks. ``backend="ray"`` runs the jobs on a local Ray instance of ``workers``
CPUs (``workbench serve --backend ray``).
"""

from __future__ import annotations

import asyncio
import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import httpx

from workbench.server.api.sse import EventParser

SCENE = "kr16_cell_pillar"
P95_TARGET_S = 0.050
FINAL_STATES = {"succeeded", "failed", "cancelled", "interrupted"}


def free_port(host: str = "127.0.0.1") -> int:
    with socket.socket() as probe:
        probe.bind((host, 0))
        return probe.getsockname()[1]


def start_server(data_dir: Path, port: int, jobs: int | None = None, ready_timeout: float = 90.0,
                 extra_env: dict | None = None, backend: str = "processes") -> tuple[subprocess.Popen, str]:
    """``workbench serve`` on 127.0.0.1:port; returns (process, base URL) once every worker is ready."""
    command = [sys.executable, "-m", "workbench.cli", "serve", "--host", "127.0.0.1", "--port", str(port),
               "--data-dir", str(data_dir), "--gui-port", str(free_port()), "--log-level", "warning",
               "--backend", backend]
    if jobs:
        command += ["--jobs", str(jobs)]
    env = {**os.environ, **(extra_env or {})}
    with open(data_dir / "server.log", "ab") as log:  # the server writes to its own copy of the file
        process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env)
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + ready_timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"the server exited with code {process.returncode}; see {data_dir / 'server.log'}")
        try:
            engine = httpx.get(f"{base}/api/health", timeout=1.0).json()["engine"]
            if engine["workers_ready"] == engine["workers"]:
                return process, base
        except (httpx.HTTPError, KeyError, ValueError):
            pass
        time.sleep(0.1)
    stop_server(process)
    raise RuntimeError(f"the server was not ready within {ready_timeout:g} s")


def stop_server(process: subprocess.Popen, timeout: float = 15.0) -> None:
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(5)


def _percentile(values: list[float], q: float) -> float | None:
    if not values:
        return None
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, round(q * (len(ordered) - 1))))]


async def _load(base: str, jobs: int, clients: int, readers: int, time_limit: float, seed: int,
                poll_interval: float, deadline: float, tokens: list[str] | None = None,
                admin: str | None = None) -> dict:
    pending: asyncio.Queue[int] = asyncio.Queue()
    for i in range(jobs):
        pending.put_nowait(i)
    submitted: dict[int, str] = {}
    owner_of: dict[str, int] = {}             # job -> the user (index of tokens) who submitted it
    finished: dict[str, dict] = {}
    latencies: list[float] = []
    errors: list[str] = []
    rejected = [0]
    to_follow: asyncio.Queue[str | None] = asyncio.Queue()
    streams: list[dict] = []
    limits = httpx.Limits(max_connections=clients + readers + 4, max_keepalive_connections=clients + readers + 4)
    async with httpx.AsyncClient(base_url=base, timeout=30.0, limits=limits) as http:

        def as_user(user: int | None) -> dict:
            return {} if user is None else {"Authorization": f"Bearer {tokens[user]}"}

        async def client(user: int | None) -> None:
            headers = as_user(user)
            while not pending.empty() and time.monotonic() < deadline:
                index = pending.get_nowait()
                body = {"kind": "plan", "scene": SCENE, "params": {"seed": seed + index, "time_limit": time_limit,
                                                                   "growth_interval": 0.05}}
                while True:
                    response = await http.post("/api/jobs", json=body, headers=headers)
                    if response.status_code != 503:
                        break
                    rejected[0] += 1
                    await asyncio.sleep(0.2)
                if response.status_code != 202:
                    errors.append(f"POST /api/jobs -> {response.status_code}: {response.text[:200]}")
                    continue
                job_id = response.json()["id"]
                submitted[index] = job_id
                owner_of[job_id] = user
                if index % max(1, jobs // (4 * max(readers, 1))) == 0:
                    to_follow.put_nowait(job_id)
                while time.monotonic() < deadline:
                    started = time.perf_counter()
                    response = await http.get(f"/api/jobs/{job_id}", headers=headers)
                    elapsed = time.perf_counter() - started
                    if response.status_code != 200:
                        errors.append(f"GET /api/jobs/{job_id} -> {response.status_code}")
                        break
                    job = response.json()
                    if job["state"] in FINAL_STATES:
                        finished[job_id] = job
                        break
                    latencies.append(elapsed)  # measured while this job is queued or planning
                    await asyncio.sleep(poll_interval)

        async def reader() -> None:
            while True:
                job_id = await to_follow.get()
                if job_id is None:
                    return
                indices, last = [], None
                try:
                    async with http.stream("GET", f"/api/jobs/{job_id}/events", timeout=60.0,
                                           headers=as_user(owner_of.get(job_id))) as response:
                        if response.status_code != 200:
                            errors.append(f"GET /api/jobs/{job_id}/events -> {response.status_code}")
                            continue
                        parser = EventParser()
                        async for line in response.aiter_lines():
                            event = parser.feed(line)
                            if event is not None:
                                indices.append(event["id"])
                                last = event
                except httpx.HTTPError as error:
                    errors.append(f"event stream of {job_id}: {type(error).__name__}: {error}")
                    continue
                complete = (indices == list(range(len(indices))) and last is not None and last.get("event") == "state"
                            and last["data"].get("state") in FINAL_STATES)
                if not complete:
                    errors.append(f"event stream of {job_id} incomplete: indices {indices[:5]}..{indices[-3:]}, "
                                  f"last {last and last.get('event')}")
                streams.append({"job": job_id, "events": len(indices),
                                "growth": None if last is None else last["data"].get("state")})

        started = time.perf_counter()
        reader_tasks = [asyncio.create_task(reader()) for _ in range(readers)]
        await asyncio.gather(*(client(None if not tokens else n % len(tokens)) for n in range(clients)))
        for _ in reader_tasks:
            to_follow.put_nowait(None)
        await asyncio.gather(*reader_tasks)
        duration = time.perf_counter() - started

        lost = []
        statuses: Counter[str] = Counter()
        for index in range(jobs):
            job_id = submitted.get(index)
            if job_id is None:
                lost.append(f"job {index} was never submitted")
                continue
            response = await http.get(f"/api/jobs/{job_id}/result", headers=as_user(owner_of[job_id]))
            if response.status_code != 200:
                lost.append(f"job {job_id}: result -> {response.status_code} {response.text[:120]}")
                continue
            statuses[response.json()["status"]] += 1
        admin_headers = {} if admin is None else {"Authorization": f"Bearer {admin}"}
        listed = (await http.get("/api/jobs", params={"limit": 500}, headers=admin_headers)).json()["count"]
        leaks = []
        for user in range(len(tokens or [])):
            others = [job for job, owner in owner_of.items() if owner != user]
            for job in others[:: max(1, len(others) // 10)]:       # ten of the others' jobs, every route of them
                for path in (f"/api/jobs/{job}", f"/api/jobs/{job}/result", f"/api/jobs/{job}/events"):
                    answer = await http.get(path, headers=as_user(user))
                    if answer.status_code != 404:
                        leaks.append(f"user {user} read {path}: {answer.status_code}")
            mine = (await http.get("/api/jobs", params={"limit": 500}, headers=as_user(user))).json()["data"]
            leaks += [f"user {user} listed job {job['id']} of another" for job in mine if owner_of.get(job["id"]) != user]
    return {"leaks": leaks,"duration_s": duration, "latencies": latencies, "errors": errors, "lost": lost, "rejected": rejected[0],
            "statuses": dict(statuses), "states": dict(Counter(j["state"] for j in finished.values())),
            "streams": streams, "listed": listed}


def run_load_test(jobs: int = 200, clients: int = 20, readers: int = 5, time_limit: float = 0.5, seed: int = 0,
                  poll_interval: float = 0.1, workers: int | None = None, timeout: float = 300.0,
                  data_dir: str | Path | None = None, users: int = 0, backend: str = "processes",
                  progress=None) -> dict:
    """Run the load test against a fresh server; returns the report (``ok``: no errors and no
    lost results). Bounded: the server stops after ``timeout`` seconds at the latest.
    ``progress(done, total, note)`` hears of each stage."""
    stage = progress or (lambda done, total=None, note=None: None)
    stage(0, 3, "starting a server")
    temporary = tempfile.TemporaryDirectory(prefix="workbench-load-") if data_dir is None else None
    folder = Path(temporary.name if temporary else data_dir)
    folder.mkdir(parents=True, exist_ok=True)
    tokens, admin = _make_users(folder, users) if users else (None, None)
    port = free_port()
    process, base = start_server(folder, port, jobs=workers, backend=backend)
    try:
        health = httpx.get(f"{base}/api/health", timeout=5.0).json()
        stage(1, 3, f"{jobs:,} jobs from {clients} clients")
        measured = asyncio.run(_load(base, jobs, clients, readers, time_limit, seed, poll_interval,
                                     time.monotonic() + timeout, tokens, admin))
    finally:
        stage(2, 3, "stopping the server")
        stop_server(process)
        if temporary is not None:
            temporary.cleanup()
    latencies = measured.pop("latencies")
    errors, lost = measured["errors"], measured["lost"]
    p95 = _percentile(latencies, 0.95)
    report = {
        "ok": not errors and not lost and measured["listed"] == jobs and not measured["leaks"],
        "jobs": jobs, "clients": clients, "readers": readers, "time_limit_s": time_limit,
        "users": users, "backend": backend, "leaks": measured["leaks"][:20], "leak_count": len(measured["leaks"]),
        "workers": health["engine"]["workers"], "cpu_count": os.cpu_count(),
        "duration_s": round(measured["duration_s"], 3),
        "jobs_per_s": round(jobs / measured["duration_s"], 2) if measured["duration_s"] else None,
        "get_job_requests": len(latencies),
        "get_job_latency_ms": {
            "p50": _ms(_percentile(latencies, 0.5)), "p95": _ms(p95), "max": _ms(max(latencies) if latencies else None),
            "mean": _ms(statistics.fmean(latencies) if latencies else None),
        },
        "p95_target_ms": P95_TARGET_S * 1000, "p95_target_met": p95 is not None and p95 <= P95_TARGET_S,
        "rejected_submissions": measured["rejected"], "job_states": measured["states"],
        "plan_statuses": measured["statuses"], "jobs_listed": measured["listed"],
        "event_streams": len(measured["streams"]),
        "events_streamed": sum(s["events"] for s in measured["streams"]),
        "errors": errors[:20], "error_count": len(errors), "lost": lost[:20], "lost_count": len(lost),
    }
    return report


def _make_users(folder: Path, count: int) -> tuple[list[str], str]:
    """``count`` planners and an admin in the data directory's store, as an admin makes them
    (``workbench users add``): their tokens."""
    def add(names: list[str], role: str) -> list[str]:
        done = subprocess.run([sys.executable, "-m", "workbench.cli", "users", "add", *names, "--role", role,
                               "--data-dir", str(folder), "--json"], capture_output=True, text=True, check=True)
        return [entry["token"] for entry in json.loads(done.stdout)]

    return add([f"user{n}" for n in range(count)], "planner"), add(["loadadmin"], "admin")[0]


def _ms(seconds: float | None) -> float | None:
    return None if seconds is None else round(1000 * seconds, 2)


def format_load_report(report: dict) -> str:
    latency = report["get_job_latency_ms"]
    lines = [
        (f"load test: {report['jobs']} plan jobs ({report['time_limit_s']:g} s limit), {report['clients']} clients, "
         f"{report['readers']} event-stream readers, {report['workers']} workers on {report['cpu_count']} cores"),
        (f"  {report['duration_s']:.1f} s, {report['jobs_per_s']} jobs/s; states {report['job_states']}, "
         f"plan statuses {report['plan_statuses']}"),
        (f"  GET /api/jobs/{{id}} while planning: {report['get_job_requests']} requests, p50 {latency['p50']} ms, "
         f"p95 {latency['p95']} ms, max {latency['max']} ms (target p95 <= {report['p95_target_ms']:g} ms: "
         f"{'met' if report['p95_target_met'] else 'NOT met'})"),
        (f"  {report['event_streams']} event streams, {report['events_streamed']} events; "
         f"{report['rejected_submissions']} submissions refused (queue full) and retried"),
        (f"  jobs on {report['backend']}; {report['users'] or 'no'} users, cross-user leaks: {report['leak_count']}"),
        f"  errors: {report['error_count']}, lost results: {report['lost_count']} -> {'OK' if report['ok'] else 'FAILED'}",
    ]
    lines += [f"    {e}" for e in report["errors"] + report["lost"] + report["leaks"]]
    return "\n".join(lines)


if __name__ == "__main__":
    result = run_load_test()
    print(format_load_report(result))
    sys.exit(0 if result["ok"] else 1)
