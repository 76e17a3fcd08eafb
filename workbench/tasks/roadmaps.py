"""Stored roadmaps of the invariant part of a scene.

The study's observation: the static parts of a workcell (tables, shelves) never change, so a
roadmap built once over them can be saved and reused; the parts that do change (work
surfaces, shelf insides) are enclosed in keep-out volumes while it is built, so no roadmap
vertex or edge passes through them. A later query costs only connecting start and goal to the
roadmap and a graph search (Kavraki et al. 1996; PRM-visibility: Nissoux, Siméon, Laumond 1999).

A stored roadmap carries a fingerprint of what it was built for: the robot model, the joint
subset and the inactive joints' values, the resolution and padding, the base pose, every
static obstacle and every keep-out volume. :func:`load_roadmap` compares it with the world it
is loaded into: a different robot, joint subset, resolution or base is refused; changed static
obstacles are refused too unless ``revalidate=True``, which re-checks the roadmap's vertices
and edges against only the obstacles that were added or moved and reports what it dropped.

Files are ``.npz`` archives written atomically (temporary file, fsync, rename) with a format
version and a SHA-256 digest of the content, so a file cut off mid-write is never read as a
roadmap.
"""

from __future__ import annotations

import hashlib
import io
import json
import time
import zipfile
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workbench import compiled
from workbench.collision.checker import CollisionChecker
from workbench.collision.obstacles import Obstacle
from workbench.paths import atomic_write, npz_layout
from workbench.planning import catalog
from workbench.planning.local_planner import LocalPlanner
from workbench.planning.planners import make_planner
from workbench.planning.planners.prm import PRM, Roadmap
from workbench.planning.problem import PlanResult, Problem, Status, Termination
from workbench.planning.solve import KERNEL_STEPS, make_termination, solve

ROADMAP_FORMAT = "workbench-roadmap"
ROADMAP_VERSION = 1
ARRAYS = ("vertices", "guard", "offsets", "targets", "lengths")
# what a roadmap file may hold, checked from its arrays' headers before they are loaded
# (docs/security.md#work-budgets); a roadmap in memory costs about 200 bytes per edge end
MAX_ROADMAP_VERTICES = 500_000   # 0.5 GB in memory with MAX_ROADMAP_EDGES
MAX_ROADMAP_EDGES = 2_000_000     # edge ends (each edge is listed at both of its vertices)
MAX_ROADMAP_DOF = 256
MAX_ROADMAP_BYTES = 256 << 20
MAX_HEADER_BYTES = 1 << 20
REFUSED_ALWAYS = ("robot", "active_joints", "inactive_values", "resolution", "padding", "base_pose")


class RoadmapError(ValueError):
    """A roadmap file that cannot be used; the message says why."""


# ---------------------------------------------------------------------- fingerprints
def _digest(*parts) -> str:
    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, np.ndarray):
            h.update(np.ascontiguousarray(part).tobytes())
        else:
            h.update(repr(part).encode())
    return h.hexdigest()[:16]


def obstacle_digest(obstacle: Obstacle) -> str:
    """Shape and pose of an obstacle (to a micrometre), as a short hash."""
    shape = obstacle.shape
    parts = [shape.kind, tuple(np.round(shape.size, 6)), round(shape.radius, 6), round(shape.length, 6),
             np.round(obstacle.pose, 6)]
    if shape.vertices is not None:
        parts += [np.asarray(shape.vertices, dtype=float), np.asarray(shape.faces, dtype=np.int64)]
    return _digest(*parts)


def robot_digest(robot) -> str:
    """The robot's planned joints, their limits and its collision shapes."""
    shapes = [(s.link, s.shape.kind, tuple(np.round(s.shape.size, 6)), round(s.shape.radius, 6),
               round(s.shape.length, 6), tuple(np.round(s.origin, 6).ravel())) for s in robot.shapes]
    return _digest(robot.name, tuple(robot.joint_names), np.round(robot.lower, 9), np.round(robot.upper, 9), shapes)


def fingerprint(world, active_joints: np.ndarray, base: np.ndarray, keep_out: list[Obstacle]) -> dict:
    """What a roadmap depends on (see the module docstring), part by part."""
    robot = world.robot
    inactive = np.setdiff1d(np.arange(robot.dof), active_joints)
    return {
        "robot": f"{robot.name}:{robot_digest(robot)}",
        "active_joints": [robot.joint_names[i] for i in active_joints],
        "inactive_values": _digest(np.round(np.asarray(base)[inactive], 9)),
        "resolution": float(world.space.resolution),
        "padding": float(world.checker.padding),
        "base_pose": np.round(world.base_pose, 9).tolist(),
        "static_obstacles": {o.name: obstacle_digest(o) for o in static_obstacles(world)},
        "keep_out": {o.name: obstacle_digest(o) for o in keep_out},
    }


def static_obstacles(world) -> list[Obstacle]:
    """The world's obstacles that the scene marks as static (the invariant part)."""
    static_names = {spec.name for spec in world.scene.obstacles if spec.static}
    return [o for o in world.checker.obstacles() if o.name in static_names]


def _changes(stored: dict, current: dict) -> tuple[list[str], list[str], list[str]]:
    """(refusing differences, obstacles added or moved, obstacles removed)."""
    refusing = [key for key in REFUSED_ALWAYS if stored.get(key) != current.get(key)]
    if stored.get("keep_out") != current.get("keep_out"):
        refusing.append("keep_out")
    old, new = stored["static_obstacles"], current["static_obstacles"]
    changed = sorted(name for name, digest in new.items() if old.get(name) != digest)
    removed = sorted(set(old) - set(new))
    return refusing, changed, removed


# ---------------------------------------------------------------------- the roadmap
@dataclass
class StoredRoadmap:
    """A roadmap, the planner that built it and the fingerprint of what it was built for."""

    planner: str
    options: dict
    active_joints: np.ndarray
    base: np.ndarray
    roadmap: Roadmap
    samples_drawn: int
    fingerprint: dict
    keep_out: list[Obstacle] = field(default_factory=list)
    build_time_s: float = 0.0
    notes: list[str] = field(default_factory=list)

    @property
    def vertices(self) -> int:
        return len(self.roadmap)

    @property
    def edges(self) -> int:
        return len(self.roadmap.edges())

    def info(self) -> dict:
        return {"planner": self.planner, "options": self.options, "vertices": self.vertices, "edges": self.edges,
                "components": self.roadmap.components, "samples": self.samples_drawn,
                "active_joints": self.fingerprint["active_joints"], "build_time_s": self.build_time_s,
                "keep_out": sorted(self.fingerprint["keep_out"]),
                "static_obstacles": sorted(self.fingerprint["static_obstacles"]), "notes": list(self.notes)}

    def planner_for(self, world) -> PRM:
        """A planner of the stored kind holding (a copy of) this roadmap; building is complete,
        so a query whose start and goal end in different components is ``NO_PATH_IN_ROADMAP``."""
        options = {**self.options, "max_samples": self.samples_drawn, "stable_samples": None}
        planner = make_planner(self.planner, world.space, world.checker, options=options, local_planner=world.local)
        copy = Roadmap.from_arrays(world.space.unit_weights, self.roadmap.to_arrays())
        planner.adopt(copy, self.active_joints, self.base, self.samples_drawn)
        return planner

    def query(self, world, start: np.ndarray, goal: np.ndarray, time_limit: float = 1.0, seed: int = 0,
              shortcut: bool = True) -> PlanResult:
        """Connect start and goal to the roadmap and search it. With ``shortcut`` the path is
        shortcut and re-validated in the whole world, as every plan is; without, the
        roadmap's path is returned, re-checked against the obstacles the roadmap was not
        built with (see :meth:`_search`)."""
        return self.solve(world, Problem(start, goal, active_joints=self.active_joints, seed=seed), time_limit,
                          shortcut=shortcut)

    def solve(self, world, problem: Problem, time_limit: float | None = 1.0, cancel=None, observer=None,
              shortcut: bool = True) -> PlanResult:
        """Plan ``problem`` (a goal or a goal set) on this roadmap; its active joints and the
        start's inactive joint values must be the roadmap's."""
        if not np.array_equal(problem.active_joints, self.active_joints):
            raise RoadmapError(f"the problem's active joints differ from the roadmap's "
                               f"({self.fingerprint['active_joints']})")
        inactive = problem.inactive_joints
        if not np.allclose(problem.start[inactive], self.base[inactive], atol=1e-9):
            raise RoadmapError("the start differs from the roadmap's inactive joint values")
        planner = self.planner_for(world)
        planner.observer = observer
        if shortcut:
            result = solve(world.space, world.checker, problem, planner, time_limit=time_limit, cancel=cancel)
        else:
            result = self._search(world, problem, planner, time_limit, cancel)
        result.details["roadmap"] = {"vertices": self.vertices, "edges": self.edges, "notes": list(self.notes)}
        return result

    def _search(self, world, problem: Problem, planner: PRM, time_limit: float | None, cancel) -> PlanResult:
        """The roadmap's own path, unshortened. Its roadmap edges were checked at the resolution
        against the robot itself, the static obstacles and the keep-out volumes when the
        roadmap was built (the fingerprint vouches that these are unchanged), the edges to
        start and goal against the whole world just now; so it is re-checked only against the
        obstacles the roadmap was not built with."""
        compiled.prepare(KERNEL_STEPS)
        started = time.perf_counter()
        checks_before = world.checker.counter.configurations
        result = planner.solve(problem, make_termination(time_limit, cancel))
        result.details["planner_time_s"] = result.planning_time_s
        others = [o for o in world.checker.obstacles() if o.name not in self.fingerprint["static_obstacles"]]
        if result.solved and others:
            checker = CollisionChecker(world.robot, others, padding=world.checker.padding, self_collision=False,
                                       base_pose=world.base_pose, counter=world.checker.counter)
            if not LocalPlanner(world.space, checker).path_is_valid(result.path):
                result.status = Status.INVALID_PATH
                result.message = "the roadmap's path collides with an obstacle it was not built with"
        result.details["rechecked_against"] = sorted(o.name for o in others)
        result.planning_time_s = time.perf_counter() - started
        result.collision_checks = world.checker.counter.configurations - checks_before
        return result


def build_roadmap(world, planner: str = "prm-visibility", active_joints: np.ndarray | None = None,
                  base: np.ndarray | None = None, keep_out: list[Obstacle] | None = None,
                  intermediate: np.ndarray | None = None, samples: int = 2000, time_limit: float = 60.0,
                  seed: int = 0, sampler="uniform", options: dict | None = None,
                  progress: Callable[[int, int], None] | None = None) -> StoredRoadmap:
    """Build a roadmap over the world's static obstacles and the keep-out volumes.

    Parameters
    ----------
    planner : a roadmap planner (``prm-visibility``, ``prm-classic``, ``prm-star``).
    active_joints : configuration indices (default: the scene's active joints).
    base : the inactive joints' values (default: the scene's start, else home).
    keep_out : volumes the roadmap keeps clear of (around the parts that change).
    intermediate : configurations to add as roadmap vertices (e.g. approach configurations).
    samples : samples drawn while building (or ``time_limit``, whichever comes first).
    sampler : a sampler's name or a :class:`~workbench.planning.catalog.SamplerChoice`.
    progress : called as ``progress(samples drawn, samples)`` about ten times a second while
        building.
    """
    catalog.check_planner_name(planner, family="roadmap")
    active = world.active_indices() if active_joints is None else np.asarray(active_joints, dtype=np.int64)
    if base is None:
        base = world.configuration(world.scene.start, "start") if world.scene.start is not None else world.robot.home()
    base = np.asarray(base, dtype=float)
    keep_out = list(keep_out or [])
    checker = CollisionChecker(world.robot, static_obstacles(world) + keep_out, padding=world.checker.padding,
                               base_pose=world.base_pose)
    options = {**(options or {}), "max_samples": int(samples)}
    builder = make_planner(planner, world.space, checker, options=options, sampler=sampler,
                           local_planner=LocalPlanner(world.space, checker))
    compiled.prepare(KERNEL_STEPS)
    started = time.perf_counter()
    notes = []
    if intermediate is not None and len(intermediate):
        # the intermediate configurations go in first (a construction of no samples sets the
        # roadmap up for the joint subset), so the sampled vertices connect to them
        builder.construct(Termination.iterations(0), active, base, seed)
        added = builder.add_configurations(intermediate, Termination.time(time_limit))
        if len(added) < len(np.atleast_2d(intermediate)):
            notes.append(f"{len(np.atleast_2d(intermediate)) - len(added)} intermediate configurations were in "
                         "collision and left out")
    stop = Termination.time(max(time_limit - (time.perf_counter() - started), 1e-3))
    if progress is not None:
        stop = stop | _reporting(lambda: progress(builder.samples_drawn, int(samples)))
    builder.construct(stop, active, base, seed)
    if progress is not None:
        progress(builder.samples_drawn, int(samples))
    stored_options = {k: v for k, v in vars(builder.options).items() if k not in ("max_samples", "stable_samples")}
    return StoredRoadmap(planner, stored_options, active, base, builder.roadmap, builder.samples_drawn,
                         fingerprint(world, active, base, keep_out), keep_out, time.perf_counter() - started, notes)


def _reporting(report: Callable[[], None], interval: float = 0.1) -> Termination:
    """A termination that never fires and calls ``report`` every ``interval`` seconds: the
    planner evaluates it once per iteration."""
    due = [time.perf_counter() + interval]

    def check() -> bool:
        if time.perf_counter() >= due[0]:
            due[0] = time.perf_counter() + interval
            report()
        return False

    return Termination.when(check, "never")


def build_scene_roadmap(world, planner: str = "prm-visibility", samples: int = 2000, seed: int = 0,
                        time_limit: float = 600.0, active_joints=None, sampler: str | None = None,
                        sampler_options: dict | None = None, progress=None) -> StoredRoadmap:
    """The stored roadmap of ``world``'s scene, as ``workbench roadmap build`` and the
    ``roadmap`` job build it: keep-out volumes and intermediate configurations from
    ``extensions.roadmap`` and the tasks' vias, the scene's active joints unless
    ``active_joints`` (a group or joint names), the scene's sampler unless ``sampler``."""
    from workbench.scenes.request import sampler_of
    from workbench.scenes.settings import PlanSettings

    keep_out, intermediate = scene_roadmap_settings(world)
    active = world.active_indices(active_joints) if active_joints is not None else None
    choice = sampler_of(world.scene, PlanSettings.checked(sampler=sampler, sampler_options=sampler_options))
    return build_roadmap(world, planner, active, keep_out=keep_out, intermediate=intermediate, samples=samples,
                         time_limit=time_limit, seed=seed, sampler=choice, progress=progress)


def connectivity_note(info: dict) -> str | None:
    """What a roadmap's component count means for queries, when it is more than one."""
    if info["components"] <= 1:
        return None
    return (f"warning: the roadmap is disconnected ({info['components']:,} components of {info['vertices']:,} "
            f"vertices): a query whose start and goal join different components finds no path; draw more "
            f"samples (--samples) or plan fewer joints (--group)")


# ---------------------------------------------------------------------- files
def save_roadmap(stored: StoredRoadmap, path: str | Path) -> Path:
    """Write the roadmap atomically as a versioned ``.npz`` with a content digest."""
    path = Path(path)
    arrays = stored.roadmap.to_arrays()
    if len(arrays["vertices"]) > MAX_ROADMAP_VERTICES or len(arrays["targets"]) > MAX_ROADMAP_EDGES:
        raise RoadmapError(f"the roadmap has {len(arrays['vertices']):,} vertices and {len(arrays['targets']):,} edge "
                           f"ends, more than a roadmap file may hold (MAX_ROADMAP_VERTICES={MAX_ROADMAP_VERTICES:,}, "
                           f"MAX_ROADMAP_EDGES={MAX_ROADMAP_EDGES:,}); build it with fewer samples")
    header = {"format": ROADMAP_FORMAT, "version": ROADMAP_VERSION, "planner": stored.planner,
              "options": stored.options, "active_joints": stored.active_joints.tolist(),
              "base": stored.base.tolist(), "samples_drawn": stored.samples_drawn,
              "fingerprint": stored.fingerprint, "build_time_s": stored.build_time_s, "notes": stored.notes}
    header["digest"] = _content_digest(header, arrays)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, header=np.frombuffer(json.dumps(header).encode(), dtype=np.uint8), **arrays)
    atomic_write(path, buffer.getvalue())
    return path


def _content_digest(header: dict, arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 over the header (without its digest) and every array."""
    digest = hashlib.sha256(json.dumps({k: v for k, v in header.items() if k != "digest"}, sort_keys=True).encode())
    for key in ARRAYS:
        digest.update(np.ascontiguousarray(arrays[key]).tobytes())
    return digest.hexdigest()


def check_layout(layout: dict, path: Path) -> None:
    """A :class:`RoadmapError` unless the archive's arrays (shapes from their headers) are
    those of a roadmap within :data:`MAX_ROADMAP_VERTICES`, :data:`MAX_ROADMAP_EDGES` and
    :data:`MAX_ROADMAP_BYTES`: checked before any array is loaded."""
    missing = [name for name in ("header", *ARRAYS) if name not in layout]
    if missing:
        raise RoadmapError(f"roadmap {path} is damaged or incomplete (no {', '.join(missing)})")
    total = sum(size for _, _, size in layout.values())
    if total > MAX_ROADMAP_BYTES:
        raise RoadmapError(f"roadmap {path} declares {total:,} bytes of arrays, more than the limit "
                           f"MAX_ROADMAP_BYTES={MAX_ROADMAP_BYTES:,}")
    vertices = layout["vertices"][0]
    if len(vertices) != 2 or not 1 <= vertices[1] <= MAX_ROADMAP_DOF:
        raise RoadmapError(f"roadmap {path}: vertices have shape {vertices}, not (N, 1..{MAX_ROADMAP_DOF})")
    count, edges = vertices[0], layout["targets"][0]
    if count > MAX_ROADMAP_VERTICES or len(edges) != 1 or edges[0] > MAX_ROADMAP_EDGES:
        raise RoadmapError(f"roadmap {path} has {count:,} vertices and {edges} edge ends; the limits are "
                           f"MAX_ROADMAP_VERTICES={MAX_ROADMAP_VERTICES:,} and MAX_ROADMAP_EDGES={MAX_ROADMAP_EDGES:,}")
    expected = {"guard": (count,), "offsets": (count + 1,), "lengths": tuple(edges), "header": None}
    for name, shape in expected.items():
        if shape is not None and layout[name][0] != shape:
            raise RoadmapError(f"roadmap {path}: {name} has shape {layout[name][0]}, not {shape}")
    if len(layout["header"][0]) != 1 or layout["header"][0][0] > MAX_HEADER_BYTES:
        raise RoadmapError(f"roadmap {path}: its header is not a text of at most {MAX_HEADER_BYTES:,} bytes")


def check_structure(arrays: dict[str, np.ndarray], path: Path) -> None:
    """A :class:`RoadmapError` unless the edge lists index the roadmap's own vertices."""
    offsets, targets, count = arrays["offsets"], arrays["targets"], len(arrays["vertices"])
    if (offsets.dtype.kind not in "iu" or targets.dtype.kind not in "iu" or offsets[0] != 0
            or offsets[-1] != len(targets) or np.any(np.diff(offsets) < 0)
            or (len(targets) and (targets.min() < 0 or targets.max() >= count))):
        raise RoadmapError(f"roadmap {path} is damaged: its edge lists do not index its vertices")
    if not np.isfinite(arrays["vertices"]).all() or not np.isfinite(arrays["lengths"]).all():
        raise RoadmapError(f"roadmap {path} is damaged: it holds numbers that are not finite")


def read_roadmap(path: str | Path) -> StoredRoadmap:
    """Read a roadmap file without a world (for ``info``); raises :class:`RoadmapError` for a
    file that is not a complete roadmap of this version."""
    path = Path(path)
    try:
        check_layout(npz_layout(path), path)
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(bytes(data["header"]).decode())
            arrays = {k: data[k] for k in ARRAYS}
        check_structure(arrays, path)
    except RoadmapError:
        raise
    except FileNotFoundError:
        raise RoadmapError(f"roadmap {path} not found") from None
    except (OSError, ValueError, KeyError, EOFError, NotImplementedError, zipfile.BadZipFile, zlib.error) as error:
        raise RoadmapError(f"roadmap {path} is damaged or incomplete ({type(error).__name__}: {error})") from None
    if header.get("format") != ROADMAP_FORMAT:
        raise RoadmapError(f"{path} is not a workbench roadmap")
    if header.get("version") != ROADMAP_VERSION:
        raise RoadmapError(f"roadmap {path} has version {header.get('version')!r}; this workbench reads "
                           f"{ROADMAP_VERSION}")
    if header.get("digest") != _content_digest(header, arrays):
        raise RoadmapError(f"roadmap {path} is damaged: its content does not match its digest")
    weights = np.ones(arrays["vertices"].shape[1])
    return StoredRoadmap(header["planner"], header["options"], np.asarray(header["active_joints"], dtype=np.int64),
                         np.asarray(header["base"], dtype=float), Roadmap.from_arrays(weights, arrays),
                         int(header["samples_drawn"]), header["fingerprint"], [], float(header["build_time_s"]),
                         list(header["notes"]))


def load_roadmap(path: str | Path, world, revalidate: bool = False) -> StoredRoadmap:
    """Read a roadmap for ``world``: refused (:class:`RoadmapError`) when the robot, joint
    subset, inactive values, resolution, padding, base pose or keep-out volumes differ; when
    static obstacles were added or moved, refused unless ``revalidate``, which drops the
    vertices and edges that collide with the changed obstacles (``notes`` say how many)."""
    stored = read_roadmap(path)
    stored.roadmap = Roadmap.from_arrays(world.space.unit_weights, stored.roadmap.to_arrays())
    current = fingerprint(world, stored.active_joints, stored.base, [])
    current["keep_out"] = stored.fingerprint["keep_out"]  # keep-out volumes live in the file only
    refusing, changed, removed = _changes(stored.fingerprint, current)
    if refusing:
        raise RoadmapError(f"roadmap {Path(path).name} is stale: {', '.join(refusing)} changed since it was built")
    if removed:
        stored.notes.append(f"static obstacles removed since building: {removed} (the roadmap stays valid)")
    if changed:
        if not revalidate:
            raise RoadmapError(f"roadmap {Path(path).name} is stale: static obstacles {changed} were added or moved "
                               "(load with revalidate to re-check it against them)")
        stored.notes.append(revalidate_against(stored, world, changed))
    stored.fingerprint = {**current, "keep_out": stored.fingerprint["keep_out"]}
    return stored


def revalidate_against(stored: StoredRoadmap, world, names: list[str]) -> str:
    """Drop the roadmap vertices and edges that collide with the obstacles ``names`` of the
    world (only those are checked); returns what was dropped."""
    obstacles = [o for o in world.checker.obstacles() if o.name in set(names)]
    checker = CollisionChecker(world.robot, obstacles, padding=world.checker.padding, self_collision=False,
                               base_pose=world.base_pose)
    local = LocalPlanner(world.space, checker)
    roadmap = stored.roadmap
    arrays = roadmap.to_arrays()
    vertices = arrays["vertices"]
    keep = checker.is_valid_batch(vertices) if len(vertices) else np.zeros(0, dtype=bool)
    neighbors = [{b: d for b, d in edges.items() if keep[a] and keep[b]} for a, edges in enumerate(roadmap.neighbors)]
    dropped_edges = sum(1 for a, edges in enumerate(roadmap.neighbors) for b in edges
                        if a < b and not (keep[a] and keep[b]))
    for a in range(len(neighbors)):
        for b in [b for b in neighbors[a] if a < b]:
            if not local.check_motion(vertices[a], vertices[b]):
                del neighbors[a][b]
                del neighbors[b][a]
                dropped_edges += 1
    dropped_vertices = int(np.count_nonzero(~keep))
    renumber = -np.ones(len(vertices), dtype=np.int64)
    renumber[keep] = np.arange(int(np.count_nonzero(keep)))
    rows = [{int(renumber[b]): d for b, d in neighbors[a].items()} for a in np.flatnonzero(keep)]
    counts = np.array([len(r) for r in rows], dtype=np.int64)
    new = {"vertices": vertices[keep], "guard": arrays["guard"][keep],
           "offsets": np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
           "targets": np.array([b for r in rows for b in r], dtype=np.int64),
           "lengths": np.array([d for r in rows for d in r.values()], dtype=float)}
    stored.roadmap = Roadmap.from_arrays(world.space.unit_weights, new)
    return (f"re-validated against changed static obstacles {names}: dropped {dropped_vertices} of "
            f"{len(vertices)} vertices and {dropped_edges} edges")


# ---------------------------------------------------------------------- scene settings
ROADMAP_EXTENSION = "roadmap"  # scene extension: {keep_out: [obstacle specs], intermediate: [configurations]}


def scene_roadmap_settings(world) -> tuple[list[Obstacle], np.ndarray | None]:
    """The keep-out volumes and intermediate configurations a scene gives for its stored
    roadmap (``extensions.roadmap``), plus every task's via configurations as intermediates."""
    from pydantic import ValidationError

    from workbench.scenes.schema import ObstacleSpec, SceneError
    from workbench.scenes.world import obstacle_from_spec

    scene = world.scene
    settings = scene.extensions.get(ROADMAP_EXTENSION, {})
    if not isinstance(settings, dict) or set(settings) - {"keep_out", "intermediate"}:
        raise SceneError(f"extensions.{ROADMAP_EXTENSION}: give a mapping with keep_out and/or intermediate")
    keep_out = []
    for i, entry in enumerate(settings.get("keep_out", [])):
        try:
            keep_out.append(obstacle_from_spec(ObstacleSpec.model_validate(entry), scene.folder))
        except ValidationError as error:
            raise SceneError(f"extensions.{ROADMAP_EXTENSION}.keep_out.{i}: {error.errors()[0]['msg']}") from None
    configurations = [world.configuration(c, f"extensions.{ROADMAP_EXTENSION}.intermediate.{i}")
                      for i, c in enumerate(settings.get("intermediate", []))]
    for task in scene.tasks:
        configurations += [world.configuration(v, f"tasks.{task.name}.via.{i}") for i, v in enumerate(task.via)]
    return keep_out, (np.array(configurations) if configurations else None)
