"""Benchmark sweeps on Ray: the same (scene, planner, seed) runs as the local process pool, as
tasks of Ray actors on a cluster.

Each actor is one benchmark worker (:mod:`workbench.bench.run_worker`): it takes one CPU, loads
the scenes' worlds once and warms them up when it starts, then plans the runs it is handed,
one at a time. A new run goes to whichever actor finished last (``ray.wait``), so the progress
bar advances as runs finish, as with the pool. Runs are seeded as in the pool, so a run that
ends within its time limit has the same status, path, checks and samples on either backend.

Without an address (and without ``RAY_ADDRESS`` in the environment) a new local Ray instance
with ``workers`` CPUs is started for the sweep and shut down after it, even when a cluster runs
on this machine; with one (``auto``, ``HOST:6379`` or ``ray://HOST:10001``) the sweep joins that
cluster and uses at most its CPUs. A Ray session this process opened already is used as it
is. The cluster's nodes need the same planning-workbench installation (same version, and the
robot and scene files the scenes name at the same paths, e.g. one container image).
Ray is optional: ``pip install 'planning-workbench[ray]'``.
"""

from __future__ import annotations

import logging
import os
import socket
from collections.abc import Callable, Iterator
from typing import Self

from workbench.bench import run_worker

INSTALL_HINT = "pip install 'planning-workbench[ray]'"
CONNECT_TIMEOUT_S = 5.0


class RayMissingError(ImportError):
    """Ray is not installed."""


def require_ray():
    """The ``ray`` module, or a :class:`RayMissingError` saying how to install it."""
    try:
        import ray
    except ImportError as error:
        raise RayMissingError(f"benchmark sweeps on Ray (--backend ray) need Ray: {INSTALL_HINT}") from error
    return ray


def _check_reachable(address: str) -> None:
    """Fail at once on a ``HOST:PORT`` nobody listens on (Ray itself retries for minutes)."""
    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        return  # "auto", or a form Ray resolves itself
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as error:
        raise ConnectionError(f"cannot reach the Ray cluster at {address!r}: {error.strerror or error}") from None


class BenchmarkActor:
    """A benchmark worker as a Ray actor (the class is made remote when the sweep starts, so
    importing this module does not need Ray)."""

    def __init__(self, load: tuple):
        run_worker.load_worlds(*load)
        run_worker.settle()

    def call(self, function: Callable[..., dict], arguments: tuple) -> dict:
        return function(*arguments)


class RayActors:
    """A pool of :class:`BenchmarkActor` s on a Ray cluster (a context manager: it connects, or
    starts a local instance, on entry, and stops what it started on exit)."""

    def __init__(self, workers: int | None, calls: int, address: str | None = None):
        self.requested = workers
        self.calls = calls
        self.address = address or os.environ.get("RAY_ADDRESS") or None
        self.workers = 0
        self._ray = None
        self._started = False
        self._actors: list = []

    def __enter__(self) -> Self:
        ray = self._ray = require_ray()
        if not ray.is_initialized():
            options = {"log_to_driver": False, "logging_level": logging.WARNING}
            if self.address is None:  # "local": a new instance, never a cluster found running on this machine
                ray.init(address="local", num_cpus=self.requested or os.cpu_count() or 1, include_dashboard=False,
                         **options)
            else:
                _check_reachable(self.address)
                ray.init(address=self.address, **options)
            self._started = True
        cpus = int(ray.cluster_resources().get("CPU", 0))
        if cpus < 1:
            self.__exit__()
            raise ValueError("the Ray cluster has no CPUs for benchmark workers")
        self.workers = max(1, min(self.requested or cpus, cpus, self.calls))
        return self

    def __exit__(self, *exc) -> None:
        ray = self._ray
        for actor in self._actors:
            ray.kill(actor)
        self._actors = []
        if self._started:
            ray.shutdown()
            self._started = False

    def run(self, calls: list, load: tuple) -> Iterator[tuple[str, object, dict]]:
        """Yield ``(kind, ref, result)`` of each call as it finishes (see
        :data:`workbench.bench.runs.Call`)."""
        ray = self._ray
        actor_class = ray.remote(num_cpus=1)(BenchmarkActor)
        shared = ray.put(load)  # the scenes go to the object store once, not once per actor
        self._actors = [actor_class.remote(shared) for _ in range(self.workers)]
        waiting = iter(calls)
        running: dict = {}

        def hand_next(actor) -> None:
            call = next(waiting, None)
            if call is not None:
                kind, ref, function, arguments = call
                running[actor.call.remote(function, arguments)] = (actor, kind, ref)

        for actor in self._actors:
            hand_next(actor)
        while running:
            (finished,), _ = ray.wait(list(running), num_returns=1)
            actor, kind, ref = running.pop(finished)
            result = ray.get(finished)
            hand_next(actor)
            yield kind, ref, result
