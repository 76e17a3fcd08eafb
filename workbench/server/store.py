"""Persistence for the server: user scenes, jobs, their events and artefacts, in SQLite.

One database file ``workbench.sqlite3`` (WAL mode, so readers never wait for the writer) and
one folder of artefact files per job under the data directory (default
``~/.local/share/workbench``, or ``$WORKBENCH_DATA_DIR``). Threads borrow connections from
one pool of at most :data:`MAX_CONNECTIONS` for each read or transaction, so the open files
stay bounded however many threads the server runs (docs/security.md#open-files). Built-in
scenes (``scenes/*.yaml``) are listed next to the user's but are read-only. Opening a store marks the jobs a previous server left ``queued`` or ``running``
as ``interrupted``. Every event is handed to ``store.on_event`` (the engine's fan-out) right
after its transaction commits, under the write lock, so listeners see each job's events in
index order. A write the file system refuses (read-only, full, vanished) raises
:class:`StoreUnavailableError` with a plain message, logs it, and shows in :meth:`Store.health`.

Example::

    store = Store("/tmp/wb")
    store.create_scene(scene)              # a workbench.scenes.schema.Scene; its name is its id
    job = store.create_job("plan", {"time_limit": 1.0}, scene_data, scene_id="kr16_cell_pillar")
    store.add_event(job["id"], "progress", {"fraction": 0.5})
"""

from __future__ import annotations

import json
import logging
import os
import re
import sqlite3
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from workbench.paths import SCENES_DIR
from workbench.scenes.files import load_scene
from workbench.scenes.schema import Scene, SceneError, parse_scene
from workbench.server.jobs import FINAL_STATES, JobState

log = logging.getLogger("workbench.server.store")

SCHEMA_VERSION = 2  # 2: users; owners of jobs and scenes; shared scenes
DEFAULT_DATA_DIR = Path(os.environ.get("WORKBENCH_DATA_DIR", Path.home() / ".local" / "share" / "workbench"))
MAX_CONNECTIONS = 4  # each holds three files (database, WAL, shared memory)
MAX_INDEX = 2**62  # event indices and offsets beyond this are clamped (SQLite integers are 64-bit)
SCENE_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")
ARTEFACT_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,127}$")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS scenes (
    id TEXT PRIMARY KEY, data TEXT NOT NULL, created REAL NOT NULL, updated REAL NOT NULL);
CREATE TABLE IF NOT EXISTS jobs (
    id TEXT PRIMARY KEY, kind TEXT NOT NULL, scene_id TEXT, scene TEXT, params TEXT NOT NULL,
    state TEXT NOT NULL, progress TEXT NOT NULL DEFAULT '{}', result TEXT, summary TEXT,
    error TEXT, created REAL NOT NULL, started REAL, finished REAL, events INTEGER NOT NULL DEFAULT 0);
CREATE INDEX IF NOT EXISTS jobs_by_created ON jobs (created);
CREATE INDEX IF NOT EXISTS jobs_by_state ON jobs (state);
CREATE TABLE IF NOT EXISTS events (
    job_id TEXT NOT NULL, idx INTEGER NOT NULL, type TEXT NOT NULL, data TEXT NOT NULL,
    created REAL NOT NULL, PRIMARY KEY (job_id, idx));
CREATE TABLE IF NOT EXISTS artefacts (
    job_id TEXT NOT NULL, name TEXT NOT NULL, media_type TEXT NOT NULL, size INTEGER NOT NULL,
    created REAL NOT NULL, PRIMARY KEY (job_id, name));
CREATE TABLE IF NOT EXISTS users (
    name TEXT PRIMARY KEY, token_hash TEXT NOT NULL UNIQUE, role TEXT NOT NULL, created REAL NOT NULL);
"""
# Columns added after version 1 (a version-1 database gains them when it is opened): the owner
# of a job or stored scene (NULL: made without users, by whoever ran the server), and whether
# a scene is shared read-only with every user.
_ADDED_COLUMNS = (("jobs", "owner", "TEXT"), ("scenes", "owner", "TEXT"), ("scenes", "shared", "INTEGER NOT NULL DEFAULT 0"))


class StoreError(Exception):
    """Base of the store's errors; the message names the resource."""


class NotFoundError(StoreError, KeyError):
    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class ConflictError(StoreError):
    """The resource exists already, is read-only, or is in the wrong state."""


class StoreUnavailableError(StoreError):
    """The database cannot be written (read-only, full or vanished file system)."""


def _now() -> float:
    return time.time()


def _iso(timestamp: float | None) -> str | None:
    if timestamp is None:
        return None
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(timestamp)) + f".{int(timestamp % 1 * 1000):03d}Z"


def summarise_result(result: dict | None, limit: int = 12) -> dict:
    """The scalar top-level fields of a result (status, path length, ...) for job lists."""
    if not isinstance(result, dict):
        return {}
    scalars = {k: v for k, v in result.items()
               if isinstance(v, (int, float, bool)) or (isinstance(v, str) and len(v) <= 200)}
    return dict(list(scalars.items())[:limit])


class Store:
    """SQLite database and artefact folder of one data directory (thread-safe)."""

    def __init__(self, data_dir: str | Path | None = None, builtin_scenes_dir: Path = SCENES_DIR,
                 mark_interrupted: bool = True):
        self.data_dir = Path(data_dir if data_dir is not None else DEFAULT_DATA_DIR).expanduser().resolve()
        self.data_dir.mkdir(parents=True, exist_ok=True)
        self.artefacts_dir = self.data_dir / "artefacts"
        self.artefacts_dir.mkdir(exist_ok=True)
        self.uploads_dir = self.data_dir / "uploads"  # where user scenes' relative paths start
        self.path = self.data_dir / "workbench.sqlite3"
        self.builtin_scenes_dir = Path(builtin_scenes_dir)
        self._local = threading.local()  # the connection a thread holds, its events to publish
        self._idle: list[sqlite3.Connection] = []
        self._open_connections: set[sqlite3.Connection] = set()
        self._connections_lock = threading.Lock()
        self._connection_slots = threading.BoundedSemaphore(MAX_CONNECTIONS)
        self._write_lock = threading.RLock()
        self._builtin_cache: dict[Path, tuple[int, Scene]] = {}
        self.on_event: Callable[[dict], None] | None = None
        self.write_error: str | None = None  # the last write the file system refused, until one succeeds
        with self._write_lock, self._read() as db:
            db.executescript(_SCHEMA)
            for table, column, kind in _ADDED_COLUMNS:
                if column not in {row["name"] for row in db.execute(f"PRAGMA table_info({table})")}:
                    db.execute(f"ALTER TABLE {table} ADD COLUMN {column} {kind}")
            db.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
            db.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),))
        self.interrupted_at_open = self.mark_interrupted("the server stopped before the job finished") \
            if mark_interrupted else []

    # ------------------------------------------------------------------ connections
    def _open(self) -> sqlite3.Connection:
        db = sqlite3.connect(self.path, timeout=10.0, check_same_thread=False, isolation_level=None)
        db.row_factory = sqlite3.Row
        db.execute("PRAGMA journal_mode=WAL")
        db.execute("PRAGMA synchronous=NORMAL")
        db.execute("PRAGMA busy_timeout=10000")
        return db

    @contextmanager
    def _read(self) -> Iterator[sqlite3.Connection]:
        """A connection of the pool for this thread (``with self._read() as db``); a thread
        that holds one already (inside a transaction) uses it again."""
        held = getattr(self._local, "held", None)
        if held is not None:
            yield held
            return
        self._connection_slots.acquire()
        try:
            with self._connections_lock:
                db = self._idle.pop() if self._idle else None
            if db is None:
                db = self._open()
                with self._connections_lock:
                    self._open_connections.add(db)
            self._local.held = db
            try:
                yield db
            finally:
                self._local.held = None
                with self._connections_lock:
                    if db in self._open_connections:
                        self._idle.append(db)
                    else:  # the store was closed meanwhile
                        db.close()
        finally:
            self._connection_slots.release()

    def _db(self) -> _Transaction:
        """A write transaction: ``with self._db() as db: ...``."""
        return _Transaction(self)

    def health(self) -> dict:
        """``{"writable": bool, "error": the last refused write or None}``."""
        return {"writable": self.write_error is None, "error": self.write_error}

    def open_connections(self) -> int:
        """How many database connections the pool holds open (at most :data:`MAX_CONNECTIONS`)."""
        with self._connections_lock:
            return len(self._open_connections)

    def close(self) -> None:
        """Close the idle connections now, those in use when they are given back."""
        with self._connections_lock:
            for db in self._idle:
                try:
                    db.close()
                except sqlite3.Error:
                    pass
            self._idle.clear()
            self._open_connections.clear()

    # ------------------------------------------------------------------ scenes
    def builtin_scenes(self) -> dict[str, Path]:
        found = {}
        for pattern in ("*.yaml", "*.json"):
            for path in sorted(self.builtin_scenes_dir.glob(pattern)):
                found.setdefault(path.stem, path)
        return found

    def _builtin(self, path: Path) -> Scene:
        """A built-in scene, parsed once per version of its file (YAML parsing takes ms)."""
        stamp = path.stat().st_mtime_ns
        cached = self._builtin_cache.get(path)
        if cached is None or cached[0] != stamp:
            cached = (stamp, load_scene(path))
            self._builtin_cache[path] = cached
        return cached[1]

    def list_scenes(self, limit: int = 100, offset: int = 0, visible_to: str | None = None) -> tuple[list[dict], int]:
        """One page of summaries (no bodies): built-in scenes first, then the stored ones by id;
        and the number of scenes in all. ``visible_to``: only the stored scenes that user owns
        or that are shared (None: all)."""
        builtin = self.builtin_scenes()
        visible, arguments = ("", ()) if visible_to is None else ("WHERE owner = ? OR shared = 1", (visible_to,))
        with self._read() as db:
            user_count = db.execute(f"SELECT COUNT(*) FROM scenes {visible}", arguments).fetchone()[0]
        offset, limit = min(offset, MAX_INDEX), min(limit, MAX_INDEX)
        listed = []
        for scene_id, path in list(builtin.items())[offset:offset + limit]:
            try:
                scene = self._builtin(path)
            except SceneError as error:
                listed.append({"id": scene_id, "builtin": True, "name": scene_id, "error": str(error)})
                continue
            listed.append({"id": scene_id, "builtin": True, "name": scene.name, "description": scene.description,
                           "robot": scene.robot.urdf, "obstacles": len(scene.obstacles),
                           "created_at": None, "updated_at": None, "owner": None, "shared": True})
        remaining = limit - len(listed)
        if remaining > 0:
            with self._read() as db:
                rows = db.execute(
                    "SELECT id, json_extract(data, '$.name') AS name, json_extract(data, '$.description') AS description, "
                    "json_extract(data, '$.robot.urdf') AS robot, json_array_length(data, '$.obstacles') AS obstacles, "
                    f"created, updated, owner, shared FROM scenes {visible} ORDER BY id LIMIT ? OFFSET ?",
                    (*arguments, remaining, max(0, offset - len(builtin)))).fetchall()
            listed += [{"id": r["id"], "builtin": False, "name": r["name"] or r["id"], "description": r["description"] or "",
                        "robot": r["robot"], "obstacles": r["obstacles"] or 0, "created_at": _iso(r["created"]),
                        "updated_at": _iso(r["updated"]), "owner": r["owner"], "shared": bool(r["shared"])}
                       for r in rows]
        return listed, len(builtin) + user_count

    def get_scene(self, scene_id: str) -> dict:
        """``{"id", "builtin", "scene": data, ...}``; raises :class:`NotFoundError`."""
        builtin = self.builtin_scenes().get(scene_id)
        if builtin is not None:
            scene = self._builtin(builtin)
            return {"id": scene_id, "builtin": True, "scene": scene.model_dump(mode="json", exclude_none=True),
                    "created_at": None, "updated_at": None, "owner": None, "shared": True}
        with self._read() as db:
            row = db.execute("SELECT * FROM scenes WHERE id = ?", (scene_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"scene {scene_id!r} not found")
        return {"id": scene_id, "builtin": False, "scene": json.loads(row["data"]),
                "created_at": _iso(row["created"]), "updated_at": _iso(row["updated"]), "owner": row["owner"],
                "shared": bool(row["shared"])}

    def load_scene(self, scene_id: str) -> Scene:
        """The :class:`Scene` of a built-in or user scene id."""
        builtin = self.builtin_scenes().get(scene_id)
        if builtin is not None:
            return self._builtin(builtin)
        return parse_scene(self.get_scene(scene_id)["scene"], source=f"scene {scene_id!r}", folder=self.uploads_dir)

    def _writable_scene_data(self, scene_id: str, scene: Scene) -> str:
        """The JSON to store for a user scene; built-in ids are read-only."""
        self._check_scene_id(scene_id)
        if scene_id in self.builtin_scenes():
            raise ConflictError(f"scene {scene_id!r} is a built-in scene (read-only); choose another name")
        return json.dumps(scene.model_dump(mode="json", exclude_none=True))

    def create_scene(self, scene: Scene, scene_id: str | None = None, owner: str | None = None) -> dict:
        scene_id = scene_id or scene.name
        data = self._writable_scene_data(scene_id, scene)
        now = _now()
        with self._db() as db:
            try:
                db.execute("INSERT INTO scenes (id, data, created, updated, owner) VALUES (?, ?, ?, ?, ?)",
                           (scene_id, data, now, now, owner))
            except sqlite3.IntegrityError:
                raise ConflictError(f"scene {scene_id!r} exists already; use PUT to replace it") from None
        return self.get_scene(scene_id)

    def put_scene(self, scene_id: str, scene: Scene, owner: str | None = None) -> tuple[dict, bool]:
        """Create or replace a user scene (a replaced one keeps its owner); returns (record, created)."""
        data = self._writable_scene_data(scene_id, scene)
        now = _now()
        with self._db() as db:
            updated = db.execute("UPDATE scenes SET data = ?, updated = ? WHERE id = ?", (data, now, scene_id)).rowcount
            if not updated:
                db.execute("INSERT INTO scenes (id, data, created, updated, owner) VALUES (?, ?, ?, ?, ?)",
                           (scene_id, data, now, now, owner))
        return self.get_scene(scene_id), not updated

    def set_scene_shared(self, scene_id: str, shared: bool) -> dict:
        """Share a stored scene read-only with every user (or stop)."""
        with self._db() as db:
            if not db.execute("UPDATE scenes SET shared = ? WHERE id = ?", (int(shared), scene_id)).rowcount:
                raise NotFoundError(f"scene {scene_id!r} not found")
        return self.get_scene(scene_id)

    def delete_scene(self, scene_id: str) -> None:
        if scene_id in self.builtin_scenes():
            raise ConflictError(f"scene {scene_id!r} is a built-in scene and read-only")
        with self._db() as db:
            if not db.execute("DELETE FROM scenes WHERE id = ?", (scene_id,)).rowcount:
                raise NotFoundError(f"scene {scene_id!r} not found")

    @staticmethod
    def _check_scene_id(scene_id: str) -> None:
        if not SCENE_ID.match(scene_id):
            raise SceneError(f"scene id {scene_id!r}: use 1-64 letters, digits, '_', '-' or '.', "
                             "starting with a letter or digit")

    # ------------------------------------------------------------------ users
    def add_user(self, name: str, token_hash: str, role: str) -> None:
        with self._db() as db:
            try:
                db.execute("INSERT INTO users VALUES (?, ?, ?, ?)", (name, token_hash, role, _now()))
            except sqlite3.IntegrityError:
                raise ConflictError(f"user {name!r} exists already") from None

    def set_user(self, name: str, token_hash: str | None = None, role: str | None = None) -> None:
        with self._db() as db:
            if token_hash is not None:
                changed = db.execute("UPDATE users SET token_hash = ? WHERE name = ?", (token_hash, name)).rowcount
            if role is not None:
                changed = db.execute("UPDATE users SET role = ? WHERE name = ?", (role, name)).rowcount
            if not changed:
                raise NotFoundError(f"user {name!r} not found")

    def remove_user(self, name: str) -> None:
        with self._db() as db:
            if not db.execute("DELETE FROM users WHERE name = ?", (name,)).rowcount:
                raise NotFoundError(f"user {name!r} not found")

    def user_by_token_hash(self, token_hash: str) -> dict | None:
        with self._read() as db:
            row = db.execute("SELECT name, role FROM users WHERE token_hash = ?", (token_hash,)).fetchone()
        return None if row is None else {"name": row["name"], "role": row["role"]}

    def list_users(self) -> list[dict]:
        with self._read() as db:
            rows = db.execute("SELECT name, role, created FROM users ORDER BY name").fetchall()
        return [{"name": r["name"], "role": r["role"], "created_at": _iso(r["created"])} for r in rows]

    def user_count(self) -> int:
        with self._read() as db:
            return db.execute("SELECT COUNT(*) FROM users").fetchone()[0]

    # ------------------------------------------------------------------ jobs
    def create_job(self, kind: str, params: dict, scene: dict | None = None, scene_id: str | None = None,
                   owner: str | None = None) -> dict:
        job_id = uuid.uuid4().hex[:16]
        now = _now()
        with self._db() as db:
            db.execute("INSERT INTO jobs (id, kind, scene_id, scene, params, state, created, owner) "
                       "VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                       (job_id, kind, scene_id, None if scene is None else json.dumps(scene), json.dumps(params),
                        JobState.QUEUED, now, owner))
            self._insert_event(db, job_id, "state", {"state": JobState.QUEUED}, now)
        return self.get_job(job_id)

    def get_job(self, job_id: str) -> dict:
        with self._read() as db:
            row = db.execute(
                "SELECT id, kind, scene_id, params, state, progress, summary, error, created, started, finished, events, "
                "owner FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"job {job_id!r} not found")
        job = self._job_record(row)
        job["artefacts"] = self.list_artefacts(job_id)
        return job

    def job_state(self, job_id: str) -> str:
        with self._read() as db:
            row = db.execute("SELECT state FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"job {job_id!r} not found")
        return row["state"]

    def job_input(self, job_id: str) -> tuple[str, dict, dict | None]:
        """(kind, params, scene data) of a job, as the engine hands them to a worker."""
        with self._read() as db:
            row = db.execute("SELECT kind, params, scene FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"job {job_id!r} not found")
        return row["kind"], json.loads(row["params"]), None if row["scene"] is None else json.loads(row["scene"])

    def job_owner(self, job_id: str) -> str | None:
        with self._read() as db:
            row = db.execute("SELECT owner FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"job {job_id!r} not found")
        return row["owner"]

    def list_jobs(self, limit: int = 50, offset: int = 0, state: str | None = None, kind: str | None = None,
                  owner: str | None = None) -> list[dict]:
        """Newest first; ``owner``: only that user's jobs (None: everybody's)."""
        where, args = [], []
        if owner is not None:
            where.append("owner = ?")
            args.append(owner)
        if state is not None:
            where.append("state = ?")
            args.append(state)
        if kind is not None:
            where.append("kind = ?")
            args.append(kind)
        clause = f"WHERE {' AND '.join(where)}" if where else ""
        with self._read() as db:
            rows = db.execute(
                "SELECT id, kind, scene_id, params, state, progress, summary, error, created, started, finished, events, "
                f"owner FROM jobs {clause} ORDER BY created DESC, rowid DESC LIMIT ? OFFSET ?", (*args, limit, offset)).fetchall()
        return [self._job_record(row) for row in rows]

    @staticmethod
    def _job_record(row: sqlite3.Row) -> dict:
        started, finished = row["started"], row["finished"]
        return {
            "id": row["id"], "kind": row["kind"], "scene": row["scene_id"], "state": row["state"],
            "params": json.loads(row["params"]), "progress": json.loads(row["progress"]),
            "summary": json.loads(row["summary"]) if row["summary"] else {}, "error": row["error"],
            "created_at": _iso(row["created"]), "started_at": _iso(started), "finished_at": _iso(finished),
            "duration_s": None if started is None or finished is None else round(finished - started, 4),
            "event_count": row["events"], "owner": row["owner"],
        }

    def set_running(self, job_id: str) -> bool:
        """queued -> running; False if the job is no longer queued (cancelled meanwhile)."""
        now = _now()
        with self._db() as db:
            changed = db.execute("UPDATE jobs SET state = ?, started = ? WHERE id = ? AND state = ?",
                                 (JobState.RUNNING, now, job_id, JobState.QUEUED)).rowcount
            if changed:
                self._insert_event(db, job_id, "state", {"state": JobState.RUNNING}, now)
        return bool(changed)

    def finish_job(self, job_id: str, state: str, result_json: str | None = None, error: str | None = None) -> bool:
        """Move an active job to a final state (with its result JSON text and error), and
        append the final ``state`` event. False if the job had finished already."""
        if state not in FINAL_STATES:
            raise ValueError(f"not a final state: {state!r}")
        now = _now()
        summary = summarise_result(json.loads(result_json)) if result_json else {}
        with self._db() as db:
            # a job that did not succeed never shows all of its work done
            changed = db.execute(
                "UPDATE jobs SET state = ?, result = ?, summary = ?, error = ?, finished = ?, progress = CASE "
                "WHEN ? != 'succeeded' AND json_extract(progress, '$.fraction') >= 1 "
                "THEN json_set(progress, '$.fraction', 0.99) ELSE progress END "
                "WHERE id = ? AND state IN ('queued', 'running')",
                (state, result_json, json.dumps(summary), error, now, state, job_id)).rowcount
            if changed:
                self._insert_event(db, job_id, "state", {"state": state, "error": error, "summary": summary}, now)
        return bool(changed)

    def mark_interrupted(self, reason: str) -> list[str]:
        """Every queued or running job becomes ``interrupted``; returns their ids."""
        with self._read() as db:
            ids = [row["id"] for row in db.execute("SELECT id FROM jobs WHERE state IN ('queued', 'running')")]
        for job_id in ids:
            self.finish_job(job_id, JobState.INTERRUPTED, error=reason)
        return ids

    def get_result(self, job_id: str) -> dict | None:
        with self._read() as db:
            row = db.execute("SELECT result FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"job {job_id!r} not found")
        return None if row["result"] is None else json.loads(row["result"])

    # ------------------------------------------------------------------ events
    def add_event(self, job_id: str, event_type: str, data: Any, progress: Any = None, running_only: bool = False) -> int:
        """Append an event (``data``: JSON-able or JSON text); with ``progress`` also set the
        job's current progress, in the same transaction. Returns the event's index. With
        ``running_only`` an event of a job that is no longer running is dropped (returns -1):
        a job's last event stays its final ``state``."""
        with self._db() as db:
            if running_only:
                row = db.execute("SELECT state FROM jobs WHERE id = ?", (job_id,)).fetchone()
                if row is None or row["state"] != JobState.RUNNING:
                    return -1
            if progress is not None:
                text = progress if isinstance(progress, str) else json.dumps(progress)
                db.execute("UPDATE jobs SET progress = ? WHERE id = ?", (text, job_id))
            return self._insert_event(db, job_id, event_type, data, _now(), progress)

    def _insert_event(self, db: sqlite3.Connection, job_id: str, event_type: str, data: Any, now: float,
                      progress: Any = None) -> int:
        """Insert an event in the open transaction; it is published once that commits."""
        text = data if isinstance(data, str) else json.dumps(data, allow_nan=False)
        index = db.execute("SELECT events FROM jobs WHERE id = ?", (job_id,)).fetchone()[0]
        db.execute("INSERT INTO events VALUES (?, ?, ?, ?, ?)", (job_id, index, event_type, text, now))
        db.execute("UPDATE jobs SET events = ? WHERE id = ?", (index + 1, job_id))
        if self.on_event is not None:
            self._local.pending.append({"job_id": job_id, "index": index, "type": event_type,
                                        "data": json.loads(text) if isinstance(data, str) else data,
                                        "progress": progress})
        return index

    def events_since(self, job_id: str, after: int = -1, limit: int = 1000) -> tuple[list[dict], str, int]:
        """(events with index > ``after``, oldest first, as ``{"index", "type", "data",
        "time"}``; the job's state; its event count) in one read."""
        with self._read() as db:
            row = db.execute("SELECT state, events FROM jobs WHERE id = ?", (job_id,)).fetchone()
            if row is None:
                raise NotFoundError(f"job {job_id!r} not found")
            rows = db.execute(
                "SELECT idx, type, data, created FROM events WHERE job_id = ? AND idx > ? ORDER BY idx LIMIT ?",
                (job_id, max(-1, min(after, MAX_INDEX)), max(0, min(limit, MAX_INDEX)))).fetchall()
        events = [{"index": r["idx"], "type": r["type"], "data": json.loads(r["data"]), "time": r["created"]}
                  for r in rows]
        return events, row["state"], row["events"]

    # ------------------------------------------------------------------ artefacts
    def artefact_dir(self, job_id: str) -> Path:
        return self.artefacts_dir / job_id

    def add_artefact(self, job_id: str, name: str, media_type: str = "application/octet-stream") -> dict:
        """Record a file the job wrote (atomically) into :meth:`artefact_dir`."""
        if not ARTEFACT_NAME.match(name):
            raise ValueError(f"artefact name {name!r}: letters, digits, '_', '-', '.' only")
        path = self.artefact_dir(job_id) / name
        size = path.stat().st_size
        with self._db() as db:
            db.execute("INSERT OR REPLACE INTO artefacts VALUES (?, ?, ?, ?, ?)", (job_id, name, media_type, size, _now()))
        return {"name": name, "media_type": media_type, "size": size}

    def list_artefacts(self, job_id: str) -> list[dict]:
        with self._read() as db:
            rows = db.execute("SELECT name, media_type, size FROM artefacts WHERE job_id = ? ORDER BY name",
                              (job_id,)).fetchall()
        return [{"name": r["name"], "media_type": r["media_type"], "size": r["size"]} for r in rows]

    def artefact(self, job_id: str, name: str) -> tuple[Path, str]:
        with self._read() as db:
            row = db.execute("SELECT media_type FROM artefacts WHERE job_id = ? AND name = ?", (job_id, name)).fetchone()
        if row is None:
            raise NotFoundError(f"job {job_id!r} has no artefact {name!r}")
        return self.artefact_dir(job_id) / name, row["media_type"]


class _Transaction:
    """``with store._db() as db``: one write transaction under the store's write lock
    (SQLite allows one writer; the lock keeps this process's threads from retrying on
    SQLITE_BUSY). Events inserted in it are published after the commit, still under the lock,
    so that every listener sees them in order. A refused write becomes
    :class:`StoreUnavailableError`."""

    def __init__(self, store: Store):
        self._store = store
        self._borrowed = store._read()
        self._db: sqlite3.Connection | None = None

    def __enter__(self) -> sqlite3.Connection:
        self._store._write_lock.acquire()
        self._store._local.pending = []
        try:
            self._db = self._borrowed.__enter__()
            self._db.execute("BEGIN IMMEDIATE")
        except BaseException as error:
            if self._db is not None:
                self._borrowed.__exit__(None, None, None)
            self._store._write_lock.release()
            self._refused(error)
            raise
        return self._db

    def __exit__(self, kind, value, traceback) -> None:
        store = self._store
        try:
            try:
                self._db.execute("COMMIT" if kind is None else "ROLLBACK")
            except sqlite3.Error as error:
                if kind is None:
                    self._rollback()
                    self._refused(error)
                    raise
            if kind is not None:
                self._refused(value)
                return
            if store.write_error is not None:
                log.warning("the store writes again")
                store.write_error = None
            for event in store._local.pending:
                store.on_event(event)
        finally:
            store._local.pending = []
            self._borrowed.__exit__(None, None, None)
            store._write_lock.release()

    def _rollback(self) -> None:
        try:
            self._db.execute("ROLLBACK")
        except sqlite3.Error:
            pass

    def _refused(self, error: BaseException | None) -> None:
        """Turn a refused write into :class:`StoreUnavailableError` (with a log line)."""
        if isinstance(error, (sqlite3.OperationalError, sqlite3.DatabaseError)) and not isinstance(
                error, sqlite3.IntegrityError):
            message = f"the server cannot write its database ({error})"
            if self._store.write_error != message:
                log.error("store: %s", message)
            self._store.write_error = message
            raise StoreUnavailableError(message + "; see the server log") from None
