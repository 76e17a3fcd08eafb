"""The engine as one user sees it (docs/security.md#users): the same methods as
:class:`~workbench.server.engine.Engine`, each recording its owner or checking that the user
may read or change what it names. The API's routes and each user's 3D workbench get one of
these instead of the engine itself, so no route and no panel can forget a check.

What a user may see: their own jobs (with results, artefacts and events) and stored scenes,
the shared scenes and the built-in ones; an admin, and the one user of a server without
users (``user`` None), everything. A job or scene the user may not see is "not found" (404),
exactly as one that does not exist: no id tells another user's work apart from nothing. A
viewer changes nothing (403); a planner changes only what it owns (a shared scene of another
user: 403).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from workbench.server.engine import Engine
from workbench.server.jobs import NotAllowedError
from workbench.server.store import NotFoundError
from workbench.server.users import User


class UserEngine:
    """``Engine`` methods for ``user`` (None: every right, a server without users)."""

    def __init__(self, engine: Engine, user: User | None):
        self.engine, self.user = engine, user
        # what is the same for everybody
        self.kinds, self.limits, self.uploads, self.store = engine.kinds, engine.limits, engine.uploads, engine.store
        self.default_scene = engine.default_scene

    @property
    def preparation(self):
        return self.engine.preparation

    # ------------------------------------------------------------------ who may
    @property
    def _sees_everything(self) -> bool:
        return self.user is None or self.user.sees_everything

    @property
    def owner(self) -> str | None:
        return None if self.user is None else self.user.name

    def _change_allowed(self, what: str) -> None:
        if self.user is not None and not self.user.may_change:
            raise NotAllowedError(f"user {self.user.name!r} is a viewer and may not {what}")

    def may_read_job(self, job_id: str) -> bool:
        return self._sees_everything or self.engine.store.job_owner(job_id) == self.owner

    def _readable_job(self, job_id: str) -> None:
        try:
            readable = self.may_read_job(job_id)
        except NotFoundError:
            readable = False
        if not readable:
            raise NotFoundError(f"job {job_id!r} not found")

    def _readable_scene(self, record: dict) -> dict:
        if self._sees_everything or record["builtin"] or record.get("shared") or record.get("owner") == self.owner:
            return record
        raise NotFoundError(f"scene {record['id']!r} not found")

    def may_change_scene(self, record: dict) -> bool:
        """Whether the user may change the scene of ``record`` (:meth:`scene`'s answer)."""
        return (not record["builtin"] and (self.user is None or self.user.may_change)
                and (self._sees_everything or record.get("owner") == self.owner))

    def _writable_scene(self, scene_id: str, creating: bool = False) -> bool:
        """Whether ``scene_id`` exists (as a stored scene the user may change); raises if the
        user may not change it, or may not even see it (``creating``: "the id is taken")."""
        try:
            record = self._readable_scene(self.engine.scene(scene_id))
        except NotFoundError:
            try:
                self.engine.scene(scene_id)
            except NotFoundError:
                return False
            if not creating:
                raise
            raise NotAllowedError(f"scene id {scene_id!r} is taken; choose another") from None
        if not self._sees_everything and not record["builtin"] and record.get("owner") != self.owner:
            raise NotAllowedError(f"scene {scene_id!r} is {record.get('owner') or 'somebody else'}'s, shared "
                                  "read-only: save a copy under another name")
        return True

    # ------------------------------------------------------------------ jobs
    def submit(self, kind: str, params: dict | None = None, scene=None, client: str | None = None) -> dict:
        self._change_allowed("run jobs")
        if isinstance(scene, str):
            try:
                record = self.engine.scene(scene)
            except NotFoundError:
                record = None     # the engine says so, naming the field
            if record is not None:
                try:
                    self._readable_scene(record)
                except NotFoundError:
                    raise NotFoundError(f"scene {scene!r} (field 'scene') not found; see GET /api/scenes") from None
        return self.engine.submit(kind, params, scene, client=client, owner=self.owner, may_read_job=self.may_read_job)

    def jobs(self, limit: int = 50, offset: int = 0, state: str | None = None, kind: str | None = None) -> list[dict]:
        return self.engine.jobs(limit, offset, state, kind, owner=None if self._sees_everything else self.owner)

    def job(self, job_id: str) -> dict:
        self._readable_job(job_id)
        return self.engine.job(job_id)

    def cancel(self, job_id: str) -> dict:
        self._readable_job(job_id)
        self._change_allowed("cancel jobs")
        return self.engine.cancel(job_id)

    def result(self, job_id: str) -> dict:
        self._readable_job(job_id)
        return self.engine.result(job_id)

    def artefact(self, job_id: str, name: str):
        self._readable_job(job_id)
        return self.engine.artefact(job_id, name)

    def trajectory(self, job_id: str, format: str = "json") -> tuple[str, str]:
        self._readable_job(job_id)
        return self.engine.trajectory(job_id, format)

    def wait(self, job_id: str, timeout: float | None = None) -> dict:
        self._readable_job(job_id)
        return self.engine.wait(job_id, timeout)

    def events(self, job_id: str, after: int = -1, limit: int = 1000) -> list[dict]:
        self._readable_job(job_id)
        return self.engine.events(job_id, after, limit)

    def events_since(self, job_id: str, after: int = -1, limit: int = 1000):
        self._readable_job(job_id)
        return self.engine.events_since(job_id, after, limit)

    def subscribe(self, callback: Callable[[dict], None], job_id: str | None = None) -> Callable[[], None]:
        """As :meth:`Engine.subscribe`; without a job, only the events of jobs the user may read."""
        if job_id is not None:
            self._readable_job(job_id)
            return self.engine.subscribe(callback, job_id)
        if self._sees_everything:
            return self.engine.subscribe(callback)
        readable: dict[str, bool] = {}

        def filtered(event: dict) -> None:
            job = event["job_id"]
            if job not in readable:
                try:
                    readable[job] = self.may_read_job(job)
                except NotFoundError:
                    readable[job] = False
            if readable[job]:
                callback(event)

        return self.engine.subscribe(filtered)

    # ------------------------------------------------------------------ scenes
    def scenes(self, limit: int = 100, offset: int = 0) -> tuple[list[dict], int]:
        return self.engine.scenes(limit, offset, visible_to=None if self._sees_everything else self.owner)

    def scene(self, scene_id: str) -> dict:
        return self._readable_scene(self.engine.scene(scene_id))

    def load_scene(self, scene_id: str):
        self.scene(scene_id)
        return self.engine.load_scene(scene_id)

    def create_scene(self, data: Any) -> dict:
        self._change_allowed("store scenes")
        return self.engine.create_scene(data, owner=self.owner)

    def put_scene(self, scene_id: str, data: Any) -> tuple[dict, bool]:
        self._change_allowed("store scenes")
        self._writable_scene(scene_id, creating=True)
        return self.engine.put_scene(scene_id, data, owner=self.owner)

    def delete_scene(self, scene_id: str) -> None:
        self._change_allowed("delete scenes")
        if not self._writable_scene(scene_id):
            raise NotFoundError(f"scene {scene_id!r} not found")
        self.engine.delete_scene(scene_id)

    def share_scene(self, scene_id: str, shared: bool) -> dict:
        self._change_allowed("share scenes")
        if not self._writable_scene(scene_id):
            raise NotFoundError(f"scene {scene_id!r} not found")
        return self.engine.share_scene(scene_id, shared)

    def import_moveit_scene(self, *args, **kwargs) -> dict:
        self._change_allowed("store scenes")
        return self.engine.import_moveit_scene(*args, owner=self.owner, **kwargs)

    def subscribe_scenes(self, callback: Callable[[dict], None]) -> Callable[[], None]:
        """As :meth:`Engine.subscribe_scenes`, for the scenes the user may read (and deletions)."""
        if self._sees_everything:
            return self.engine.subscribe_scenes(callback)

        def filtered(change: dict) -> None:
            if change.get("change") == "deleted":
                callback(change)
                return
            try:
                self.scene(change["id"])
            except NotFoundError:
                return
            callback(change)

        return self.engine.subscribe_scenes(filtered)

    def validate_scene(self, data: Any, source: str = "in the request body"):
        return self.engine.validate_scene(data, source)

    # ------------------------------------------------------------------ robots, meshes, the server
    def upload_robot(self, name: str, urdf: str, files: dict[str, bytes]) -> dict:
        self._change_allowed("upload robots")
        return self.engine.upload_robot(name, urdf, files)

    def upload_mesh(self, name: str, data: bytes) -> dict:
        self._change_allowed("upload meshes")
        return self.engine.upload_mesh(name, data)

    def robots(self) -> list[dict]:
        return self.engine.robots()

    def describe_robot(self, name: str) -> dict:
        return self.engine.describe_robot(name)

    def meshes(self) -> list[dict]:
        return self.engine.meshes()

    def status(self) -> dict:
        return self.engine.status()

    def kind_descriptions(self) -> list[dict]:
        return self.engine.kind_descriptions()

    @staticmethod
    def scene_schema() -> dict:
        return Engine.scene_schema()
