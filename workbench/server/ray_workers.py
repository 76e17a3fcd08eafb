"""The engine's workers as Ray actors (``workbench serve --backend ray``, docs/architecture.md,
"Jobs on Ray").

A worker slot of :class:`~workbench.server.engine.Engine` is, locally, a process with two
pipes and a shared cancel flag. Here it is a Ray actor (one CPU) that runs the very same loop,
:func:`workbench.server.worker.worker_main`, with its pipes replaced by two Ray queues and its
cancel flag by an actor method: it prepares the compiled kernels, keeps the worlds of recent
scenes warm, runs the jobs it is sent and reports every event, so that events, progress,
cancellation, results and artefacts behave as with local workers. On the engine's side a
thread moves the messages queue into a local pipe, so the engine's pump waits on it as on a
local worker's. A worker that Ray loses (its node, its process) ends its job ``interrupted``
and is replaced.

The cluster's nodes need the same installation and the server's data directory at the same
path (a shared file system), where jobs read their scene's files and write their artefacts.
"""

from __future__ import annotations

import logging
import os
import threading
import time

from workbench.server.jobs import JobState
from workbench.server.worker import worker_main

log = logging.getLogger("workbench.server.ray_workers")

INSTALL_HINT = "pip install 'planning-workbench[ray]'"
BRIDGE_POLL_S = 0.2


def require_ray():
    try:
        import ray
    except ImportError as error:
        raise ImportError(f"jobs on Ray (--backend ray) need Ray: {INSTALL_HINT}") from error
    return ray


def connect(address: str | None, cpus: int) -> bool:
    """Join the cluster at ``address`` (None: a new local instance of ``cpus`` CPUs); whether
    this call started Ray (so that :func:`disconnect` stops it)."""
    ray = require_ray()
    if ray.is_initialized():
        return False
    options = {"log_to_driver": False, "logging_level": logging.WARNING}
    if address is None:
        ray.init(address="local", num_cpus=cpus, include_dashboard=False, **options)
    else:
        ray.init(address=address, **options)
    return True


def disconnect() -> None:
    require_ray().shutdown()


class _CancelledJob:
    """The actor's cancel flag: which job the engine cancelled; ``is_set`` while that job runs."""

    def __init__(self):
        self.current: str | None = None
        self.cancelled: str | None = None

    def is_set(self) -> bool:
        return self.current is not None and self.cancelled == self.current

    def set(self) -> None:
        self.cancelled = self.current

    def clear(self) -> None:
        self.cancelled = None


class _QueueReader:
    """The tasks pipe of worker_main, read from a Ray queue (and noting the job that starts)."""

    def __init__(self, queue, flag: _CancelledJob):
        self.queue, self.flag = queue, flag

    def recv(self):
        message = self.queue.get()
        if isinstance(message, tuple) and len(message) == 6:
            self.flag.current = message[0]          # a job: (job_id, run, params, scene, folder, artefacts)
        return message


class _QueueWriter:
    def __init__(self, queue):
        self.queue = queue

    def send(self, message) -> None:
        self.queue.put(message)

    def close(self) -> None:
        pass          # the queue's actor goes with the Ray session


class JobActor:
    """One worker of the engine (the class is made remote when the engine starts, so importing
    this module does not need Ray); ``max_concurrency=2``: :meth:`cancel` runs beside :meth:`run`."""

    def __init__(self):
        self.flag = _CancelledJob()

    def run(self, slot: int, tasks, messages, warmup_scene: str | None, niceness: int, memory_mb: int) -> int:
        worker_main(slot, _QueueReader(tasks, self.flag), _QueueWriter(messages), self.flag, warmup_scene, niceness,
                    memory_mb, os.getppid())
        return 0

    def cancel(self, job_id: str) -> None:
        if self.flag.current == job_id:
            self.flag.set()


class RemoteCancel:
    """The engine's handle on a Ray worker's cancel flag: ``set`` cancels the job the engine
    handed it last (``clear`` is the worker's own business: each job starts uncancelled)."""

    def __init__(self, actor, job_id_of):
        self.actor, self._job_id_of = actor, job_id_of

    def set(self) -> None:
        job_id = self._job_id_of()
        if job_id is not None:
            self.actor.cancel.remote(job_id)

    def clear(self) -> None:
        pass

    def is_set(self) -> bool:
        return False


class RayProcess:
    """What the engine asks of a worker process, for an actor: ``exitcode`` (None while it
    lives), ``is_alive``, ``kill``, ``terminate``, ``join``; a worker Ray lost ends its job
    ``lost_state`` with ``lost_message``."""

    lost_state = JobState.INTERRUPTED

    def __init__(self, actor, run_ref):
        self.actor, self.run_ref = actor, run_ref
        self.lost_message: str | None = None
        self._exitcode: int | None = None

    @property
    def exitcode(self) -> int | None:
        if self._exitcode is None:
            ray = require_ray()
            done, _ = ray.wait([self.run_ref], timeout=0)
            if done:
                try:
                    self._exitcode = ray.get(done[0])
                except Exception as error:  # noqa: BLE001 (RayActorError and its kin: the worker is gone)
                    self._exitcode = -1
                    self.lost_message = f"its Ray worker was lost ({type(error).__name__})"
        return self._exitcode

    def is_alive(self) -> bool:
        return self.exitcode is None

    def kill(self) -> None:
        require_ray().kill(self.actor, no_restart=True)

    terminate = kill

    def join(self, timeout: float | None = None) -> None:
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.is_alive() and (deadline is None or time.monotonic() < deadline):
            time.sleep(0.05)


class _Bridge:
    """Moves a Ray messages queue into a local pipe, which the engine's pump waits on."""

    def __init__(self, queue, writer, process: RayProcess):
        self.queue, self.writer, self.process = queue, writer, process
        threading.Thread(target=self._run, name="workbench-ray-bridge", daemon=True).start()

    def _run(self) -> None:
        from ray.util.queue import Empty

        try:
            while True:
                try:
                    message = self.queue.get(timeout=BRIDGE_POLL_S)
                except Empty:
                    if not self.process.is_alive():
                        return
                    continue
                except Exception:  # noqa: BLE001 (the queue's actor is gone: so is the worker)
                    return
                self.writer.send(message)
        except (OSError, ValueError):
            pass          # the engine closed the pipe
        finally:
            try:
                self.writer.close()
            except OSError:
                pass


def spawn(context, index: int, warmup_scene: str | None, niceness: int, memory_mb: int, job_id_of):
    """A Ray worker slot's parts: (process, tasks, messages, cancel) as the engine's
    ``_Slot`` holds them."""
    ray = require_ray()
    from ray.util.queue import Queue

    actor_class = ray.remote(num_cpus=1, max_concurrency=2)(JobActor)
    actor = actor_class.remote()
    tasks, messages = Queue(), Queue()
    process = RayProcess(actor, actor.run.remote(index, tasks, messages, warmup_scene, niceness, memory_mb))
    reader, writer = context.Pipe(duplex=False)
    _Bridge(messages, writer, process)
    return process, _QueueWriter(tasks), reader, RemoteCancel(actor, job_id_of)
