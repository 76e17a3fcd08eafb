"""Following a job from the GUI: the engine's events, handed over in batches at most
``rate`` times a second on a thread of our own (the engine's callbacks only enqueue)."""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable

from workbench.server.engine import Engine

log = logging.getLogger("workbench.gui")
FINAL_STATES = frozenset({"succeeded", "failed", "cancelled", "interrupted"})


class JobFollower:
    """Calls ``on_events(list_of_events)`` with everything new of one job, at most ``rate``
    times a second, until the job's final ``state`` event has been handed over; then
    ``on_end(job_record)``. Events come in index order, each once, none missed (the events
    recorded before the subscription are read back from the engine)."""

    def __init__(self, engine: Engine, job_id: str, on_events: Callable[[list[dict]], None],
                 on_end: Callable[[dict], None], rate: float = 10.0):
        self.engine, self.job_id = engine, job_id
        self.on_events, self.on_end = on_events, on_end
        self.interval = 1.0 / rate
        self._queue: queue.Queue = queue.Queue()
        self._stop = threading.Event()
        self._next = 0
        self._unsubscribe = engine.subscribe(self._queue.put, job_id)
        self._thread = threading.Thread(target=self._run, name=f"gui-follow-{job_id[:8]}", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._unsubscribe()

    def _take(self) -> list[dict]:
        events = []
        if self._next == 0:
            events = [dict(e, job_id=self.job_id) for e in self.engine.events(self.job_id, after=-1, limit=100_000)]
        while True:
            try:
                events.append(self._queue.get_nowait())
            except queue.Empty:
                break
        fresh = []
        for event in sorted(events, key=lambda e: e["index"]):
            if event["index"] >= self._next:
                fresh.append(event)
                self._next = event["index"] + 1
        return fresh

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                started = time.monotonic()
                events = self._take()
                if events:
                    self.on_events(events)
                if any(e["type"] == "state" and e["data"].get("state") in FINAL_STATES for e in events):
                    self._unsubscribe()
                    self.on_end(self.engine.job(self.job_id))
                    return
                self._stop.wait(max(0.0, self.interval - (time.monotonic() - started)))
        except Exception:
            log.exception("following job %s", self.job_id)
