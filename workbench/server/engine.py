"""The engine: the one door through which the API, the 3D workbench and the CLI reach jobs,
their events and artefacts, scenes and robots.

A job has a kind (``plan``, ``bench``, ``analyse``: :mod:`workbench.server.kinds`), validated
parameters, usually a scene, and a :class:`~workbench.server.jobs.JobState`. While it runs it
appends events (``state``, ``progress``, ``growth``: the planner's new vertices and edges since
the last batch, ``result``), numbered from 0 per job so that a reader can resume after any
index; at the end it has a result (JSON), artefacts (files) or an error message. Everything is
persisted by :class:`workbench.server.store.Store`, and every event is also handed, as it is
recorded, to the callbacks registered with :meth:`Engine.subscribe`; every save or delete of a
stored scene, by this engine or another process on the same data directory, to those of
:meth:`Engine.subscribe_scenes`.

Jobs run in long-lived worker processes (:mod:`workbench.server.worker`): at most
``max_concurrent_jobs`` at once (default: one per core), at most ``max_queued_jobs`` waiting
and ``limits.max_queued_per_client`` per client (then :class:`QueueFullError`). A pump thread
in the server process moves the workers' messages into the store. Cancelling a plan job sets
the flag its planner's termination condition polls every iteration, which stops it within
milliseconds; a kind that cannot stop by itself has its worker killed and replaced. A job
that raises or outgrows its memory budget is ``failed`` with the error; the worker lives on.
Workers run at the lowest CPU priority by default (niceness 19): planning gets whatever CPU
time the API and GUI leave, so they stay responsive while jobs compute. They start at once but
wait for the compiled kernels' :class:`~workbench.server.preparation.Preparation` (a process of
its own, minutes on a machine's first run, about a second later), then load what it compiled;
a job submitted meanwhile is queued and its ``waiting`` events say what it waits for.

Example::

    engine = Engine(Store(data_dir)).start()
    job = engine.submit("plan", {"time_limit": 1.0}, scene="kr16_cell_pillar")
    done = engine.wait(job["id"], timeout=10)
    print(done["state"], engine.result(job["id"])["status"])
    engine.stop()
"""

from __future__ import annotations

import collections
import logging
import multiprocessing
import multiprocessing.connection
import os
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Self

from pydantic import ValidationError

from workbench.paths import ROBOTS_DIR, SCENES_DIR
from workbench.scenes.schema import Scene, SceneError, field_errors, parse_scene, scene_json_schema
from workbench.server.jobs import (
    FINAL_STATES,
    JobKind,
    JobRequestError,
    JobState,
    JobStateError,
    QueueFullError,
)
from workbench.server.kinds import builtin_kinds
from workbench.server.limits import Limits
from workbench.server.preparation import Preparation
from workbench.server.references import check_references
from workbench.server.store import ConflictError, NotFoundError, Store, StoreUnavailableError
from workbench.server.unrecorded import UnrecordedFinals
from workbench.server.uploads import Uploads
from workbench.server.worker import CancelFlag, worker_main

log = logging.getLogger("workbench.server.engine")

DEFAULT_SCENE = "kr16_cell_pillar"
EventCallback = Callable[[dict], None]
SceneCallback = Callable[[dict], None]
SCENE_POLL_S = 0.5  # how often stored scenes are compared while anybody listens (writes of other processes)
BACKENDS = ("processes", "ray")  # where jobs run: this machine's worker processes, or Ray actors


def _format_params_error(kind: str, error: ValidationError) -> str:
    return f"invalid parameters for a {kind} job: " + field_errors(error, prefix="params.", whole="params")


def builtin_robot_names() -> list[str]:
    if not ROBOTS_DIR.is_dir():
        return []
    return sorted(p.name for p in ROBOTS_DIR.iterdir() if (p / f"{p.name}.urdf").is_file())


@lru_cache(maxsize=16)
def _describe_robot(name_or_path: str, version: int = 0) -> dict:
    """A robot's description (``version``: the uploaded file's time stamp, so a changed file is
    described again)."""
    from workbench.model.robot import Robot
    from workbench.planning.space import ConfigurationSpace

    robot = Robot.load(name_or_path)
    space = ConfigurationSpace(robot)
    return {
        "name": robot.name, "dof": robot.dof, "default_group": robot.default_group,
        "joints": [{"name": n, "lower": float(lo), "upper": float(hi), "weight": float(w)}
                   for n, lo, hi, w in zip(robot.joint_names, robot.lower, robot.upper, space.weights)],
        "groups": robot.groups, "presets": robot.presets,
        "locked_joints": {k: float(v) for k, v in robot.locked_joints.items()},
        "named_configurations": {name: dict(zip(robot.joint_names, map(float, q)))
                                 for name, q in robot.named_configurations.items()},
        "metric_unit_m": float(robot.metric_unit), "resolution": float(space.resolution),
        "diagonal": float(space.diagonal()),
    }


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
    told: tuple[str, ...] = ()   # the prepared steps this worker was told of
    released: bool = False       # told that the preparation ended


class Engine:
    """Runs jobs in worker processes and records everything in a :class:`Store`."""

    def __init__(self, store: Store, max_concurrent_jobs: int | None = None, max_queued_jobs: int = 100,
                 warmup_scene: str | None = DEFAULT_SCENE, default_scene: str | None = DEFAULT_SCENE,
                 worker_niceness: int = 19, start_method: str = "spawn", cancel_grace_s: float = 1.0,
                 kinds: Mapping[str, JobKind] | None = None, limits: Limits | None = None,
                 prepare_kernels: bool = True, backend: str = "processes", ray_address: str | None = None):
        self.store = store
        self.kinds: dict[str, JobKind] = dict(builtin_kinds() if kinds is None else kinds)
        self.limits = limits or Limits()
        self.max_concurrent_jobs = max(1, max_concurrent_jobs or os.cpu_count() or 1)
        self.max_queued_jobs = max(0, int(max_queued_jobs))
        self.warmup_scene = warmup_scene
        self.default_scene = default_scene
        self.worker_niceness = worker_niceness
        self.cancel_grace_s = cancel_grace_s
        self.uploads = Uploads(store.uploads_dir, self.limits)
        self._unrecorded = UnrecordedFinals(store)  # final states the store refused, retried
        self.scene_roots = [SCENES_DIR, ROBOTS_DIR, self.uploads.folder]
        self._scene_folders: dict[str, Path] = {}  # job -> where its scene's relative paths start
        self._context = multiprocessing.get_context(start_method)
        self._lock = threading.RLock()
        self._changed = threading.Condition(self._lock)
        self._queue: collections.deque[str] = collections.deque()
        self._queued_by: dict[str, str | None] = {}
        self._slots: list[_Slot] = []
        self._pump: threading.Thread | None = None
        self._running = False
        self._started_at: float | None = None
        self._failed_starts = 0
        self._subscribers: dict[int, tuple[EventCallback, str | None]] = {}
        self._subscribers_lock = threading.Lock()
        self._next_subscriber = 0
        self._scene_subscribers: dict[int, SceneCallback] = {}
        self._scene_stamps: dict[str, str | None] = {}  # user scene -> updated_at, as last published
        self._scene_watcher: threading.Thread | None = None
        if backend not in BACKENDS:
            raise ValueError(f"backend {backend!r}: one of {', '.join(BACKENDS)}")
        self.backend, self.ray_address = backend, ray_address
        self._ray_started = False
        self.prepare_kernels = prepare_kernels
        self.preparation: Preparation | None = None
        self._waiting_said: dict[str, str] = {}   # queued job -> the reason its last waiting event gave
        store.on_event = self._publish

    # ------------------------------------------------------------------ life cycle
    def start(self) -> Self:
        with self._lock:
            if self._running:
                return self
            if self.backend == "ray":
                from workbench.server import ray_workers

                self._ray_started = ray_workers.connect(self.ray_address, self.max_concurrent_jobs)
            self._running = True
            self._started_at = time.time()
            if self.prepare_kernels:
                self.preparation = Preparation(self._context)
                self.preparation.on_change(self._preparation_changed)
                self.preparation.start()
            self._slots = [self._spawn(i) for i in range(self.max_concurrent_jobs)]
        self._pump = threading.Thread(target=self._pump_loop, name="workbench-engine-pump", daemon=True)
        self._pump.start()
        return self

    def _preparation_changed(self, status: dict) -> None:
        with self._lock:
            if not self._running:
                return
            for slot in self._slots:
                self._release(slot)
            self._say_why_waiting()

    def _release(self, slot: _Slot) -> None:
        """Tell a worker which preparation steps are done (it loads their kernels at once) and,
        once it ended, that it did: the worker loads the rest and reports ready (called with
        the lock held)."""
        if slot.released or slot.retired:
            return
        finished = self.preparation is None or self.preparation.finished
        done = () if self.preparation is None else tuple(self.preparation.done_steps())
        try:
            if done != slot.told:
                slot.tasks.send(("prepared", done[len(slot.told):]))
                slot.told = done
            if finished:
                slot.tasks.send(("prepared", None))
                slot.released = True
        except (OSError, ValueError):
            pass  # a dead worker: _check_workers replaces it

    def _waiting_reason(self, position: int) -> str:
        """Why the job at ``position`` of the queue has not started (called with the lock held)."""
        if self.preparation is not None and not self.preparation.finished:
            return f"waiting: {self.preparation.describe()}; the job starts when it is ready"
        live = [slot for slot in self._slots if not slot.retired]
        if not any(slot.ready for slot in live):
            return "waiting: the worker processes are starting (loading the compiled kernels)"
        busy = sum(1 for slot in live if slot.job_id is not None)
        ahead = f", {position} job{'s' if position != 1 else ''} ahead in the queue" if position else ""
        return f"waiting for a free worker ({busy} of {len(live)} busy{ahead})"

    def _say_why_waiting(self) -> None:
        """A ``waiting`` event for each queued job whose reason changed (called with the lock held)."""
        for position, job_id in enumerate(self._queue):
            reason = self._waiting_reason(position)
            if self._waiting_said.get(job_id) == reason:
                continue
            self._waiting_said[job_id] = reason
            try:
                self.store.add_event(job_id, "waiting", {"reason": reason})
            except StoreUnavailableError:
                pass

    def stop(self, timeout: float = 2.0) -> None:
        """Stop the workers; jobs still queued or running become ``interrupted``."""
        with self._lock:
            if not self._running:
                return
            self._running = False
            if self.preparation is not None:
                self.preparation.stop()
            running = [slot.job_id for slot in self._slots if slot.job_id]
            queued = list(self._queue)
            self._queue.clear()
            self._queued_by.clear()
            self._waiting_said.clear()
            for slot in self._slots:
                slot.cancel.set()
                try:
                    slot.tasks.send(None)
                except (OSError, ValueError):
                    pass
            self._changed.notify_all()
        for job_id in running + queued:
            self._finish(job_id, JobState.INTERRUPTED, error="the server stopped while the job was "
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
        if self._ray_started:
            from workbench.server import ray_workers

            ray_workers.disconnect()
            self._ray_started = False
        with self._changed:
            self._changed.notify_all()

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def register_kind(self, kind: JobKind) -> None:
        self.kinds[kind.name] = kind

    def _spawn(self, index: int) -> _Slot:
        if self.backend == "ray":
            from workbench.server import ray_workers

            holder: list[_Slot] = []
            parts = ray_workers.spawn(self._context, index, self.warmup_scene, self.worker_niceness,
                                      self.limits.max_job_memory_mb, lambda: holder[0].job_id if holder else None)
            holder.append(_Slot(index, *parts))
            self._release(holder[0])
            return holder[0]
        task_reader, task_writer = self._context.Pipe(duplex=False)
        message_reader, message_writer = self._context.Pipe(duplex=False)
        cancel = CancelFlag(self._context)
        process = self._context.Process(
            target=worker_main, name=f"workbench-worker-{index}", daemon=True,
            args=(index, task_reader, message_writer, cancel, self.warmup_scene, self.worker_niceness,
                  self.limits.max_job_memory_mb, os.getpid()))
        process.start()
        task_reader.close()
        message_writer.close()
        slot = _Slot(index, process, task_writer, message_reader, cancel)
        self._release(slot)
        return slot

    @staticmethod
    def _close(slot: _Slot) -> None:
        for connection in (slot.tasks, slot.messages):
            try:
                connection.close()
            except OSError:
                pass

    # ------------------------------------------------------------------ events
    def subscribe(self, callback: EventCallback, job_id: str | None = None) -> Callable[[], None]:
        """Call ``callback(event)`` for every event recorded from now on (of one job, or of all
        jobs), in index order per job; returns the function that unsubscribes. ``event`` is
        ``{"job_id", "index", "type", "data", "progress"}`` (``progress``: the job's progress
        after a ``progress`` event, else ``None``). Callbacks run on the thread that recorded
        the event (mostly the engine's pump thread) while the store's write lock is held: they
        must only enqueue. A callback that raises is logged and stays subscribed."""
        with self._subscribers_lock:
            token = self._next_subscriber
            self._next_subscriber += 1
            self._subscribers[token] = (callback, job_id)

        def unsubscribe() -> None:
            with self._subscribers_lock:
                self._subscribers.pop(token, None)

        return unsubscribe

    def _publish(self, event: dict) -> None:
        with self._subscribers_lock:
            targets = [callback for callback, job_id in self._subscribers.values()
                       if job_id is None or job_id == event["job_id"]]
        for callback in targets:
            try:
                callback(event)
            except Exception:
                log.exception("an event subscriber failed")

    def subscribe_scenes(self, callback: SceneCallback) -> Callable[[], None]:
        """Call ``callback(change)`` after every change of a stored scene, whoever made it (the
        API, the 3D workbench, an import); returns the function that unsubscribes. ``change``
        is ``{"id", "change": "saved" | "deleted", "updated_at"}``; read the scene itself with
        :meth:`scene`. Writes through this engine are reported at once, on the writing thread;
        writes by another process sharing the data directory within about a second (a watcher
        thread compares the stored scenes' time stamps while anybody listens). A change may be
        reported twice. Callbacks must be quick (enqueue); one that raises is logged."""
        with self._subscribers_lock:
            token = self._next_subscriber
            self._next_subscriber += 1
            self._scene_subscribers[token] = callback
            if self._scene_watcher is None:
                self._scene_stamps = self._stored_scene_stamps()
                self._scene_watcher = threading.Thread(target=self._watch_scenes, name="workbench-scene-watcher",
                                                       daemon=True)
                self._scene_watcher.start()

        def unsubscribe() -> None:
            with self._subscribers_lock:
                self._scene_subscribers.pop(token, None)

        return unsubscribe

    def _scene_changed(self, scene_id: str, change: str, updated_at: str | None) -> None:
        with self._subscribers_lock:
            if change == "deleted":
                self._scene_stamps.pop(scene_id, None)
            else:
                self._scene_stamps[scene_id] = updated_at
            targets = list(self._scene_subscribers.values())
        for callback in targets:
            try:
                callback({"id": scene_id, "change": change, "updated_at": updated_at})
            except Exception:
                log.exception("a scene subscriber failed")

    def _stored_scene_stamps(self) -> dict[str, str | None]:
        scenes, _ = self.store.list_scenes(limit=1_000_000)
        return {s["id"]: s["updated_at"] for s in scenes if not s["builtin"]}

    def _watch_scenes(self) -> None:
        """Report scene writes of other processes (same data directory) while anybody listens."""
        while True:
            time.sleep(SCENE_POLL_S)
            with self._subscribers_lock:
                if not self._scene_subscribers:
                    self._scene_watcher = None
                    return
                known = dict(self._scene_stamps)
            try:
                stored = self._stored_scene_stamps()
            except Exception:  # the store is closing or unavailable: try again later
                log.debug("scene watcher: the store could not be read", exc_info=True)
                continue
            for scene_id, stamp in stored.items():
                if known.get(scene_id, "") != stamp:
                    self._scene_changed(scene_id, "saved", stamp)
            for scene_id in known.keys() - stored.keys():
                self._scene_changed(scene_id, "deleted", None)

    def events(self, job_id: str, after: int = -1, limit: int = 1000) -> list[dict]:
        """Recorded events with an index greater than ``after``, oldest first:
        ``{"index", "type", "data", "time"}``."""
        return self.events_since(job_id, after, limit)[0]

    def events_since(self, job_id: str, after: int = -1, limit: int = 1000) -> tuple[list[dict], JobState, int]:
        """(events after ``after``, the job's state, its event count) in one read."""
        events, state, count = self.store.events_since(job_id, after, limit)
        final = self._unrecorded.final_event(job_id)  # a final state the store could not write
        if final is not None:
            state = final["data"]["state"]
            if final["index"] > after and len(events) < limit:
                events = [*events, {key: final[key] for key in ("index", "type", "data", "time")}]
        return events, JobState(state), count

    # ------------------------------------------------------------------ jobs
    def submit(self, kind: str, params: dict | None = None, scene: str | dict | Scene | None = None,
               client: str | None = None, owner: str | None = None,
               may_read_job: Callable[[str], bool] | None = None) -> dict:
        """Queue a job; returns its record. ``scene``: a scene id (built-in or stored), a
        scene as data, or a :class:`Scene`; default: the engine's default scene. ``client``
        (an address) counts against ``limits.max_queued_per_client``. ``owner``: the user it is
        recorded for; ``may_read_job``: whether that user may read a job whose artefacts the
        new job reads (see :class:`~workbench.server.user_view.UserEngine`)."""
        job_kind = self.kinds.get(kind)
        if job_kind is None:
            raise JobRequestError(f"kind: unknown job kind {kind!r}; known: {sorted(self.kinds)}")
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
                job_kind.check(validated, resolved, self.limits)
            except SceneError as error:
                raise JobRequestError(str(error)) from None
        for job_id, name in (job_kind.inputs(validated) if job_kind.inputs is not None else ()):
            try:
                if may_read_job is not None and not may_read_job(job_id):
                    raise NotFoundError(f"job {job_id!r} not found")
                self.artefact(job_id, name)
            except NotFoundError as error:
                raise JobRequestError(f"params: {error}") from None
        scene_data = None if resolved is None else resolved.model_dump(mode="json", exclude_none=True)
        with self._lock:
            if not self._running:
                raise JobStateError("the engine is not running")
            if self._slots and all(s.retired for s in self._slots):
                raise JobStateError("no worker process could start; see the server log")
            if len(self._queue) >= self.max_queued_jobs:
                raise QueueFullError(f"the job queue is full ({len(self._queue)} jobs waiting, "
                                     f"max_queued_jobs={self.max_queued_jobs}); retry when jobs have finished")
            if client is not None:
                waiting = sum(1 for owner in self._queued_by.values() if owner == client)
                if waiting >= self.limits.max_queued_per_client:
                    raise QueueFullError(f"you have {waiting} jobs waiting (limit max_queued_per_client="
                                         f"{self.limits.max_queued_per_client}); retry when they have started")
            job = self.store.create_job(kind, validated.model_dump(mode="json"), scene_data, scene_id, owner)
            if resolved is not None:
                self._scene_folders[job["id"]] = resolved.folder
            self._queue.append(job["id"])
            self._queued_by[job["id"]] = client
            self._dispatch()
            self._say_why_waiting()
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
                raise NotFoundError(f"scene {scene!r} (field 'scene') not found; see GET /api/scenes") from None
        elif isinstance(scene, dict):
            try:
                resolved, scene_id = self.validate_scene(scene, source="in field 'scene'"), None
            except SceneError as error:
                raise JobRequestError(str(error)) from None
        else:
            raise JobRequestError("scene: expected a scene id or a scene object")
        if not isinstance(scene, dict):
            try:
                self._check_scene(resolved)
            except SceneError as error:
                raise JobRequestError(f"scene: {error}") from None
        return resolved, scene_id

    def cancel(self, job_id: str) -> dict:
        """Cancel a queued or running job; raises :class:`JobStateError` for a finished one."""
        with self._lock:
            state = self._unrecorded.state(job_id, self.store.job_state(job_id))
            if state in FINAL_STATES:
                raise JobStateError(f"job {job_id} has finished already ({state})")
            if self._orphaned(job_id):
                self._finish(job_id, JobState.CANCELLED, error="cancelled (no worker was running it)")
            elif job_id in self._queue:
                self._queue.remove(job_id)
                self._queued_by.pop(job_id, None)
                self._waiting_said.pop(job_id, None)
                self._finish(job_id, JobState.CANCELLED, error="cancelled before it started")
            else:
                slot = next((s for s in self._slots if s.job_id == job_id), None)
                if slot is not None and slot.cancel_requested is None:
                    slot.cancel.set()
                    slot.cancel_requested = time.monotonic()
                    if not slot.kind.cooperative_cancel:
                        self._replace(slot, JobState.CANCELLED, "cancelled (the worker was stopped)")
            self._changed.notify_all()
        return self.job(job_id)

    def _orphaned(self, job_id: str) -> bool:
        """Whether an active job is neither queued, nor held by a worker, nor being recorded:
        nothing would ever finish it (called with the lock held)."""
        return (job_id not in self._queue and not self._unrecorded.pending(job_id)
                and all(slot.job_id != job_id for slot in self._slots))

    def job(self, job_id: str) -> dict:
        return self._unrecorded.overlay(self.store.get_job(job_id))

    def jobs(self, limit: int = 50, offset: int = 0, state: str | None = None, kind: str | None = None,
             owner: str | None = None) -> list[dict]:
        """Newest first; ``owner``: that user's jobs only."""
        jobs = [self._unrecorded.overlay(job) for job in self.store.list_jobs(limit, offset, state, kind, owner)]
        return jobs if state is None else [job for job in jobs if job["state"] == state]

    def result(self, job_id: str) -> dict:
        """The result of a finished job; :class:`JobStateError` while it has none."""
        state = self._unrecorded.state(job_id, self.store.job_state(job_id))
        if state not in FINAL_STATES:
            raise JobStateError(f"job {job_id} is {state}; its result is there once it has finished")
        result = self.store.get_result(job_id)
        if result is None:
            error = self.job(job_id)["error"]
            raise JobStateError(f"job {job_id} is {state} and has no result" + (f": {error}" if error else ""))
        return result

    def artefact(self, job_id: str, name: str) -> tuple[Path, str]:
        """(file, media type) of a job's artefact; :class:`NotFoundError` also when its file is gone."""
        path, media_type = self.store.artefact(job_id, name)
        if not path.is_file():
            raise NotFoundError(f"the file of artefact {name!r} of job {job_id!r} is missing from the server's store")
        return path, media_type

    def trajectory(self, job_id: str, format_name: str = "json") -> tuple[str, str]:
        """(text, media type) of a finished plan job's trajectory in an export format
        (:mod:`workbench.trajectory.formats`); :class:`JobStateError` says why a job has none."""
        from workbench.trajectory.jobs import TRAJECTORY_FILE, NoTrajectory, stored_trajectory

        job, result = self.job(job_id), self.result(job_id)
        try:
            file = self.artefact(job_id, TRAJECTORY_FILE)[0] if "file" in (result.get("trajectory") or {}) else None
            return stored_trajectory(job, result, file, format_name)
        except (NoTrajectory, NotFoundError) as error:
            raise JobStateError(str(error)) from None

    def wait(self, job_id: str, timeout: float | None = None) -> dict:
        """Block until the job has finished (or ``timeout``); returns its record."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._changed:
            while True:
                job = self.job(job_id)
                if job["state"] in FINAL_STATES:
                    return job
                remaining = None if deadline is None else deadline - time.monotonic()
                if remaining is not None and remaining <= 0:
                    return job
                self._changed.wait(0.25 if remaining is None else min(remaining, 0.25))

    def kind_descriptions(self) -> list[dict]:
        """The kinds this engine runs, with the JSON Schema of their parameters."""
        return [{"name": k.name, "description": k.description, "needs_scene": k.needs_scene,
                 "params": k.params.model_json_schema()} for k in self.kinds.values()]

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
                "preparation": None if self.preparation is None else self.preparation.status(),
                "kinds": sorted(self.kinds),
                "started_at": self._started_at,
                "store": self.store.health(),
                "limits": self.limits.model_dump(),
            }

    # ------------------------------------------------------------------ scenes
    def validate_scene(self, data: Any, source: str = "in the request body") -> Scene:
        """A scene from data sent to the server: the schema (:class:`SceneError` names the
        field), the server's limits and folders, then what needs the robot."""
        scene = parse_scene(data, source=source, folder=self.uploads.folder)
        self._check_scene(scene)
        return scene

    def _check_scene(self, scene: Scene) -> None:
        from workbench.scenes.world import check_scene

        check_references(scene, self.scene_roots, builtin_robot_names(), self.limits)
        check_scene(scene)

    def scenes(self, limit: int = 100, offset: int = 0, visible_to: str | None = None) -> tuple[list[dict], int]:
        """One page of scene summaries (built-in first, then the stored ones) and the total
        count; ``visible_to``: only the stored scenes that user owns or that are shared."""
        return self.store.list_scenes(limit, offset, visible_to)

    def scene(self, scene_id: str) -> dict:
        """``{"id", "builtin", "scene", "created_at", "updated_at"}``; :class:`NotFoundError`."""
        return self.store.get_scene(scene_id)

    def load_scene(self, scene_id: str) -> Scene:
        return self.store.load_scene(scene_id)

    def create_scene(self, data: Any, owner: str | None = None) -> dict:
        """Store a new user scene (its ``name`` is its id)."""
        record = self.store.create_scene(self.validate_scene(data), owner=owner)
        self._scene_changed(record["id"], "saved", record["updated_at"])
        return record

    def put_scene(self, scene_id: str, data: Any, owner: str | None = None) -> tuple[dict, bool]:
        """Create or replace a user scene; returns (record, created). A scene's name is its id:
        a body naming another is stored under the id, and the record's ``warnings`` say so."""
        scene = self.validate_scene(data)
        warnings = []
        if scene.name != scene_id:
            warnings.append(f"the scene's name {scene.name!r} is not its id {scene_id!r}: it is stored as "
                            f"{scene_id!r} (a scene's name is its id; POST a scene to add one under its own name)")
            scene = scene.model_copy(update={"name": scene_id})
        record, created = self.store.put_scene(scene_id, scene, owner)
        self._scene_changed(scene_id, "saved", record["updated_at"])
        return ({**record, "warnings": warnings} if warnings else record), created

    def delete_scene(self, scene_id: str) -> None:
        self.store.delete_scene(scene_id)
        self._scene_changed(scene_id, "deleted", None)

    def share_scene(self, scene_id: str, shared: bool) -> dict:
        """Share a stored scene read-only with every user of the server (or stop sharing it)."""
        if scene_id in self.store.builtin_scenes():
            raise ConflictError(f"scene {scene_id!r} is a built-in scene: every user sees it already")
        record = self.store.set_scene_shared(scene_id, shared)
        self._scene_changed(scene_id, "saved", record["updated_at"])
        return record

    def import_moveit_scene(self, name: str, planning_scene: str, request: str | None = None,
                            robot: str | None = None, root_link: str | None = None,
                            text_format: str = "auto", owner: str | None = None) -> dict:
        """Store a MoveIt planning scene (and a motion-plan request's start and joint goals) as
        the new user scene ``name`` (see :mod:`workbench.server.moveit_import`); its mesh parts
        become uploaded meshes. Returns the scene's record with ``warnings`` (the parts not
        imported) and ``meshes``. Nothing is kept when the text, the scene or the name is wrong."""
        from workbench.server.moveit_import import import_text, mesh_uploads

        if name in self.store.builtin_scenes():
            raise ConflictError(f"name: {name!r} is a built-in scene (read-only); choose another name")
        try:
            self.store.get_scene(name)
        except NotFoundError:
            pass
        else:
            raise ConflictError(f"name: scene {name!r} exists already; choose another name")
        imported = import_text(planning_scene, request, name, robot, root_link, text_format)
        meshes = mesh_uploads(imported, name, lambda upload: (self.uploads.meshes_dir / upload).exists())
        written = []
        try:
            for upload, data in meshes:
                self.uploads.add_mesh(upload, data)
                written.append(upload)
            record = self.store.create_scene(self.validate_scene(imported.scene, source="imported from MoveIt"),
                                             owner=owner)
        except BaseException:
            for upload in written:
                (self.uploads.meshes_dir / upload).unlink(missing_ok=True)
            raise
        self._scene_changed(record["id"], "saved", record["updated_at"])
        return {**record, "warnings": imported.warnings, "meshes": [f"meshes/{upload}" for upload, _ in meshes]}

    @staticmethod
    def scene_schema() -> dict:
        return scene_json_schema()

    # ------------------------------------------------------------------ robots and meshes
    def robots(self) -> list[dict]:
        """``{"name", "dof", "default_group", "reference"}`` of every built-in and uploaded robot
        (``reference``: what a scene's ``robot.urdf`` says to use it)."""
        listed = [(name, name) for name in builtin_robot_names()]
        listed += [(name, f"robots/{name}/{name}.urdf") for name in self.uploads.robots()]
        return [self._robot_summary(name, reference) for name, reference in listed]

    def _robot_summary(self, name: str, reference: str) -> dict:
        """A robot's list entry; one that no longer loads is listed with its ``error``, so
        that it cannot hide the others."""
        from workbench.model.robot import RobotModelError

        try:
            described = self.describe_robot(name)
        except (RobotModelError, NotFoundError) as error:
            return {"name": name, "dof": None, "default_group": None, "reference": reference, "error": str(error)}
        return {"name": name, "dof": described["dof"], "default_group": described["default_group"],
                "reference": reference}

    def describe_robot(self, name: str) -> dict:
        """Joints (limits, metric weights), groups, presets, named configurations of a robot."""
        if name in builtin_robot_names():
            return _describe_robot(name)
        path = self.uploads.robot_path(name)
        if path is None:
            raise NotFoundError(f"robot {name!r} not found; robots: {builtin_robot_names() + self.uploads.robots()}")
        from workbench.model.robot import RobotModelError

        try:
            return _describe_robot(str(path), path.stat().st_mtime_ns)
        except (RobotModelError, ValueError, RecursionError) as error:  # a stored file that no longer loads
            raise RobotModelError(f"robot {name!r}: {str(error).replace(str(path.parent), name)}") from None

    def upload_robot(self, name: str, urdf: str, files: dict[str, bytes]) -> dict:
        """Keep an uploaded URDF with its mesh files (see :mod:`workbench.server.uploads`)."""
        if self.uploads.robot_path(name) is not None:
            raise ConflictError(f"robot {name!r} exists already")
        return self.uploads.add_robot(name, urdf, files, builtin_robot_names())

    def upload_mesh(self, name: str, data: bytes) -> dict:
        """Keep an uploaded mesh file; scenes name it ``meshes/<name>``."""
        return self.uploads.add_mesh(name, data)

    def meshes(self) -> list[dict]:
        return self.uploads.meshes()

    # ------------------------------------------------------------------ internals
    def _finish(self, job_id: str, state: JobState, result_text: str | None = None, error: str | None = None) -> None:
        self._unrecorded.finish(job_id, state, result_text, error)  # a refused write is retried

    def _retry_unrecorded(self) -> None:
        marked = self._unrecorded.retry_due()
        for event in marked:
            self._publish(event)
        if marked:
            with self._changed:
                self._changed.notify_all()

    def _dispatch(self) -> None:
        """Hand queued jobs to idle, ready workers (called with the lock held)."""
        for slot in self._slots:
            if not self._queue:
                return
            if not slot.ready or slot.job_id is not None or slot.retired:
                continue
            job_id = self._queue.popleft()
            self._queued_by.pop(job_id, None)
            self._waiting_said.pop(job_id, None)
            try:
                if not self.store.set_running(job_id):
                    continue
                kind_name, params, scene = self.store.job_input(job_id)
            except StoreUnavailableError:
                self._finish(job_id, JobState.FAILED, error="the server's store cannot be written")
                continue
            kind = self.kinds.get(kind_name)
            if kind is None:
                self._finish(job_id, JobState.FAILED, error=f"job kind {kind_name!r} is no longer available")
                continue
            slot.cancel.clear()
            slot.job_id, slot.kind, slot.cancel_requested = job_id, kind, None
            folder = str(self._scene_folders.pop(job_id, self.uploads.folder))
            try:
                slot.tasks.send((job_id, kind.run, params, scene, folder, str(self.store.artefact_dir(job_id))))
            except (OSError, ValueError) as error:
                slot.job_id = None
                self._finish(job_id, JobState.FAILED, error=f"could not start the job: {error}")

    def _replace(self, slot: _Slot, state: JobState, error: str) -> None:
        """Kill a worker, finish its job with ``state``, and start a fresh worker in its place
        (called with the lock held)."""
        slot.retired = True
        if slot.process.is_alive():
            slot.process.kill()
        if slot.job_id is not None:
            self._finish(slot.job_id, state, error=error)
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
            self._finish(slot.job_id, JobState.FAILED, error=error)
        if all(s.retired for s in self._slots):
            while self._queue:
                self._finish(self._queue.popleft(), JobState.FAILED, error=error)
            self._queued_by.clear()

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
            self._retry_unrecorded()

    def _handle(self, slot: _Slot, message: tuple) -> None:
        kind = message[0]
        try:
            if kind == "progress":
                _, job_id, data = message
                self.store.add_event(job_id, "progress", data, progress=data, running_only=True)
            elif kind == "event":
                _, job_id, event_type, data = message
                self.store.add_event(job_id, event_type, data, running_only=True)
            elif kind == "artefact":
                _, job_id, name, media_type = message
                self.store.add_artefact(job_id, name, media_type)
        except StoreUnavailableError:
            pass  # logged by the store; health reports it
        if kind == "finished":
            _, _, job_id, state, result_text, error = message
            self._finish(job_id, JobState(state), result_text, error)
            with self._lock:
                if slot.job_id == job_id:
                    slot.job_id, slot.kind, slot.cancel_requested = None, None, None
                self._dispatch()
                self._say_why_waiting()
        elif kind == "ready":
            with self._lock:
                slot.ready = True
                self._dispatch()
                self._say_why_waiting()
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
                    lost = getattr(slot.process, "lost_message", None)   # a Ray worker: its node or process is gone
                    state = JobState.CANCELLED if slot.cancel_requested is not None else (
                        slot.process.lost_state if lost else JobState.FAILED)
                    self._replace(slot, state, f"the job was interrupted: {lost}" if lost else
                                  f"the worker process exited unexpectedly (exit code {slot.process.exitcode})")
                    self._dispatch()
                elif slot.cancel_requested is not None and time.monotonic() - slot.cancel_requested > self.cancel_grace_s:
                    self._replace(slot, JobState.CANCELLED, f"cancelled (the job did not stop within "
                                  f"{self.cancel_grace_s:g} s; its worker was stopped)")
                    self._dispatch()
