"""Persistence for the server: user scenes, jobs, their events and artefacts, in SQLite.

One database file ``workbench.sqlite3`` (WAL mode, so readers never wait for the writer) and
one folder of artefact files per job under the data directory (default
``~/.local/share/workbench``, or ``$WORKBENCH_DATA_DIR``). Each thread gets its own
connection. Built-in scenes (``scenes/*.yaml``) are listed next to the user's but are
read-only. Opening a store marks the jobs a previous server left ``queued`` or ``running``
as ``interrupted``.

Example::

    store = Store("/tmp/wb")
    store.create_scene(scene)              # a workbench.scenes.schema.Scene; its name is its id
    job = store.create_job("plan", {"time_limit": 1.0}, scene_data, scene_id="kr16_cell_pillar")
    store.add_event(job["id"], "progress", {"fraction": 0.5})
"""

from __future__ import annotations

import json
import os
import re
import sqlite3
import threading
import time
import uuid
from pathlib import Path
from typing import Any

from workbench.paths import SCENES_DIR
from workbench.scenes.files import load_scene
from workbench.scenes.schema import Scene, SceneError, parse_scene

SCHEMA_VERSION = 1
DEFAULT_DATA_DIR = Path(os.environ.get("WORKBENCH_DATA_DIR", Path.home() / ".local" / "share" / "workbench"))
FINAL_STATES = frozenset({"succeeded", "failed", "cancelled", "interrupted"})
ACTIVE_STATES = frozenset({"queued", "running"})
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
"""


class StoreError(Exception):
    """Base of the store's errors; the message names the resource."""


class NotFoundError(StoreError, KeyError):
    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class ConflictError(StoreError):
    """The resource exists already, is read-only, or is in the wrong state."""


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
        self.path = self.data_dir / "workbench.sqlite3"
        self.builtin_scenes_dir = Path(builtin_scenes_dir)
        self._local = threading.local()
        self._connections: list[sqlite3.Connection] = []
        self._connections_lock = threading.Lock()
        self._write_lock = threading.RLock()
        self._builtin_cache: dict[Path, tuple[int, Scene]] = {}
        with self._write_lock:
            db = self._connection()
            db.executescript(_SCHEMA)
            db.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
        self.interrupted_at_open = self.mark_interrupted("the server stopped before the job finished") \
            if mark_interrupted else []

    # ------------------------------------------------------------------ connections
    def _connection(self) -> sqlite3.Connection:
        db = getattr(self._local, "db", None)
        if db is None:
            db = sqlite3.connect(self.path, timeout=10.0, check_same_thread=False, isolation_level=None)
            db.row_factory = sqlite3.Row
            db.execute("PRAGMA journal_mode=WAL")
            db.execute("PRAGMA synchronous=NORMAL")
            db.execute("PRAGMA busy_timeout=10000")
            self._local.db = db
            with self._connections_lock:
                self._connections.append(db)
        return db

    def _read(self) -> sqlite3.Connection:
        return self._connection()

    def _db(self) -> "_Transaction":
        """A write transaction: ``with self._db() as db: ...``."""
        return _Transaction(self._connection(), self._write_lock)

    def close(self) -> None:
        with self._connections_lock:
            for db in self._connections:
                try:
                    db.close()
                except sqlite3.Error:
                    pass
            self._connections.clear()
        self._local = threading.local()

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

    def list_scenes(self) -> list[dict]:
        """Built-in scenes first, then the user's, as summaries (no obstacles)."""
        listed = []
        for scene_id, path in self.builtin_scenes().items():
            try:
                scene = self._builtin(path)
            except SceneError as error:
                listed.append({"id": scene_id, "builtin": True, "name": scene_id, "error": str(error)})
                continue
            listed.append(self._scene_summary(scene_id, scene.model_dump(mode="json"), True, None, None))
        for row in self._read().execute("SELECT * FROM scenes ORDER BY id"):
            listed.append(self._scene_summary(row["id"], json.loads(row["data"]), False, row["created"], row["updated"]))
        return listed

    @staticmethod
    def _scene_summary(scene_id: str, data: dict, builtin: bool, created, updated) -> dict:
        return {"id": scene_id, "builtin": builtin, "name": data.get("name", scene_id),
                "description": data.get("description", ""), "robot": data.get("robot", {}).get("urdf"),
                "obstacles": len(data.get("obstacles", [])), "created_at": _iso(created), "updated_at": _iso(updated)}

    def get_scene(self, scene_id: str) -> dict:
        """``{"id", "builtin", "scene": data, ...}``; raises :class:`NotFoundError`."""
        builtin = self.builtin_scenes().get(scene_id)
        if builtin is not None:
            scene = self._builtin(builtin)
            return {"id": scene_id, "builtin": True, "scene": scene.model_dump(mode="json", exclude_none=True),
                    "created_at": None, "updated_at": None}
        row = self._read().execute("SELECT * FROM scenes WHERE id = ?", (scene_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"scene {scene_id!r} not found")
        return {"id": scene_id, "builtin": False, "scene": json.loads(row["data"]),
                "created_at": _iso(row["created"]), "updated_at": _iso(row["updated"])}

    def load_scene(self, scene_id: str) -> Scene:
        """The :class:`Scene` of a built-in or user scene id."""
        builtin = self.builtin_scenes().get(scene_id)
        if builtin is not None:
            return self._builtin(builtin)
        return parse_scene(self.get_scene(scene_id)["scene"], source=f"scene {scene_id!r}")

    def _writable_scene_data(self, scene_id: str, scene: Scene) -> str:
        """The JSON to store for a user scene; built-in ids are read-only."""
        self._check_scene_id(scene_id)
        if scene_id in self.builtin_scenes():
            raise ConflictError(f"scene {scene_id!r} is a built-in scene (read-only); choose another name")
        return json.dumps(scene.model_dump(mode="json", exclude_none=True))

    def create_scene(self, scene: Scene, scene_id: str | None = None) -> dict:
        scene_id = scene_id or scene.name
        data = self._writable_scene_data(scene_id, scene)
        now = _now()
        with self._db() as db:
            try:
                db.execute("INSERT INTO scenes VALUES (?, ?, ?, ?)", (scene_id, data, now, now))
            except sqlite3.IntegrityError:
                raise ConflictError(f"scene {scene_id!r} exists already; use PUT to replace it") from None
        return self.get_scene(scene_id)

    def put_scene(self, scene_id: str, scene: Scene) -> tuple[dict, bool]:
        """Create or replace a user scene; returns (record, created)."""
        data = self._writable_scene_data(scene_id, scene)
        now = _now()
        with self._db() as db:
            updated = db.execute("UPDATE scenes SET data = ?, updated = ? WHERE id = ?", (data, now, scene_id)).rowcount
            if not updated:
                db.execute("INSERT INTO scenes VALUES (?, ?, ?, ?)", (scene_id, data, now, now))
        return self.get_scene(scene_id), not updated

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

    # ------------------------------------------------------------------ jobs
    def create_job(self, kind: str, params: dict, scene: dict | None = None, scene_id: str | None = None) -> dict:
        job_id = uuid.uuid4().hex[:16]
        now = _now()
        with self._db() as db:
            db.execute("INSERT INTO jobs (id, kind, scene_id, scene, params, state, created) VALUES (?, ?, ?, ?, ?, ?, ?)",
                       (job_id, kind, scene_id, None if scene is None else json.dumps(scene), json.dumps(params),
                        "queued", now))
            self._insert_event(db, job_id, "state", {"state": "queued"}, now)
        return self.get_job(job_id)

    def get_job(self, job_id: str) -> dict:
        row = self._read().execute(
            "SELECT id, kind, scene_id, params, state, progress, summary, error, created, started, finished, events "
            "FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"job {job_id!r} not found")
        job = self._job_record(row)
        job["artefacts"] = self.list_artefacts(job_id)
        return job

    def job_state(self, job_id: str) -> str:
        row = self._read().execute("SELECT state FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"job {job_id!r} not found")
        return row["state"]

    def job_input(self, job_id: str) -> tuple[str, dict, dict | None]:
        """(kind, params, scene data) of a job, as the engine hands them to a worker."""
        row = self._read().execute("SELECT kind, params, scene FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"job {job_id!r} not found")
        return row["kind"], json.loads(row["params"]), None if row["scene"] is None else json.loads(row["scene"])

    def list_jobs(self, limit: int = 50, offset: int = 0, state: str | None = None, kind: str | None = None) -> list[dict]:
        """Newest first."""
        where, args = [], []
        if state is not None:
            where.append("state = ?")
            args.append(state)
        if kind is not None:
            where.append("kind = ?")
            args.append(kind)
        clause = f"WHERE {' AND '.join(where)}" if where else ""
        rows = self._read().execute(
            "SELECT id, kind, scene_id, params, state, progress, summary, error, created, started, finished, events "
            f"FROM jobs {clause} ORDER BY created DESC, rowid DESC LIMIT ? OFFSET ?", (*args, limit, offset))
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
            "event_count": row["events"],
        }

    def set_running(self, job_id: str) -> bool:
        """queued -> running; False if the job is no longer queued (cancelled meanwhile)."""
        now = _now()
        with self._db() as db:
            changed = db.execute("UPDATE jobs SET state = 'running', started = ? WHERE id = ? AND state = 'queued'",
                                 (now, job_id)).rowcount
            if changed:
                self._insert_event(db, job_id, "state", {"state": "running"}, now)
        return bool(changed)

    def finish_job(self, job_id: str, state: str, result_json: str | None = None, error: str | None = None) -> bool:
        """Move an active job to a final state (with its result JSON text and error), and
        append the final ``state`` event. False if the job had finished already."""
        if state not in FINAL_STATES:
            raise ValueError(f"not a final state: {state!r}")
        now = _now()
        summary = summarise_result(json.loads(result_json)) if result_json else {}
        with self._db() as db:
            changed = db.execute(
                "UPDATE jobs SET state = ?, result = ?, summary = ?, error = ?, finished = ? "
                "WHERE id = ? AND state IN ('queued', 'running')",
                (state, result_json, json.dumps(summary), error, now, job_id)).rowcount
            if changed:
                self._insert_event(db, job_id, "state", {"state": state, "error": error, "summary": summary}, now)
        return bool(changed)

    def mark_interrupted(self, reason: str) -> list[str]:
        """Every queued or running job becomes ``interrupted``; returns their ids."""
        ids = [row["id"] for row in self._read().execute("SELECT id FROM jobs WHERE state IN ('queued', 'running')")]
        for job_id in ids:
            self.finish_job(job_id, "interrupted", error=reason)
        return ids

    def get_result(self, job_id: str) -> dict | None:
        row = self._read().execute("SELECT result FROM jobs WHERE id = ?", (job_id,)).fetchone()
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
                if row is None or row["state"] != "running":
                    return -1
            if progress is not None:
                text = progress if isinstance(progress, str) else json.dumps(progress)
                db.execute("UPDATE jobs SET progress = ? WHERE id = ?", (text, job_id))
            return self._insert_event(db, job_id, event_type, data, _now())

    @staticmethod
    def _insert_event(db: sqlite3.Connection, job_id: str, event_type: str, data: Any, now: float) -> int:
        text = data if isinstance(data, str) else json.dumps(data, allow_nan=False)
        index = db.execute("SELECT events FROM jobs WHERE id = ?", (job_id,)).fetchone()[0]
        db.execute("INSERT INTO events VALUES (?, ?, ?, ?, ?)", (job_id, index, event_type, text, now))
        db.execute("UPDATE jobs SET events = ? WHERE id = ?", (index + 1, job_id))
        return index

    def events(self, job_id: str, after: int = -1, limit: int = 1000) -> list[dict]:
        """Events with index > ``after``, oldest first: ``{"index", "type", "data", "time"}``."""
        rows = self._read().execute(
            "SELECT idx, type, data, created FROM events WHERE job_id = ? AND idx > ? ORDER BY idx LIMIT ?",
            (job_id, after, limit))
        return [{"index": r["idx"], "type": r["type"], "data": json.loads(r["data"]), "time": r["created"]} for r in rows]

    def events_since(self, job_id: str, after: int = -1, limit: int = 1000) -> tuple[list[dict], str, int]:
        """(events after ``after``, the job's state, its event count) in one read."""
        db = self._read()
        row = db.execute("SELECT state, events FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"job {job_id!r} not found")
        return self.events(job_id, after, limit), row["state"], row["events"]

    def event_count(self, job_id: str) -> int:
        row = self._read().execute("SELECT events FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"job {job_id!r} not found")
        return row["events"]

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

    def write_artefact(self, job_id: str, name: str, data: str | bytes,
                       media_type: str = "application/octet-stream") -> dict:
        path = self.artefact_dir(job_id) / name
        write_atomically(path, data)
        return self.add_artefact(job_id, name, media_type)

    def list_artefacts(self, job_id: str) -> list[dict]:
        rows = self._read().execute("SELECT name, media_type, size FROM artefacts WHERE job_id = ? ORDER BY name", (job_id,))
        return [{"name": r["name"], "media_type": r["media_type"], "size": r["size"]} for r in rows]

    def artefact(self, job_id: str, name: str) -> tuple[Path, str]:
        row = self._read().execute("SELECT media_type FROM artefacts WHERE job_id = ? AND name = ?",
                                   (job_id, name)).fetchone()
        if row is None:
            raise NotFoundError(f"job {job_id!r} has no artefact {name!r}")
        return self.artefact_dir(job_id) / name, row["media_type"]


def write_atomically(path: Path, data: str | bytes) -> None:
    """Temporary file in the same folder, then ``os.replace``: readers never see half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    with open(tmp, "wb") as handle:
        handle.write(data.encode() if isinstance(data, str) else data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


class _Transaction:
    """``with store._db() as db``: one write transaction under the store's write lock
    (SQLite allows one writer; the lock keeps this process's threads from retrying on
    SQLITE_BUSY)."""

    def __init__(self, db: sqlite3.Connection, lock: threading.RLock):
        self._db = db
        self._lock = lock

    def __enter__(self) -> sqlite3.Connection:
        self._lock.acquire()
        try:
            self._db.execute("BEGIN IMMEDIATE")
        except BaseException:
            self._lock.release()
            raise
        return self._db

    def __exit__(self, kind, value, traceback) -> None:
        try:
            self._db.execute("COMMIT" if kind is None else "ROLLBACK")
        finally:
            self._lock.release()
