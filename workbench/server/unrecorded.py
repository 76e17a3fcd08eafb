"""Final states of jobs that the store could not write (full or read-only file system).

A job that ends while the store refuses writes would otherwise stay ``running`` for good. The
engine hands its final write here instead: it is retried after :data:`RETRY_S`; when every
retry failed the job is marked in memory, ``failed`` (a success whose result could not be
kept) or the state it ended in (``cancelled``, ``interrupted``, ``failed``), with an error that
says so. Reads through the engine (``/api/jobs``, event streams, ``wait``) show that state, a
final ``state`` event goes to the subscribers, and the marked state is written every
:data:`LATER_RETRY_S` until the store takes it (docs/security.md#when-the-store-cannot-write).
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass

from workbench.server.jobs import JobState
from workbench.server.store import Store, StoreUnavailableError

log = logging.getLogger("workbench.server.unrecorded")

RETRY_S = (0.5, 1.0, 2.0)  # delays of the retries of the job's own final write
LATER_RETRY_S = 5.0  # then, the marked state is written this often until it is recorded


@dataclass
class _Unrecorded:
    state: JobState
    result_text: str | None
    error: str | None
    attempts: int
    next_try: float
    marked: bool = False  # every retry failed: the state above is the one shown in memory
    event_index: int = 0  # the final state event's index when it is shown from memory


class UnrecordedFinals:
    """The final writes the store refused, retried from the engine's pump (:meth:`retry_due`)."""

    def __init__(self, store: Store):
        self.store = store
        self._jobs: dict[str, _Unrecorded] = {}
        self._lock = threading.Lock()

    def finish(self, job_id: str, state: JobState, result_text: str | None, error: str | None) -> bool:
        """Record a job's final state; False (and kept for retries) if the store refused it."""
        try:
            self.store.finish_job(job_id, state, result_text, error)
            return True
        except StoreUnavailableError as refused:
            log.error("job %s ended %s but the store could not record it (%s); retrying", job_id, state, refused)
            with self._lock:
                self._jobs.setdefault(job_id, _Unrecorded(state, result_text, error, 0, time.monotonic() + RETRY_S[0]))
            return False

    def pending(self, job_id: str) -> bool:
        with self._lock:
            return job_id in self._jobs

    def retry_due(self) -> list[dict]:
        """Retry the writes that are due; returns the final ``state`` events of the jobs marked
        in memory just now (for the engine to publish)."""
        now = time.monotonic()
        with self._lock:
            due = [(job_id, entry) for job_id, entry in self._jobs.items() if entry.next_try <= now]
        marked_now = []
        for job_id, entry in due:
            try:
                self.store.finish_job(job_id, entry.state, entry.result_text, entry.error)
            except StoreUnavailableError as refused:
                entry.attempts += 1
                if not entry.marked and entry.attempts >= len(RETRY_S):
                    self._mark(job_id, entry, str(refused))
                    marked_now.append(self.final_event(job_id))
                delay = LATER_RETRY_S if entry.marked else RETRY_S[entry.attempts]
                entry.next_try = time.monotonic() + delay
                continue
            except Exception:  # a vanished job, a broken record: stop retrying, say so
                log.exception("job %s: its final state cannot be recorded", job_id)
            with self._lock:
                self._jobs.pop(job_id, None)
        return [event for event in marked_now if event is not None]

    def _mark(self, job_id: str, entry: _Unrecorded, reason: str) -> None:
        lost = " and its result is lost" if entry.state == JobState.SUCCEEDED else ""
        note = f"the job ended {entry.state} but the server could not record it ({reason}){lost}"
        entry.error = f"{entry.error}; {note}" if entry.error and entry.state != JobState.SUCCEEDED else note
        if entry.state == JobState.SUCCEEDED:
            entry.state, entry.result_text = JobState.FAILED, None
        try:
            entry.event_index = self.store.events_since(job_id, after=2**62)[2]
        except Exception:  # noqa: BLE001 (the index only orders the event; reads rarely fail)
            entry.event_index = 0
        entry.marked = True
        log.error("job %s is marked %s in memory: %s", job_id, entry.state, note)

    def _marked(self, job_id: str) -> _Unrecorded | None:
        with self._lock:
            entry = self._jobs.get(job_id)
        return entry if entry is not None and entry.marked else None

    def state(self, job_id: str, stored: str) -> str:
        """The state to show: the marked one, else the stored one."""
        entry = self._marked(job_id)
        return stored if entry is None else entry.state

    def overlay(self, job: dict) -> dict:
        """A job record from the store with the marked state and error, if any."""
        entry = self._marked(job["id"])
        if entry is None:
            return job
        return {**job, "state": str(entry.state), "error": entry.error}

    def final_event(self, job_id: str) -> dict | None:
        """The final ``state`` event of a marked job, as the store would have recorded it."""
        entry = self._marked(job_id)
        if entry is None:
            return None
        return {"job_id": job_id, "index": entry.event_index, "type": "state",
                "data": {"state": str(entry.state), "error": entry.error, "summary": {}},
                "progress": None, "time": time.time()}
