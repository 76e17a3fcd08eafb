"""The workbench's shared state: the open scene, the robot's shown configuration, the start,
goal and joint subset of the next plan. One instance per server, so every browser sees the
same thing; panels change it through its methods and hear about changes through topics.

Topics (callbacks get no arguments and run in the thread that made the change):
``scene`` (another scene opened, or its obstacles changed), ``pose`` (the shown configuration),
``problem`` (start, goal or joint subset), ``saved`` (the scene was written or reverted),
``opened`` (another scene, maybe another robot, before ``scene``), ``catalogue`` (a scene was
stored or deleted: the list of scenes changed).

The open scene follows the store: when someone else writes it (the REST API, another
process on the same data directory), the workspace takes the stored version within about a
second (:meth:`Workspace.follow_store`, fed by the engine's ``subscribe_scenes``). Its own
writes come back as the same data and change nothing, so there is no echo.
"""

from __future__ import annotations

import collections
import hashlib
import logging
import queue
import re
import threading
from collections.abc import Callable
from pathlib import Path, PurePath

import numpy as np

from workbench.gui.contacts import ContactFinder, Contacts
from workbench.scenes.schema import Scene, SceneError, parse_scene
from workbench.scenes.world import World, build_world, obstacle_from_spec
from workbench.server.engine import Engine
from workbench.server.jobs import NotAllowedError
from workbench.server.store import ConflictError, NotFoundError
from workbench.server.uploads import MESH_TYPES

log = logging.getLogger("workbench.gui")


def _shape_of(spec) -> str:
    return spec.model_dump_json(exclude={"position", "rpy"})


def _world_of(scene: Scene) -> str:
    """What the robot and collision world depend on besides the obstacles."""
    return scene.robot.model_dump_json() + scene.planner.model_dump_json(include={"resolution", "padding"})


class EditError(ValueError):
    """An edit the scene rules refuse; the message names the field."""


class Workspace:
    """The open scene and the robot state of the 3D workbench, shared by every browser."""

    def __init__(self, engine: Engine, scene_id: str):
        self.engine = engine
        self.lock = threading.RLock()
        self._listeners: dict[str, list[Callable[[], None]]] = collections.defaultdict(list)
        self.scene_id = ""
        self.builtin = True
        self.shared_by: str | None = None   # another user's shared scene: whose
        self.detached = False  # the stored scene was deleted elsewhere: edits stay here until Save
        self.edited = False    # changed since opened or last saved: a built-in's edits are kept only by Save as
        self.openings = 0      # scenes opened so far: a job started before the last one belongs to another scene
        self.scene: Scene | None = None
        self.saved_data: dict = {}
        self.stored_data: dict = {}  # the scene as this workspace last read or wrote it in the store
        self.world: World | None = None
        self.q = np.zeros(0)
        self.start = np.zeros(0)
        self.goal = np.zeros(0)
        self.active: list[str] = []
        self._finder: ContactFinder | None = None
        self._contacts: tuple[bytes, Contacts] | None = None
        self.open(scene_id)
        self._changes: queue.Queue = queue.Queue()
        self._unsubscribe = engine.subscribe_scenes(self._changes.put)
        self._follower = threading.Thread(target=self._follow, name="gui-scene-follower", daemon=True)
        self._follower.start()

    def close(self) -> None:
        """Stop following the store."""
        self._unsubscribe()
        self._changes.put(None)

    # ------------------------------------------------------------------ topics
    def on(self, topic: str, callback: Callable[[], None]) -> None:
        self._listeners[topic].append(callback)

    def emit(self, *topics: str) -> None:
        for topic in topics:
            for callback in list(self._listeners[topic]):
                callback()

    # ------------------------------------------------------------------ scenes
    def scene_ids(self) -> list[str]:
        scenes, _ = self.engine.scenes(limit=10_000)
        return [s["id"] for s in scenes if not s.get("error")]

    def open(self, scene_id: str) -> None:
        """Open a built-in or stored scene (read from the engine's store)."""
        with self.lock:
            record = self.engine.scene(scene_id)
            self._take(record, self.engine.load_scene(scene_id))
        self.emit("opened", "scene", "problem", "pose", "saved")

    def _take(self, record: dict, scene: Scene) -> None:
        """Show ``scene`` (of the store's ``record``) from scratch, its start as the pose."""
        world = build_world(scene)
        mine = getattr(self.engine, "may_change_scene", lambda record: True)(record)
        self.scene_id, self.scene, self.world = record["id"], scene, world
        self.builtin = record["builtin"] or not mine   # read-only here: built in, or another user's shared scene
        self.shared_by = None if record["builtin"] or mine else (record.get("owner") or "another user")
        self.saved_data = self.stored_data = record["scene"]
        self.detached = self.edited = False
        self.openings += 1
        self._finder, self._contacts = ContactFinder(world), None
        self._problem_from_scene()
        self.q = self.start.copy()

    # ------------------------------------------------------------------ following the store
    def _follow(self) -> None:
        """Apply changes of stored scenes, coalesced: a burst of writes is one reload."""
        while True:
            changes = [self._changes.get()]
            while not self._changes.empty():
                changes.append(self._changes.get_nowait())
            if None in changes:
                return
            try:
                self.follow_store({change["id"] for change in changes})
            except Exception:
                log.exception("following the store's scenes")

    def follow_store(self, changed: set[str]) -> bool:
        """Take the stored version of the open scene if it is among ``changed`` and differs
        from what this workspace last read or wrote there; True if it did. Obstacle, start,
        goal and subset changes keep the shown pose; another robot or checker padding
        reopens the scene. A scene deleted elsewhere stays open, detached: edits are kept
        here until *Save* stores it again."""
        if changed - {self.scene_id}:
            self.emit("catalogue")
        if self.scene_id not in changed or self.builtin:
            return False
        topics = ("scene", "problem", "pose", "saved")
        with self.lock:
            try:
                record = self.engine.scene(self.scene_id)
            except NotFoundError:
                if self.detached:
                    return False
                self.detached = True
                topics = ("saved", "catalogue")
            else:
                if record["scene"] == self.stored_data:
                    return False  # our own write, or a write of the same data
                scene = parse_scene(record["scene"], source=f"scene {self.scene_id!r}",
                                    folder=self.engine.uploads.folder)
                if _world_of(scene) != _world_of(self.scene):
                    self._take(record, scene)
                    topics = ("opened",) + topics
                else:
                    self._replace_scene(scene)
                    self._problem_from_scene()
                    self.q = np.clip(self.q, self.world.robot.lower, self.world.robot.upper)
                    self.saved_data = self.stored_data = record["scene"]
                    self.detached = self.edited = False
        self.emit(*topics)
        return True

    def _problem_from_scene(self) -> None:
        world, scene = self.world, self.scene
        home = world.robot.home()
        self.start = world.configuration(scene.start, "start") if scene.start is not None else home.copy()
        self.goal = world.configuration(scene.goal, "goal") if scene.goal is not None else self.start.copy()
        self.active = [world.robot.joint_names[i] for i in world.active_indices()]

    def problem_data(self) -> dict:
        """:attr:`data` as a job gets it: joints outside the subset keep the start's values in
        the goal too (the planner moves only the subset)."""
        with self.lock:
            data = self.data
            names = self.world.robot.joint_names
            goal = self.goal.copy()
            locked = [i for i, name in enumerate(names) if name not in set(self.active)]
            goal[locked] = self.start[locked]
            data["goal"] = dict(zip(names, map(float, goal)))
            return data

    @property
    def data(self) -> dict:
        """The open scene as JSON-able data, with the shown start, goal and subset in it."""
        with self.lock:
            data = self.scene.model_dump(mode="json", exclude_none=True)
            names = self.world.robot.joint_names
            data["start"] = dict(zip(names, map(float, self.start)))
            data["goal"] = dict(zip(names, map(float, self.goal)))
            data["active_joints"] = list(self.active)
            return data

    def edit(self, change: Callable[[dict], None]) -> None:
        """Apply ``change`` to the scene's data, validate the result as the API does, then
        persist it (user scenes) and tell the panels. Raises :class:`EditError` and changes
        nothing when the scene rules refuse the result."""
        with self.lock:
            data = self.data
            change(data)
            self._replace_scene(self._validated(data, "after this edit"))
            self._persist()
            self.edited = True
        self.emit("scene", "pose")

    def _replace_scene(self, scene: Scene) -> None:
        """The same robot and padding, other obstacles (or settings): update the checker in place."""
        self._update_checker(self.scene, scene)
        self.scene = scene
        self.world.scene = scene
        self._finder.set_obstacles()
        self._contacts = None

    def _update_checker(self, old: Scene, new: Scene) -> None:
        """Tell the collision world what changed: moved obstacles are moved, new or reshaped
        ones go to the movable layer, deleted ones are removed."""
        checker = self.world.checker
        before = {o.name: o for o in old.obstacles}
        after = {o.name: o for o in new.obstacles}
        try:
            built = {name: obstacle_from_spec(spec, new.folder) for name, spec in after.items()
                     if name not in before or _shape_of(spec) != _shape_of(before[name])}
        except SceneError as error:
            raise EditError(str(error)) from None
        for name in before:
            if name not in after or name in built:
                checker.remove_obstacle(name)
        for name, spec in after.items():
            if name in built:
                checker.add_obstacle(built[name], layer="movable")
            elif spec.position != before[name].position or spec.rpy != before[name].rpy:
                checker.move_obstacle(name, spec.pose())

    def _persist(self) -> None:
        """User scenes keep every edit (start, goal and subset included); built-ins are read-only,
        and a scene deleted elsewhere is stored again only by *Save*."""
        if not self.builtin and not self.detached:
            self._write(self.data)

    def save(self) -> None:
        """Write the open user scene with its start, goal and subset (built-ins are read-only)."""
        with self.lock:
            if self.builtin:
                raise EditError(f"scene {self.scene_id!r} is built-in and read-only: use 'Save as' to make a copy")
            record = self._write(self.data)
            self.saved_data = record["scene"]
            self.detached = self.edited = False
        self.emit("saved")

    def save_as(self, scene_id: str) -> None:
        """Store a copy under a new id (its name) and open it."""
        scene_id = scene_id.strip()
        with self.lock:
            data = self.data
            data["name"] = scene_id
            self._relative_meshes(data)
            try:
                self.engine.create_scene(data)
            except (SceneError, ConflictError, NotAllowedError) as error:  # exists, built-in, bad id, a viewer
                raise EditError(str(error)) from None
        self.open(scene_id)

    def revert(self) -> None:
        """Back to the scene as last saved (or as opened, for a built-in)."""
        with self.lock:
            if not self.builtin:
                self._write(self.saved_data)
        self.open(self.scene_id)

    def _validated(self, data: dict, source: str) -> Scene:
        """The engine's validation (schema, server limits, robot); the scene keeps its folder."""
        try:
            scene = self.engine.validate_scene(data, source=source)
        except SceneError as error:
            raise EditError(str(error)) from None
        scene._folder = self.scene.folder
        return scene

    def _write(self, data: dict) -> dict:
        try:
            record, _ = self.engine.put_scene(self.scene_id, data)
        except (SceneError, ConflictError, NotAllowedError) as error:
            raise EditError(str(error)) from None
        self.stored_data = record["scene"]
        return record

    def add_mesh(self, filename: str, content: bytes, position: list[float]) -> str:
        """Keep an uploaded mesh file through the engine (its size limit; it must parse into
        finite triangles) and add it as an obstacle at ``position``; returns the obstacle's
        name. A refused file raises :class:`EditError` and changes nothing. Files are stored
        under their content's hash, so a new file never replaces one another scene uses."""
        suffix = PurePath(filename).suffix.lower()
        if suffix not in MESH_TYPES:
            raise EditError(f"mesh file {filename!r}: not a mesh file; choose one of {', '.join(MESH_TYPES)}")
        stem = re.sub(r"[^A-Za-z0-9_-]", "_", PurePath(filename).stem)[:40].strip("_-") or "mesh"
        stored = f"{stem}_{hashlib.sha256(content).hexdigest()[:12]}{suffix}"
        try:
            upload = self.engine.upload_mesh(stored, content)
        except NotAllowedError as error:
            raise EditError(str(error)) from None
        except SceneError as error:  # the upload's own checks: size, parse, triangles
            reason = str(error).split(": ", 1)[-1].replace(f"{stored!r} ", "")
            raise EditError(f"mesh file {filename!r}: {reason}") from None
        with self.lock:
            name = self.unique_name(stem)
            spec = {"name": name, "shape": "mesh", "mesh": self._mesh_reference(upload["reference"]),
                    "position": list(position)}
            self.edit(lambda data: data["obstacles"].append(spec))
        return name

    def _mesh_reference(self, reference: str) -> str:
        """An uploaded mesh as the open scene names it: relative where the scene's paths start in
        the uploads folder (user scenes), else the file's absolute path."""
        uploads = Path(self.engine.uploads.folder)
        if Path(self.scene.folder).resolve() == uploads.resolve():
            return reference
        return str((uploads / reference).resolve())

    def _relative_meshes(self, data: dict) -> None:
        """Uploaded meshes by their relative name (a stored scene's paths start in the uploads folder)."""
        uploads = Path(self.engine.uploads.folder).resolve()
        for obstacle in data["obstacles"] + data.get("hidden_obstacles", []):
            mesh = obstacle.get("mesh")
            if mesh and Path(mesh).is_absolute() and Path(mesh).resolve().is_relative_to(uploads):
                obstacle["mesh"] = Path(mesh).resolve().relative_to(uploads).as_posix()

    def obstacle(self, name: str):
        return next((o for o in self.scene.obstacles if o.name == name), None)

    def unique_name(self, base: str) -> str:
        names = {o.name for o in self.scene.obstacles + self.scene.hidden_obstacles}
        index = 1
        while f"{base}_{index}" in names:
            index += 1
        return f"{base}_{index}"

    # ------------------------------------------------------------------ robot state
    def contacts(self) -> Contacts:
        """What the shown configuration touches (computed once per pose and obstacle set)."""
        with self.lock:
            key = self.q.tobytes()
            if self._contacts is None or self._contacts[0] != key:
                self._contacts = (key, self._finder.find(self.q))
            return self._contacts[1]

    def set_pose(self, q: np.ndarray) -> None:
        with self.lock:
            robot = self.world.robot
            self.q = np.clip(np.asarray(q, dtype=float), robot.lower, robot.upper)
        self.emit("pose")

    def set_joint(self, name: str, value: float) -> None:
        with self.lock:
            q = self.q.copy()
            q[self.world.robot.joint_index[name]] = value
        self.set_pose(q)

    def set_start(self, q: np.ndarray) -> None:
        with self.lock:
            self.start = np.asarray(q, dtype=float).copy()
            self._persist()
            self.edited = True
        self.emit("problem")

    def set_goal(self, q: np.ndarray) -> None:
        with self.lock:
            self.goal = np.asarray(q, dtype=float).copy()
            self._persist()
            self.edited = True
        self.emit("problem")

    def set_active(self, joints: list[str]) -> None:
        with self.lock:
            order = self.world.robot.joint_names
            chosen = [name for name in order if name in set(joints)]
            if not chosen:
                raise EditError("active joints: choose at least one joint")
            self.active = chosen
            self._persist()
            self.edited = True
        self.emit("problem")
