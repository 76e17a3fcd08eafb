"""Helpers of the engine and API tests: test job kinds, an infeasible scene, a real uvicorn
server in a thread. (The job kinds' runners live at module level here: worker processes
import this module to run them.)"""

from __future__ import annotations

import os
import socket
import threading
import time
from typing import Self

from pydantic import Field

from workbench.scenes.files import load_scene
from workbench.server.api.sse import EventParser
from workbench.server.jobs import JobKind, KindParams
from workbench.server.worker import JobContext

SCENE = "kr16_cell_pillar"
WAIT_S = 60.0  # generous: a worker's first job loads compiled kernels (longer on a busy machine)


def blocked_scene() -> dict:
    """KR16 whose base rotation (A1) is blocked between start and goal by a vertical plate on
    the +x axis, from 0.3 m out: the shoulder housing of link 1 (out to 0.43 m, moved by A1
    alone) must cross it, and A1's limits forbid going round. No path exists, so a planner
    runs until its time limit (or a cancel)."""
    data = load_scene(SCENE).model_dump(mode="json", exclude_none=True)
    data["name"] = "kr16_blocked"
    data["start"]["A1"], data["goal"]["A1"] = -1.5, 1.3
    data["obstacles"].append({"name": "stop", "shape": "box", "size": [1.7, 0.04, 3.0], "position": [1.15, 0.0, 1.5]})
    return data


# ---------------------------------------------------------------------- test job kinds
class WaitParams(KindParams):
    seconds: float = Field(30.0, gt=0)


class CrashParams(KindParams):
    exit_code: int = 3


def run_explode(context: JobContext) -> dict:
    context.progress(0.5, stage="about to fail")
    raise RuntimeError("deliberate failure in the job")


def run_wait(context: JobContext) -> dict:
    """Wait until cancelled (cooperatively) or ``seconds`` passed."""
    started = time.perf_counter()
    while not context.cancelled and time.perf_counter() - started < context.params["seconds"]:
        context.progress((time.perf_counter() - started) / context.params["seconds"])
        time.sleep(0.01)
    return {"waited_s": time.perf_counter() - started, "cancelled": context.cancelled}


def run_stubborn(context: JobContext) -> dict:
    """Ignores the cancel flag: the engine has to stop its worker."""
    context.progress(0.0)
    time.sleep(context.params["seconds"])
    return {}


class HogParams(KindParams):
    megabytes: int = Field(2048, ge=1)


def run_hog(context: JobContext) -> dict:
    """Allocates (and touches) ``megabytes`` of memory, as a runaway planner would."""
    import numpy as np

    context.progress(0.1)
    block = np.ones(context.params["megabytes"] << 17)  # 8-byte floats
    return {"sum": float(block[::4096].sum()), "pid": os.getpid()}


def run_missing_file(context: JobContext) -> dict:
    with open("/no/such/folder/of/the/server/file.txt"):
        return {}


def run_pid(context: JobContext) -> dict:
    return {"pid": os.getpid()}


def run_crash(context: JobContext) -> dict:
    context.progress(0.1)
    os._exit(context.params["exit_code"])


TEST_KINDS = [
    JobKind("test-explode", run_explode, KindParams, needs_scene=False),
    JobKind("test-wait", run_wait, WaitParams, needs_scene=False),
    JobKind("test-stubborn", run_stubborn, WaitParams, needs_scene=False, cooperative_cancel=False),
    JobKind("test-crash", run_crash, CrashParams, needs_scene=False),
    JobKind("test-hog", run_hog, HogParams, needs_scene=False),
    JobKind("test-pid", run_pid, KindParams, needs_scene=False),
    JobKind("test-missing-file", run_missing_file, KindParams, needs_scene=False),
]


def engine_kinds() -> dict[str, JobKind]:
    """The built-in kinds and the test kinds."""
    from workbench.server.kinds import builtin_kinds

    return {**builtin_kinds(), **{kind.name: kind for kind in TEST_KINDS}}


# ---------------------------------------------------------------------- servers
def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class ThreadedServer:
    """A real uvicorn server on a free loopback port, in a thread of the test process."""

    def __init__(self, app, port: int | None = None):
        import uvicorn

        self.port = port or free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        config = uvicorn.Config(app, host="127.0.0.1", port=self.port, log_level="warning",
                                timeout_graceful_shutdown=2, lifespan="on")
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(target=self.server.run, daemon=True)

    def __enter__(self) -> Self:
        self.thread.start()
        deadline = time.monotonic() + 30
        while not self.server.started:
            if time.monotonic() > deadline or not self.thread.is_alive():
                raise RuntimeError("uvicorn did not start")
            time.sleep(0.02)
        return self

    def __exit__(self, *exc) -> None:
        self.server.should_exit = True
        self.thread.join(30)


def wait_for(predicate, timeout: float = WAIT_S, interval: float = 0.02):
    """Poll ``predicate()`` until it returns something truthy; that value."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"condition not met within {timeout:g} s")
        time.sleep(interval)


def iter_sse(lines):
    """Server-sent events from an iterator of lines, as they come: ``{"id", "event", "data"}``."""
    parser = EventParser()
    for line in lines:
        event = parser.feed(line)
        if event is not None:
            yield event


def parse_sse(lines) -> list[dict]:
    return list(iter_sse(lines))
