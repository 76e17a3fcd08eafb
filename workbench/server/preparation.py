"""The server's preparation of the compiled kernels (:mod:`workbench.compiled`), off the path
of every request.

:class:`Preparation` runs :func:`workbench.prepare` in a process of its own while the server
already answers: on a machine's first run it compiles (about half a CPU-minute, minutes on a
busy machine), on every later one it only loads the cache (about a second). Its progress is
what ``/api/health``, the landing page, the 3D workbench and the events of jobs submitted
meanwhile show ("preparing the planner, first run only: 3 of 7 steps"). The workers follow it
step by step, loading each step's kernels as soon as they are in the cache (so a worker is
ready a moment after the last step), and the 3D workbench opens once the steps it needs are
done; no worker compiles and none compiles twice, and a process of its own keeps the
compiler's memory out of the server and the workers.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

log = logging.getLogger("workbench.server.preparation")

PREPARING, READY, FAILED = "preparing", "ready", "failed"


def preparer_main(messages) -> None:
    """The preparing process: run every step, reporting each to the server."""
    import workbench

    def progress(done: int, total: int, step, report) -> None:
        messages.send(("step", done, total, step.name, step.serves, None if report is None else report.to_dict()))

    try:
        workbench.prepare(progress=progress)
    except Exception as error:  # noqa: BLE001 (any failure is reported; the workers then compile what they need)
        messages.send(("failed", f"{type(error).__name__}: {error}"))
    else:
        messages.send(("ready",))


class Preparation:
    """The kernels' preparation for one server: ``start()``, then ``status()`` or ``wait()``;
    callbacks registered with :meth:`on_change` hear every step."""

    def __init__(self, context):
        self._context = context
        self._lock = threading.Condition()
        self._state = PREPARING
        self._done, self._total, self._step = 0, 0, ""
        self._compiled = 0
        self._steps: list[dict] = []     # the reports of the steps done, in order
        self._message: str | None = None
        self._started = self._ended = None
        self._process = None
        self._stopping = False
        self._listeners: list[Callable[[dict], None]] = []

    def start(self) -> Preparation:
        reader, writer = self._context.Pipe(duplex=False)
        self._started = time.monotonic()
        self._process = self._context.Process(target=preparer_main, args=(writer,), name="workbench-preparer",
                                              daemon=True)
        self._process.start()
        writer.close()
        threading.Thread(target=self._follow, args=(reader,), name="workbench-preparation", daemon=True).start()
        return self

    def stop(self) -> None:
        self._stopping = True
        if self._process is not None and self._process.is_alive():
            self._process.kill()
            self._process.join(2.0)

    def _follow(self, reader) -> None:
        while True:
            try:
                message = reader.recv()
            except (EOFError, OSError):
                self._end(FAILED, "the server stopped before the planner was prepared" if self._stopping else
                          "the preparing process ended before it finished (killed, or out of memory); "
                          "each worker now compiles what it needs")
                break
            if message[0] == "step":
                _, done, total, _, serves, report = message
                with self._lock:
                    self._done, self._total = done, total
                    self._step = serves if report is None else ""
                    if report is not None:
                        self._steps.append(report)
                        self._compiled += report["compiled"]
                    self._lock.notify_all()
                self._changed()
            else:
                self._end(READY if message[0] == "ready" else FAILED, message[1] if len(message) > 1 else None)
                break
        reader.close()
        if self._process is not None:
            self._process.join(5.0)

    def _end(self, state: str, message: str | None) -> None:
        with self._lock:
            if self._state != PREPARING:
                return
            self._state, self._message, self._ended = state, message, time.monotonic()
            self._lock.notify_all()
        if state == FAILED and not self._stopping:
            log.error("preparing the compiled kernels failed: %s", message)
        else:
            log.info("compiled kernels ready (%s)", self.describe())
        self._changed()

    def _changed(self) -> None:
        status = self.status()
        for listener in list(self._listeners):
            try:
                listener(status)
            except Exception:
                log.exception("a preparation listener failed")

    def on_change(self, listener: Callable[[dict], None]) -> None:
        """Call ``listener(status)`` after every step and when preparation ends."""
        self._listeners.append(listener)

    @property
    def finished(self) -> bool:
        return self._state != PREPARING

    def done_steps(self) -> list[str]:
        """The names of the steps prepared so far, in order (their kernels are in the cache)."""
        with self._lock:
            return [report["name"] for report in self._steps]

    def wait(self, steps: tuple[str, ...] | None = None, timeout: float | None = None) -> bool:
        """Wait until the named steps are prepared (None: until preparation ended, ready or
        failed); whether that happened within ``timeout``. A failed preparation ends every wait."""
        def done() -> bool:
            if self._state != PREPARING:
                return True
            return steps is not None and set(steps) <= {report["name"] for report in self._steps}

        with self._lock:
            return self._lock.wait_for(done, timeout)

    def status(self) -> dict:
        with self._lock:
            end = self._ended if self._ended is not None else time.monotonic()
            return {"state": self._state, "steps_done": self._done, "steps": self._total, "step": self._step,
                    "first_run": self._compiled > 0, "compiled": self._compiled,
                    "elapsed_s": None if self._started is None else round(end - self._started, 2),
                    "message": self._message, "description": self._describe_locked(), "reports": list(self._steps)}

    def describe(self) -> str:
        with self._lock:
            return self._describe_locked()

    def _describe_locked(self) -> str:
        if self._state == READY:
            took = f"{self._ended - self._started:.0f} s" if self._ended and self._started else ""
            return f"planner ready (compiled on this first run in {took})" if self._compiled else "planner ready"
        if self._state == FAILED:
            return f"preparing the planner failed: {self._message}"
        if not self._total:
            return "preparing the planner"
        step = f": {self._step}" if self._step else ""
        first = " (first run only)" if self._compiled or self._done == 0 else ""
        return f"preparing the planner{first}, {self._done} of {self._total} steps{step}"
