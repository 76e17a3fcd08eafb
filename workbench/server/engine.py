"""Jobs: the one place that runs work, off the request path, for the API, the GUI and the CLI.

A job has a kind (``plan``, ``bench``, ``analyse``: :data:`JOB_KINDS`), validated parameters,
usually a scene, and a state::

    queued -> running -> succeeded | failed | cancelled
    queued | running -> interrupted      (the server stopped first)

While it runs it appends events (``state``, ``progress``, ``growth``: the planner's new
vertices and edges since the last batch), numbered from 0 per job so that a reader can resume
after any index; at the end it has a result (JSON), artefacts (files) or an error message.
Everything is persisted by :class:`workbench.server.store.Store`.

Jobs run in long-lived worker processes (``spawn`` start method; each keeps the worlds of
recent scenes, so a second job on a scene skips loading it): at most ``max_concurrent_jobs``
at once (default: one per core), at most ``max_queued_jobs`` waiting (then
:class:`QueueFullError`). Each worker talks to the server through its own pipes and a
lock-free shared cancel flag, so a worker that has to be killed (a kind that cannot stop by
itself, or one that hangs) corrupts nothing shared; it is replaced. A pump thread in the
server process moves the workers' messages into the store. Cancelling a plan job sets the
flag its planner's termination condition polls every iteration, which stops it within
milliseconds. A job that raises is ``failed`` with the error; the worker lives on. Workers
run at the lowest CPU priority by default (niceness 19): planning gets whatever CPU time the
API and GUI leave, so they stay responsive while jobs compute.

Example::

    engine = Engine(Store(data_dir)).start()
    job = engine.submit("plan", {"time_limit": 1.0}, scene="kr16_cell_pillar")
    done = engine.wait(job["id"], timeout=10)
    print(done["state"], engine.result(job["id"])["status"])
    engine.stop()

A kind is a :class:`JobKind`: a runner ``run(context: JobContext) -> dict`` (importable at
module level: workers receive it by reference), a pydantic model of its parameters (unknown
parameters are rejected) and an optional ``check(params, scene)`` run at submission.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import logging
import math
import multiprocessing
import multiprocessing.connection
import os
import threading
import time
import traceback
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any, Callable

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError

from workbench.scenes.schema import Scene, SceneError, parse_scene
from workbench.scenes.world import check_scene
from workbench.server.store import ACTIVE_STATES, FINAL_STATES, NotFoundError, Store, write_atomically

log = logging.getLogger("workbench.server.engine")

JOB_STATES = ("queued", "running", "succeeded", "failed", "cancelled", "interrupted")
DEFAULT_SCENE = "kr16_cell_pillar"
WARMUP_TIME_LIMIT = 0.2  # seconds: one unrecorded plan per worker loads the compiled kernels


# ---------------------------------------------------------------------- errors
class JobError(Exception):
    """Base of the engine's errors."""


class JobRequestError(JobError, ValueError):
    """A submission that cannot run: unknown kind, invalid parameters or scene (HTTP 422)."""


class JobStateError(JobError):
    """The job is not in a state that allows the request (HTTP 409)."""


class QueueFullError(JobError):
    """Too many jobs are waiting (HTTP 503: retry later)."""


# ---------------------------------------------------------------------- kinds
@dataclass(frozen=True)
class JobKind:
    """A kind of job: how to run it and which parameters it takes."""

    name: str
    run: Callable[["JobContext"], dict]
    params: type[BaseModel]
    check: Callable[[BaseModel, Scene | None], None] | None = None
    needs_scene: bool = True
    cooperative_cancel: bool = True  # False: cancelling kills and replaces the worker
    description: str = ""


JOB_KINDS: dict[str, JobKind] = {}


def register_kind(kind: JobKind) -> JobKind:
    JOB_KINDS[kind.name] = kind
    return kind


class _Params(BaseModel):
    model_config = ConfigDict(extra="forbid")


# ---------------------------------------------------------------------- the worker's side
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

    def __init__(self, job_id: str, params: dict, scene: Scene | None, cancel: CancelFlag, artefact_dir: Path,
                 send: Callable[[tuple], None], worlds: "_WorldCache"):
        self.job_id = job_id
        self.params = params
        self.scene = scene
        self.cancel = cancel
        self.artefact_dir = artefact_dir
        self._send = send
        self._worlds = worlds
        self.last_progress: dict = {}

    @property
    def cancelled(self) -> bool:
        return self.cancel.is_set()

    def world(self):
        """The scene's :class:`~workbench.scenes.world.World`, built once per worker and scene."""
        if self.scene is None:
            raise JobRequestError("this job has no scene")
        return self._worlds.get(self.scene)

    def progress(self, fraction: float | None = None, **counters) -> None:
        """Report progress: ``fraction`` in [0, 1] (``None``: unknown) and counters such as
        ``nodes`` or ``checks``."""
        data = {"fraction": None if fraction is None else round(min(max(float(fraction), 0.0), 1.0), 4), **counters}
        self.last_progress = data
        self._send(("progress", self.job_id, _to_json(data)))

    def emit(self, event_type: str, data: Any) -> None:
        """Append an event of any JSON-able data (readers see it in order)."""
        self._send(("event", self.job_id, event_type, _to_json(data)))

    def artefact_path(self, name: str) -> Path:
        self.artefact_dir.mkdir(parents=True, exist_ok=True)
        return self.artefact_dir / name

    def add_artefact(self, name: str, media_type: str = "application/octet-stream") -> None:
        """Register a file that was written (atomically) to :meth:`artefact_path`."""
        self._send(("artefact", self.job_id, name, media_type))

    def write_artefact(self, name: str, data: str | bytes, media_type: str = "application/octet-stream") -> Path:
        path = self.artefact_path(name)
        write_atomically(path, data)
        self.add_artefact(name, media_type)
        return path


class _WorldCache:
    """The worlds of the last few scenes a worker planned in (building one takes ~0.2 s)."""

    def __init__(self, size: int = 4):
        self.size = size
        self._worlds: collections.OrderedDict[str, Any] = collections.OrderedDict()

    def get(self, scene: Scene):
        from workbench.scenes.world import build_world

        key = json.dumps(scene.model_dump(mode="json", exclude_none=True), sort_keys=True) + str(scene.folder)
        if key in self._worlds:
            self._worlds.move_to_end(key)
            return self._worlds[key]
        world = build_world(scene)
        self._worlds[key] = world
        while len(self._worlds) > self.size:
            self._worlds.popitem(last=False)
        return world


def _worker_main(slot: int, tasks, messages, cancel: CancelFlag, warmup_scene: str | None, niceness: int) -> None:
    """A worker process: warm up, then run the tasks it is sent until it gets ``None``."""
    if niceness:
        try:
            os.nice(niceness)  # the API process must stay responsive while jobs compute
        except OSError:
            pass
    worlds = _WorldCache()

    def send(message: tuple) -> None:
        messages.send(message)

    if warmup_scene:
        try:
            import workbench
            from workbench.scenes.files import load_scene

            scene = load_scene(warmup_scene)
            workbench.plan(scene, time_limit=WARMUP_TIME_LIMIT, world=worlds.get(scene))
        except Exception:  # a broken warm-up scene must not stop the worker
            log.exception("worker warm-up failed")
    send(("ready", slot, os.getpid()))
    while True:
        try:
            task = tasks.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        job_id, run, params, scene_data, artefact_dir = task
        state, result_text, error = "succeeded", None, None
        context = None
        try:
            scene = None if scene_data is None else parse_scene(scene_data, source=f"of job {job_id}")
            context = JobContext(job_id, params, scene, cancel, Path(artefact_dir), send, worlds)
            result = run(context)
            result_text = json.dumps(_to_json(result if result is not None else {}), allow_nan=False)
            if cancel.is_set():
                state = "cancelled"
            elif context.last_progress.get("fraction") != 1.0:
                context.progress(1.0, **{k: v for k, v in context.last_progress.items() if k != "fraction"})
        except Exception as failure:
            state = "cancelled" if cancel.is_set() else "failed"
            error = f"{type(failure).__name__}: {failure}" if not isinstance(failure, (SceneError, JobError)) \
                else str(failure)
            log.debug("job %s failed:\n%s", job_id, traceback.format_exc())
        send(("finished", slot, job_id, state, result_text, error))


def _to_json(value):
    """Numbers, strings, lists and dicts only (numpy arrays and scalars converted; NaN and
    infinities become None, which JSON cannot carry)."""
    if isinstance(value, dict):
        return {str(k): _to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return _to_json(value.tolist())
    if isinstance(value, np.generic):
        return _to_json(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Enum):
        return value.value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _to_json(dataclasses.asdict(value))
    if isinstance(value, Path):
        return str(value)
    return value


# ---------------------------------------------------------------------- validation
def _format_params_error(kind: str, error: ValidationError) -> str:
    parts = []
    for item in error.errors():
        where = ".".join(str(p) for p in item["loc"])
        message = item["msg"].removeprefix("Value error, ")
        parts.append(f"params.{where}: {message}" if where else f"params: {message}")
    return f"invalid parameters for a {kind} job: " + "; ".join(parts)


# ---------------------------------------------------------------------- the engine
@dataclass
class _Slot:
    index: int
    process: Any
    tasks: Any  # Connection: server -> worker
    messages: Any  # Connection: worker -> server
    cancel: CancelFlag
    ready: bool = False
    job_id: str | None = None
    kind: JobKind | None = None
    cancel_requested: float | None = None
    retired: bool = False


class Engine:
    """Runs jobs in worker processes and records everything in a :class:`Store`."""

    def __init__(self, store: Store, max_concurrent_jobs: int | None = None, max_queued_jobs: int = 100,
                 warmup_scene: str | None = DEFAULT_SCENE, default_scene: str | None = DEFAULT_SCENE,
                 worker_niceness: int = 19, start_method: str = "spawn", cancel_grace_s: float = 1.0):
        self.store = store
        self.max_concurrent_jobs = max(1, max_concurrent_jobs or os.cpu_count() or 1)
        self.max_queued_jobs = max(0, int(max_queued_jobs))
        self.warmup_scene = warmup_scene
        self.default_scene = default_scene
        self.worker_niceness = worker_niceness
        self.cancel_grace_s = cancel_grace_s
        self._context = multiprocessing.get_context(start_method)
        self._lock = threading.RLock()
        self._changed = threading.Condition(self._lock)
        self._queue: collections.deque[str] = collections.deque()
        self._slots: list[_Slot] = []
        self._pump: threading.Thread | None = None
        self._running = False
        self._started_at: float | None = None
        self._failed_starts = 0

    # ------------------------------------------------------------------ life cycle
    def start(self) -> "Engine":
        with self._lock:
            if self._running:
                return self
            self._running = True
            self._started_at = time.time()
            self._slots = [self._spawn(i) for i in range(self.max_concurrent_jobs)]
        self._pump = threading.Thread(target=self._pump_loop, name="workbench-engine-pump", daemon=True)
        self._pump.start()
        return self

    def stop(self, timeout: float = 2.0) -> None:
        """Stop the workers; jobs still queued or running become ``interrupted``."""
        with self._lock:
            if not self._running:
                return
            self._running = False
            running = [slot.job_id for slot in self._slots if slot.job_id]
            queued = list(self._queue)
            self._queue.clear()
            for slot in self._slots:
                slot.cancel.set()
                try:
                    slot.tasks.send(None)
                except (OSError, ValueError):
                    pass
            self._changed.notify_all()
        for job_id in running + queued:
            self.store.finish_job(job_id, "interrupted", error="the server stopped while the job was "
                                  + ("running" if job_id in running else "queued"))
        if self._pump is not None:
            self._pump.join(timeout)
        deadline = time.monotonic() + timeout
        for slot in self._slots:
            slot.process.join(max(0.0, deadline - time.monotonic()))
            if slot.process.is_alive():
                slot.process.terminate()
                slot.process.join(1.0)
            self._close(slot)
        with self._changed:
            self._changed.notify_all()

    def __enter__(self) -> "Engine":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _spawn(self, index: int) -> _Slot:
        task_reader, task_writer = self._context.Pipe(duplex=False)
        message_reader, message_writer = self._context.Pipe(duplex=False)
        cancel = CancelFlag(self._context)
        process = self._context.Process(
            target=_worker_main, name=f"workbench-worker-{index}", daemon=True,
            args=(index, task_reader, message_writer, cancel, self.warmup_scene, self.worker_niceness))
        process.start()
        task_reader.close()
        message_writer.close()
        return _Slot(index, process, task_writer, message_reader, cancel)

    @staticmethod
    def _close(slot: _Slot) -> None:
        for connection in (slot.tasks, slot.messages):
            try:
                connection.close()
            except OSError:
                pass

    # ------------------------------------------------------------------ requests
    def submit(self, kind: str, params: dict | None = None, scene: str | dict | Scene | None = None) -> dict:
        """Queue a job; returns its record. ``scene``: a scene id (built-in or stored), a
        scene as data, or a :class:`Scene`; default: the engine's default scene."""
        job_kind = JOB_KINDS.get(kind)
        if job_kind is None:
            raise JobRequestError(f"kind: unknown job kind {kind!r}; known: {sorted(JOB_KINDS)}")
        params = {} if params is None else params
        if not isinstance(params, dict):
            raise JobRequestError("params: expected an object of parameters")
        known = set(job_kind.params.model_fields)
        unknown = sorted(set(params) - known)
        if unknown:
            raise JobRequestError(f"params: unknown parameter(s) {unknown} for a {kind} job; known: {sorted(known)}")
        try:
            validated = job_kind.params.model_validate(params)
        except ValidationError as error:
            raise JobRequestError(_format_params_error(kind, error)) from None
        resolved, scene_id = self._resolve_scene(scene, job_kind)
        if job_kind.check is not None:
            try:
                job_kind.check(validated, resolved)
            except SceneError as error:
                raise JobRequestError(str(error)) from None
        scene_data = None if resolved is None else resolved.model_dump(mode="json", exclude_none=True)
        with self._lock:
            if not self._running:
                raise JobStateError("the engine is not running")
            if self._slots and all(s.retired for s in self._slots):
                raise JobStateError("no worker process could start; see the server log")
            if len(self._queue) >= self.max_queued_jobs:
                raise QueueFullError(f"the job queue is full ({len(self._queue)} jobs waiting, "
                                     f"max_queued_jobs={self.max_queued_jobs}); retry when jobs have finished")
            job = self.store.create_job(kind, validated.model_dump(mode="json"), scene_data, scene_id)
            self._queue.append(job["id"])
            self._dispatch()
            self._changed.notify_all()
        return self.store.get_job(job["id"])

    def _resolve_scene(self, scene, job_kind: JobKind) -> tuple[Scene | None, str | None]:
        if scene is None:
            if not job_kind.needs_scene:
                return None, None
            if self.default_scene is None:
                raise JobRequestError(f"scene: a {job_kind.name} job needs a scene (an id or a scene object)")
            scene = self.default_scene
        if isinstance(scene, Scene):
            resolved, scene_id = scene, None
        elif isinstance(scene, str):
            try:
                resolved, scene_id = self.store.load_scene(scene), scene
            except NotFoundError:
                raise NotFoundError(f"scene {scene!r} (field 'scene') not found; scenes: "
                                    f"{[s['id'] for s in self.store.list_scenes()]}") from None
        elif isinstance(scene, dict):
            try:
                resolved, scene_id = parse_scene(scene, source="in field 'scene'"), None
            except SceneError as error:
                raise JobRequestError(str(error)) from None
        else:
            raise JobRequestError("scene: expected a scene id or a scene object")
        try:
            check_scene(resolved)
        except SceneError as error:
            raise JobRequestError(f"scene: {error}") from None
        return resolved, scene_id

    def cancel(self, job_id: str) -> dict:
        """Cancel a queued or running job; raises :class:`JobStateError` for a finished one."""
        with self._lock:
            state = self.store.job_state(job_id)
            if state in FINAL_STATES:
                raise JobStateError(f"job {job_id} has finished already ({state})")
            if job_id in self._queue:
                self._queue.remove(job_id)
                self.store.finish_job(job_id, "cancelled", error="cancelled before it started")
            else:
                slot = next((s for s in self._slots if s.job_id == job_id), None)
                if slot is not None and slot.cancel_requested is None:
                    slot.cancel.set()
                    slot.cancel_requested = time.monotonic()
                    if not slot.kind.cooperative_cancel:
                        self._replace(slot, "cancelled", "cancelled (the worker was stopped)")
            self._changed.notify_all()
        return self.store.get_job(job_id)

    def job(self, job_id: str) -> dict:
        return self.store.get_job(job_id)

    def jobs(self, limit: int = 50, offset: int = 0, state: str | None = None, kind: str | None = None) -> list[dict]:
        return self.store.list_jobs(limit, offset, state, kind)

    def result(self, job_id: str) -> dict:
        """The result of a finished job; :class:`JobStateError` while it has none."""
        state = self.store.job_state(job_id)
        if state in ACTIVE_STATES:
            raise JobStateError(f"job {job_id} is {state}; its result is there once it has finished")
        result = self.store.get_result(job_id)
        if result is None:
            error = self.store.get_job(job_id)["error"]
            raise JobStateError(f"job {job_id} is {state} and has no result" + (f": {error}" if error else ""))
        return result

    def events(self, job_id: str, after: int = -1, limit: int = 1000) -> list[dict]:
        self.store.job_state(job_id)  # NotFoundError for unknown jobs
        return self.store.events(job_id, after, limit)

    def wait(self, job_id: str, timeout: float | None = None) -> dict:
        """Block until the job has finished (or ``timeout``); returns its record."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._changed:
            while True:
                job = self.store.get_job(job_id)
                if job["state"] in FINAL_STATES:
                    return job
                remaining = None if deadline is None else deadline - time.monotonic()
                if remaining is not None and remaining <= 0:
                    return job
                self._changed.wait(0.25 if remaining is None else min(remaining, 0.25))

    def status(self) -> dict:
        with self._lock:
            return {
                "running": self._running,
                "workers": len(self._slots),
                "workers_ready": sum(1 for s in self._slots if s.ready),
                "jobs_running": sum(1 for s in self._slots if s.job_id),
                "jobs_queued": len(self._queue),
                "max_concurrent_jobs": self.max_concurrent_jobs,
                "max_queued_jobs": self.max_queued_jobs,
                "kinds": sorted(JOB_KINDS),
                "started_at": self._started_at,
            }

    # ------------------------------------------------------------------ internals
    def _dispatch(self) -> None:
        """Hand queued jobs to idle, ready workers (called with the lock held)."""
        for slot in self._slots:
            if not self._queue:
                return
            if not slot.ready or slot.job_id is not None or slot.retired:
                continue
            job_id = self._queue.popleft()
            if not self.store.set_running(job_id):
                continue
            kind_name, params, scene = self.store.job_input(job_id)
            kind = JOB_KINDS.get(kind_name)
            if kind is None:
                self.store.finish_job(job_id, "failed", error=f"job kind {kind_name!r} is no longer available")
                continue
            slot.cancel.clear()
            slot.job_id, slot.kind, slot.cancel_requested = job_id, kind, None
            try:
                slot.tasks.send((job_id, kind.run, params, scene, str(self.store.artefact_dir(job_id))))
            except (OSError, ValueError) as error:
                slot.job_id = None
                self.store.finish_job(job_id, "failed", error=f"could not start the job: {error}")

    def _replace(self, slot: _Slot, state: str, error: str) -> None:
        """Kill a worker, finish its job with ``state``, and start a fresh worker in its place
        (called with the lock held)."""
        slot.retired = True
        if slot.process.is_alive():
            slot.process.kill()
        if slot.job_id is not None:
            self.store.finish_job(slot.job_id, state, error=error)
        self._close(slot)
        if self._running:
            self._slots[self._slots.index(slot)] = self._spawn(slot.index)

    def _give_up(self, slot: _Slot, error: str) -> None:
        """Workers die before they are ready (a broken installation): fail what waits rather
        than respawning forever (called with the lock held)."""
        log.error("engine: %s", error)
        slot.retired = True
        self._close(slot)
        if slot.job_id is not None:
            self.store.finish_job(slot.job_id, "failed", error=error)
        if all(s.retired for s in self._slots):
            while self._queue:
                self.store.finish_job(self._queue.popleft(), "failed", error=error)

    def _pump_loop(self) -> None:
        while True:
            with self._lock:
                if not self._running:
                    return
                connections = {slot.messages: slot for slot in self._slots if not slot.retired}
            try:
                ready = multiprocessing.connection.wait(list(connections), timeout=0.1)
            except (OSError, ValueError):
                ready = []
            for connection in ready:
                slot = connections[connection]
                try:
                    while connection.poll():
                        self._handle(slot, connection.recv())
                except (EOFError, OSError, ValueError):
                    pass  # the worker died; _check_workers notices
                except Exception:
                    log.exception("engine pump: a message could not be handled")
            self._check_workers()

    def _handle(self, slot: _Slot, message: tuple) -> None:
        kind = message[0]
        store = self.store
        if kind == "progress":
            _, job_id, data = message
            store.add_event(job_id, "progress", data, progress=data, running_only=True)
        elif kind == "event":
            _, job_id, event_type, data = message
            store.add_event(job_id, event_type, data, running_only=True)
        elif kind == "artefact":
            _, job_id, name, media_type = message
            store.add_artefact(job_id, name, media_type)
        elif kind == "finished":
            _, _, job_id, state, result_text, error = message
            store.finish_job(job_id, state, result_text, error)
            with self._lock:
                if slot.job_id == job_id:
                    slot.job_id, slot.kind, slot.cancel_requested = None, None, None
                self._dispatch()
        elif kind == "ready":
            with self._lock:
                slot.ready = True
                self._dispatch()
        with self._changed:
            self._changed.notify_all()

    def _check_workers(self) -> None:
        """Replace dead workers; kill those that ignore a cancel for ``cancel_grace_s``."""
        with self._lock:
            if not self._running:
                return
            for slot in list(self._slots):
                if slot.retired:
                    continue
                if slot.process.exitcode is not None:
                    if not slot.ready:
                        self._failed_starts += 1
                    if self._failed_starts >= 3:
                        self._give_up(slot, f"worker processes cannot start (exit code {slot.process.exitcode}); "
                                            "see the server log")
                        continue
                    state = "cancelled" if slot.cancel_requested is not None else "failed"
                    self._replace(slot, state, f"the worker process exited unexpectedly (exit code {slot.process.exitcode})")
                    self._dispatch()
                elif slot.cancel_requested is not None and time.monotonic() - slot.cancel_requested > self.cancel_grace_s:
                    self._replace(slot, "cancelled", f"cancelled (the job did not stop within {self.cancel_grace_s:g} s; "
                                                     "its worker was stopped)")
                    self._dispatch()


# the built-in kinds register themselves with this module's registry
import workbench.server.kinds  # noqa: E402, F401
