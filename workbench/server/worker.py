"""The worker processes' side of the engine: a loop that runs the jobs it is sent, and the
:class:`JobContext` a job kind's runner reports through.

A worker is a long-lived ``spawn``-ed process that keeps the worlds of recent scenes (a second
job on a scene skips building it). It talks to the server through its own two pipes and a
lock-free shared cancel flag, so killing it corrupts nothing shared. It watches its parent and
exits when the server is gone (also after ``kill -9`` of the server, which runs no clean-up),
and it runs each job under an address-space budget: a job that outgrows it fails with a
message saying so, and the worker lives on.
"""

from __future__ import annotations

import collections
import dataclasses
import gc
import json
import logging
import math
import os
import resource
import threading
import time
import traceback
from collections.abc import Callable
from enum import Enum
from pathlib import Path
from typing import Any, Self

import numpy as np

from workbench.paths import atomic_write
from workbench.scenes.schema import SceneError, parse_scene
from workbench.server.jobs import JobError, JobState

log = logging.getLogger("workbench.server.worker")

WARMUP_TIME_LIMIT = 0.2  # seconds: one unrecorded plan per worker builds its first world
PARENT_CHECK_S = 0.25  # how often a worker checks that its server still runs


class CancelFlag:
    """A cancel flag shared with one worker: a lock-free shared byte, so that killing the
    worker can never leave a lock held (``multiprocessing.Event`` takes one on every read).
    Has ``is_set``/``set``/``clear`` like an Event, so ``Termination.cancelled_by`` takes it."""

    def __init__(self, context):
        self._value = context.RawValue("b", 0)

    def is_set(self) -> bool:
        return bool(self._value.value)

    def set(self) -> None:
        self._value.value = 1

    def clear(self) -> None:
        self._value.value = 0


class JobContext:
    """What a runner gets: its parameters and scene, the cancel flag, and ways to report."""

    def __init__(self, job_id: str, params: dict, scene, cancel: CancelFlag, artefact_dir: Path,
                 send: Callable[[tuple], None], worlds: WorldCache):
        self.job_id = job_id
        self.params = params
        self.scene = scene
        self.cancel = cancel
        self.artefact_dir = artefact_dir
        self._send = send
        self._send_lock = threading.Lock()  # runners may report from a second thread (a timer)
        self._worlds = worlds
        self.last_progress: dict = {}

    @property
    def cancelled(self) -> bool:
        return self.cancel.is_set()

    def world(self):
        """The scene's :class:`~workbench.scenes.world.World`, built once per worker and scene."""
        if self.scene is None:
            raise JobError("this job has no scene")
        return self._worlds.get(self.scene)

    def progress(self, fraction: float | None = None, **counters) -> None:
        """Report progress: ``fraction`` in [0, 1] (``None``: unknown) and counters such as
        ``nodes`` or ``checks``. A cancelled job never reports all of its work done."""
        if fraction is not None:
            fraction = round(min(max(float(fraction), 0.0), 0.99 if self.cancelled else 1.0), 4)
        data = {"fraction": fraction, **counters}
        self.last_progress = data
        self._post(("progress", self.job_id, to_json(data)))

    def _post(self, message: tuple) -> None:
        with self._send_lock:
            self._send(message)

    def emit(self, event_type: str, data: Any) -> None:
        """Append an event of any JSON-able data (readers see it in order)."""
        self._post(("event", self.job_id, event_type, to_json(data)))

    def input_path(self, job_id: str, name: str) -> Path:
        """An artefact of an earlier job that this job reads (checked at submission)."""
        return self.artefact_dir.parent / job_id / name

    def artefact_path(self, name: str) -> Path:
        self.artefact_dir.mkdir(parents=True, exist_ok=True)
        return self.artefact_dir / name

    def add_artefact(self, name: str, media_type: str = "application/octet-stream") -> None:
        """Register a file that was written (atomically) to :meth:`artefact_path`."""
        self._post(("artefact", self.job_id, name, media_type))

    def write_artefact(self, name: str, data: str | bytes, media_type: str = "application/octet-stream") -> Path:
        path = self.artefact_path(name)
        atomic_write(path, data)
        self.add_artefact(name, media_type)
        return path


class WorldCache:
    """The worlds of the last few scenes a worker planned in (building one takes 20-200 ms)."""

    def __init__(self, size: int = 4):
        self.size = size
        self._worlds: collections.OrderedDict[str, Any] = collections.OrderedDict()

    def get(self, scene):
        """The world of ``scene``: one per world fingerprint (robot, base, resolution, padding,
        obstacles; :func:`~workbench.scenes.world.world_fingerprint`), so that jobs on a scene
        with another start, goal or planner share it."""
        from workbench.scenes.world import build_world, world_fingerprint

        key = world_fingerprint(scene)
        if key in self._worlds:
            self._worlds.move_to_end(key)
            world = self._worlds[key]
            return world if world.scene is scene else dataclasses.replace(world, scene=scene)
        world = build_world(scene)
        self._worlds[key] = world
        while len(self._worlds) > self.size:
            self._worlds.popitem(last=False)
        return world


def to_json(value):
    """Numbers, strings, lists and dicts only (numpy arrays and scalars converted; NaN and
    infinities become None, which JSON cannot carry)."""
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_json(value.tolist())
    if isinstance(value, np.generic):
        return to_json(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Enum):
        return value.value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return to_json(dataclasses.asdict(value))
    if isinstance(value, Path):
        return str(value)
    return value


# ---------------------------------------------------------------------- the process
def _watch_parent(parent_pid: int) -> None:
    """Exit once the server is gone. (Not ``PR_SET_PDEATHSIG``: that fires when the *thread*
    that started the worker ends, and the engine replaces workers from short-lived threads.)"""
    while True:
        time.sleep(PARENT_CHECK_S)
        if os.getppid() != parent_pid:
            os._exit(0)


class MemoryBudget:
    """The address space one job may add to its worker (``RLIMIT_AS``, soft limit only, so
    the worker can lift it again for the next job). 0 MiB: no budget."""

    def __init__(self, megabytes: int):
        self.bytes = int(megabytes) << 20

    @staticmethod
    def _address_space() -> int:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")

    def __enter__(self) -> Self:
        if self.bytes:
            hard = resource.getrlimit(resource.RLIMIT_AS)[1]
            soft = self._address_space() + self.bytes
            resource.setrlimit(resource.RLIMIT_AS, (soft if hard == resource.RLIM_INFINITY else min(soft, hard), hard))
        return self

    def __exit__(self, *exc) -> None:
        if self.bytes:
            hard = resource.getrlimit(resource.RLIMIT_AS)[1]
            resource.setrlimit(resource.RLIMIT_AS, (hard, hard))

    def message(self) -> str:
        return (f"the job exceeded its memory budget of {self.bytes >> 20} MiB (limit max_job_memory_mb); "
                "ask for less work (a coarser resolution, fewer samples or runs)")


def _warm_up(scene_name: str, worlds: WorldCache) -> None:
    """One unrecorded plan: the default scene's world is built before the first job arrives."""
    try:
        import workbench
        from workbench.scenes.files import load_scene

        scene = load_scene(scene_name)
        workbench.plan(scene, time_limit=WARMUP_TIME_LIMIT, world=worlds.get(scene))
    except Exception:  # a broken warm-up scene must not stop the worker
        log.exception("worker warm-up failed")


def _error_message(failure: BaseException) -> str:
    if isinstance(failure, (SceneError, JobError)):
        return str(failure)
    if isinstance(failure, OSError) and failure.strerror:  # without the file name: no server paths
        return f"{type(failure).__name__}: {failure.strerror}"
    return f"{type(failure).__name__}: {failure}"


def _cancelled_result(result: dict) -> dict | None:
    """What a cancelled job keeps of its result: nothing if the result claims another outcome
    (a path found just as the cancel came): a cancelled job never reports a success."""
    status = result.get("status")
    return result if status is None or status == "cancelled" else None


def worker_main(slot: int, tasks, messages, cancel: CancelFlag, warmup_scene: str | None, niceness: int,
                memory_mb: int, parent_pid: int) -> None:
    """A worker process: wait for the server's word that the compiled kernels are prepared,
    load them and warm up, then run the tasks it is sent until it gets ``None``."""
    threading.Thread(target=_watch_parent, args=(parent_pid,), name="parent-watch", daemon=True).start()
    if niceness:
        try:
            os.nice(niceness)  # the API process must stay responsive while jobs compute
        except OSError:
            pass
    worlds = WorldCache()
    budget = MemoryBudget(memory_mb)
    import workbench

    workbench.import_kernels()    # the geometry stack, while the kernels are being prepared
    while True:                   # ("prepared", steps): their kernels are in the cache; (.., None): all are
        try:
            message = tasks.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        if message[1] is None:
            break
        workbench.prepare(message[1])
    workbench.prepare()           # the rest (it compiles only what a failed preparation left)
    if warmup_scene:
        _warm_up(warmup_scene, worlds)
    # What is loaded by now (modules, kernels, the warm world) lives as long as the worker: out
    # of the collector's reach, a full collection walks only what jobs make (3 ms instead of
    # about 100 ms of CPU, a pause that would delay a cancel; docs/architecture.md)
    gc.freeze()
    messages.send(("ready", slot, os.getpid()))
    while True:
        try:
            task = tasks.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        job_id, run, params, scene_data, scene_folder, artefact_dir = task
        state, result_text, error = JobState.SUCCEEDED, None, None
        try:
            scene = None if scene_data is None else parse_scene(scene_data, source=f"of job {job_id}",
                                                                folder=Path(scene_folder))
            context = JobContext(job_id, params, scene, cancel, Path(artefact_dir), messages.send, worlds)
            with budget:
                result = to_json(run(context) or {})
            if cancel.is_set():
                state, result = JobState.CANCELLED, _cancelled_result(result)
                error = None if result is not None else "cancelled as the job finished; its result was discarded"
            elif context.last_progress.get("fraction") != 1.0:
                context.progress(1.0, **{k: v for k, v in context.last_progress.items() if k != "fraction"})
            result_text = None if result is None else json.dumps(result, allow_nan=False)
        except MemoryError:
            worlds = WorldCache()  # what the job built may be half made
            state, error = JobState.FAILED, budget.message()
        except Exception as failure:  # noqa: BLE001 (any failure of a job is its result, never the worker's)
            state = JobState.CANCELLED if cancel.is_set() else JobState.FAILED
            error = _error_message(failure)
            log.debug("job %s failed:\n%s", job_id, traceback.format_exc())
        messages.send(("finished", slot, job_id, str(state), result_text, error))
