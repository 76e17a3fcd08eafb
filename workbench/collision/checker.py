"""Collision world: robot against obstacles and against itself, checked in batches.

This is the only module that imports python-fcl, the ground truth. In front of it sit the
compiled two-sided filters of :mod:`workbench.collision.kernels`: outer bounds prove "free",
inner witnesses (or exact primitive tests) prove "in collision", and only the undecided pairs
of the undecided configurations reach fcl. The answers are python-fcl's answers.

Self-collision uses an allowed-collision matrix: links joined by a joint (rigidly attached
links count as one body), pairs listed in the robot's groups file, and pairs never in contact
over many random configurations (sampled once per robot and cached, as MoveIt's setup
assistant does).
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path

import fcl
import numpy as np

from workbench.collision import kernels as gk
from workbench.paths import CACHE_DIR, atomic_write
from workbench.model.robot import FIXED, PRISMATIC, Robot, Shape

DEFAULT_MARGIN = 1e-4  # metres: filters decide a pair only when it is clear by this much
ACM_SAMPLES = 20_000
log = logging.getLogger(__name__)
_ACM_VERSION = 1


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A shape placed in the world (``pose``: 4x4) under a unique name."""

    name: str
    shape: Shape
    pose: np.ndarray

    @classmethod
    def box(cls, name: str, size, position, rotation=None) -> "Obstacle":
        return cls(name, Shape("box", size=tuple(float(s) for s in size)), _pose(position, rotation))

    @classmethod
    def sphere(cls, name: str, radius: float, position) -> "Obstacle":
        return cls(name, Shape("sphere", radius=float(radius)), _pose(position))

    @classmethod
    def cylinder(cls, name: str, radius: float, length: float, position, rotation=None) -> "Obstacle":
        return cls(name, Shape("cylinder", radius=float(radius), length=float(length)), _pose(position, rotation))

    @classmethod
    def capsule(cls, name: str, radius: float, length: float, position, rotation=None) -> "Obstacle":
        return cls(name, Shape("capsule", radius=float(radius), length=float(length)), _pose(position, rotation))


def _pose(position, rotation=None) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = position
    if rotation is not None:
        pose[:3, :3] = rotation
    return pose


@dataclass
class CheckCounter:
    """How much checking was done: configurations, and how many of them needed fcl."""

    configurations: int = 0
    exact_configurations: int = 0
    exact_pair_queries: int = 0

    def reset(self) -> None:
        self.configurations = self.exact_configurations = self.exact_pair_queries = 0


@dataclass(frozen=True, eq=False)
class _Primitive:
    okind: int
    oparam: np.ndarray
    ikind: int
    iparam: np.ndarray
    exact: bool
    radius: float
    offset: np.ndarray  # kernel frame in the shape frame (non-identity for meshes only)
    geometry: object    # fcl geometry
    padding_by_distance: float = 0.0  # meshes: padding applied as a distance query


def _primitive(shape: Shape, padding: float = 0.0) -> _Primitive:
    """Outer/inner kernel shapes and the fcl geometry of one shape grown by ``padding``.

    Padding grows spheres, capsules and cylinders by ``padding`` in radius (and cylinder
    length), and box half-extents by ``padding`` (a superset of the exact offset surface).
    """
    identity = np.eye(4)
    p = float(padding)
    if shape.kind == "box":
        half = np.asarray(shape.size, dtype=float) / 2 + p
        return _Primitive(gk.BOX, half, gk.BOX, half, True, float(np.linalg.norm(half)), identity, fcl.Box(*(2 * half)))
    if shape.kind == "sphere":
        r = shape.radius + p
        params = np.array([r, 0.0, 0.0])
        return _Primitive(gk.SWEPT_SPHERE, params, gk.SWEPT_SPHERE, params, True, r, identity, fcl.Sphere(r))
    if shape.kind == "capsule":
        r, h = shape.radius + p, shape.length / 2
        params = np.array([r, h, 0.0])
        return _Primitive(gk.SWEPT_SPHERE, params, gk.SWEPT_SPHERE, params, True, r + h, identity, fcl.Capsule(r, 2 * h))
    if shape.kind == "cylinder":
        r, h = shape.radius + p, shape.length / 2 + p
        core = np.array([r / math.sqrt(2.0), r / math.sqrt(2.0), h])
        return _Primitive(gk.CYLINDER_BOUND, np.array([r, r, h]), gk.CYLINDER_CORE, core, False, math.hypot(r, h),
                          identity, fcl.Cylinder(r, 2 * h))
    if shape.kind == "mesh":
        low, high = shape.vertices.min(axis=0), shape.vertices.max(axis=0)
        offset = np.eye(4)
        offset[:3, 3] = (low + high) / 2
        half = (high - low) / 2 + p
        model = fcl.BVHModel()
        model.beginModel(len(shape.vertices), len(shape.faces))
        model.addSubModel(shape.vertices, shape.faces)
        model.endModel()
        return _Primitive(gk.BOX, half, gk.NO_SHAPE, np.zeros(3), False, float(np.linalg.norm(half)), offset, model, p)
    raise ValueError(f"unknown shape kind {shape.kind!r}")


def _shape_poses(robot: Robot, q: np.ndarray, base_pose: np.ndarray) -> list[np.ndarray]:
    """World poses of the robot's shapes by the plain-Python FK (the reference's own FK)."""
    links = robot.fk_reference(q, base_pose)
    return [links[s.link] @ s.origin for s in robot.shapes]


def _witnesses(obstacle: Obstacle, padding: float) -> list[tuple[_Primitive, np.ndarray]]:
    """Exact shapes inside an inexact obstacle that prove contact where its own inner shape
    cannot: for a cylinder, the inscribed box turned by 45° (with the core's unturned box the
    two cover the end faces out to 0.92 of the radius). Sound by construction: whatever
    touches a witness touches the obstacle; a witness never proves anything free."""
    if obstacle.shape.kind != "cylinder":
        return []
    r, h = obstacle.shape.radius + padding, obstacle.shape.length / 2 + padding
    half = np.array([r / math.sqrt(2.0), r / math.sqrt(2.0), h])
    turn = np.eye(4)
    turn[:2, :2] = [[math.sqrt(0.5), -math.sqrt(0.5)], [math.sqrt(0.5), math.sqrt(0.5)]]
    box = _Primitive(gk.BOX, half, gk.BOX, half, True, float(np.linalg.norm(half)), np.eye(4), fcl.Box(*(2 * half)))
    return [(box, obstacle.pose @ turn)]


def _transform(pose: np.ndarray) -> fcl.Transform:
    return fcl.Transform(pose[:3, :3], pose[:3, 3])


def _kernel_shapes(prims: list[_Primitive]) -> tuple:
    """(outer kind, outer params, inner kind, inner params, exact, bounding radius) arrays."""
    n = len(prims)
    return (
        np.array([p.okind for p in prims], dtype=np.int64),
        np.array([p.oparam for p in prims], dtype=np.float64).reshape(n, 3),
        np.array([p.ikind for p in prims], dtype=np.int64),
        np.array([p.iparam for p in prims], dtype=np.float64).reshape(n, 3),
        np.array([p.exact for p in prims], dtype=np.bool_),
        np.array([p.radius for p in prims], dtype=np.float64).reshape(n),
    )


def _self_pair_arrays(pairs: np.ndarray, radius: np.ndarray, margin: float) -> tuple:
    """(pairs, squared reach) of the self pairs, the layout of the kernels' sphere pass."""
    pairs = np.ascontiguousarray(pairs, dtype=np.int64)
    return pairs, (radius[pairs[:, 0]] + radius[pairs[:, 1]] + margin) ** 2


# ---------------------------------------------------------------------- allowed collisions
def rigid_bodies(robot: Robot) -> dict[str, int]:
    """Map each link to its rigid body: links joined by fixed joints share one."""
    body = {link: i for i, link in enumerate(robot.links)}
    for link in robot.links[1:]:
        joint = next(j for j in robot.joints.values() if j.child == link)
        if joint.type == "fixed":
            body[link] = body[joint.parent]
    return body


def _adjacent_pairs(robot: Robot) -> set[frozenset[str]]:
    body = rigid_bodies(robot)
    touching_bodies = {frozenset((body[j.parent], body[j.child])) for j in robot.joints.values()}
    pairs = set()
    for a, b in combinations(robot.links, 2):
        if body[a] == body[b] or frozenset((body[a], body[b])) in touching_bodies:
            pairs.add(frozenset((a, b)))
    return pairs


def allowed_collisions(robot: Robot, samples: int = ACM_SAMPLES, seed: int = 0) -> dict[frozenset[str], str]:
    """The allowed-collision matrix: link pair -> why it is not checked.

    Reasons: ``adjacent``, ``allowed`` (groups file), ``never`` (never in contact in
    ``samples`` random configurations; undecided pairs count as contact), ``always`` (in
    contact in every sample — like MoveIt's setup assistant; usually a modelling error, so it
    is logged as a warning). Sampled pairs are cached under the robot's files' hash.
    """
    cached = getattr(robot, "_acm_cache", {}).get((samples, seed))
    if cached is not None:
        return cached
    reasons: dict[frozenset[str], str] = {pair: "adjacent" for pair in _adjacent_pairs(robot)}
    for pair in robot.allowed_collisions:
        reasons.setdefault(pair, "allowed")
    links_with_shapes = sorted({s.link for s in robot.shapes}, key=robot.links.index)
    candidates = [frozenset(p) for p in combinations(links_with_shapes, 2) if frozenset(p) not in reasons]
    if samples > 0 and candidates:
        sampled = _sampled_reasons(robot, candidates, samples, seed)
        always = sorted(tuple(sorted(pair)) for pair, reason in sampled.items() if reason == "always")
        if always:
            log.warning("robot %s: link pairs in contact in every one of %d samples are not checked "
                        "(check the model or list them under allowed_collisions): %s", robot.name, samples, always)
        reasons.update(sampled)
    if not hasattr(robot, "_acm_cache"):
        robot._acm_cache = {}
    robot._acm_cache[(samples, seed)] = reasons
    return reasons


def _acm_cache_path(robot: Robot, samples: int, seed: int) -> Path:
    digest = hashlib.sha256()
    digest.update(robot.urdf_path.read_bytes())
    for suffix in (".yaml", ".srdf"):
        extra = robot.urdf_path.with_suffix(suffix)
        if extra.exists():
            digest.update(extra.read_bytes())
    digest.update(f"{samples}:{seed}:{_ACM_VERSION}".encode())
    return CACHE_DIR / "acm" / f"{robot.name}-{digest.hexdigest()[:16]}.json"


def _sampled_reasons(robot: Robot, candidates: list[frozenset[str]], samples: int, seed: int) -> dict[frozenset[str], str]:
    path = _acm_cache_path(robot, samples, seed)
    try:
        stored = json.loads(path.read_text())
        return {frozenset(pair): reason for *pair, reason in stored["pairs"]}
    except (OSError, ValueError, KeyError, TypeError):
        pass
    prims = [_primitive(s.shape) for s in robot.shapes]
    prim_pairs, owners = [], []
    for index, pair in enumerate(candidates):
        a, b = tuple(pair)
        for i, si in enumerate(robot.shapes):
            for j, sj in enumerate(robot.shapes):
                if i < j and {si.link, sj.link} == {a, b}:
                    prim_pairs.append((i, j))
                    owners.append(index)
    prim_pairs_array = np.array(prim_pairs, dtype=np.int64).reshape(-1, 2)
    counts = np.zeros((len(prim_pairs), 2), dtype=np.int64)
    rng = np.random.default_rng(seed)
    Q = rng.uniform(np.nan_to_num(robot.lower, neginf=-np.pi), np.nan_to_num(robot.upper, posinf=np.pi), (samples, robot.dof))
    robot_arrays = (*_robot_frames(robot, prims), *_kernel_shapes(prims))
    gk.self_pair_contacts(Q, _kinematics(robot, np.eye(4)), robot_arrays,
                          _self_pair_arrays(prim_pairs_array, robot_arrays[-1], DEFAULT_MARGIN), DEFAULT_MARGIN, counts)
    touched = np.zeros(len(candidates), dtype=np.int64)
    hits = np.full(len(candidates), samples, dtype=np.int64)
    for (maybe, hit), owner in zip(counts, owners):
        touched[owner] += maybe
        hits[owner] = min(hits[owner], samples) if hit == samples else 0
    reasons = {}
    for index, pair in enumerate(candidates):
        if touched[index] == 0:
            reasons[pair] = "never"
        elif hits[index] == samples:
            reasons[pair] = "always"
    rows = [[*sorted(pair), reason] for pair, reason in reasons.items()]
    try:
        atomic_write(path, json.dumps({"version": _ACM_VERSION, "samples": samples, "pairs": rows}))
    except OSError:
        pass  # a read-only cache only costs the sampling next time
    return reasons


def _kinematics(robot: Robot, base_pose: np.ndarray):
    """The FK arrays, cut after the last link that carries a shape: links are in topological
    order, so the links beyond it (tool frames) need no FK for collision checking."""
    k = robot.kinematics
    used = max((robot.link_index[s.link] for s in robot.shapes), default=0) + 1
    return (np.ascontiguousarray(base_pose, dtype=np.float64), *(np.ascontiguousarray(a[:used]) for a in (
        k.parent, k.origin, k.axis, k.joint_type, k.source, k.multiplier, k.offset)))


def _reach_spheres(robot: Robot, base_pose: np.ndarray, prims: list[_Primitive]) -> tuple[np.ndarray, np.ndarray]:
    """Per robot primitive, a fixed sphere (centres, radii) that contains it in every
    configuration, for dropping obstacles it can never reach.

    The frame of the first moving joint above a primitive does not move when that joint is
    revolute (it only turns about its origin); everything below it lies within the summed
    lengths of the joint offsets (plus prismatic travel) from that point. Primitives of the
    root body get radius 0 (they never move and are tested once, see ``_pairs_to_check``).
    """
    k = robot.kinematics
    link_T = robot.fk(robot.home()[None, :], base_pose)[0]
    largest = np.maximum(np.abs(robot.lower), np.abs(robot.upper))
    travel = np.zeros(len(robot.links))
    for i in range(1, len(robot.links)):
        if k.joint_type[i] == PRISMATIC:  # prismatic: the frame moves along the axis by up to this
            stroke = abs(k.multiplier[i]) * largest[k.source[i]] if k.source[i] >= 0 else 0.0
            travel[i] = abs(k.offset[i]) + stroke if np.isfinite(stroke) else np.inf
    centres, radii = [], []
    for shape, local, prim in zip(robot.shapes, _robot_frames(robot, prims)[1], prims):
        link = robot.link_index[shape.link]
        reach = float(np.linalg.norm(local[:3, 3])) + prim.radius
        anchor = None
        while link > 0:
            if k.joint_type[link] != FIXED or k.source[link] >= 0:
                anchor = link  # topmost moving joint so far
            link = k.parent[link]
        link = robot.link_index[shape.link]
        if anchor is None:
            centres.append(link_T[link] @ local[:, 3])
            radii.append(prim.radius)
            continue
        while link != anchor:
            reach += float(np.linalg.norm(k.origin[link][:3, 3])) + travel[link]
            link = k.parent[link]
        reach += travel[anchor]
        centres.append(link_T[k.parent[anchor]] @ k.origin[anchor][:, 3])
        radii.append(reach)
    return np.array(centres)[:, :3].reshape(-1, 3), np.array(radii)


def _robot_frames(robot: Robot, prims: list[_Primitive]) -> tuple[np.ndarray, np.ndarray]:
    link_of = np.array([robot.link_index[s.link] for s in robot.shapes], dtype=np.int64)
    local = np.array([s.origin @ p.offset for s, p in zip(robot.shapes, prims)]).reshape(-1, 4, 4)
    return link_of, np.ascontiguousarray(local)


# ---------------------------------------------------------------------- the checker
@dataclass
class CollisionChecker:
    """Batched validity checks of configurations of ``robot`` among ``obstacles``.

    ``classes`` limits which robot links (by collision class, see the groups file) are
    checked against the obstacles, e.g. ``{"arm"}`` while the sensor may enter unknown space.
    ``padding`` grows every obstacle (metres); ``base_pose`` places the robot's root link.
    """

    robot: Robot
    obstacles: list[Obstacle] = field(default_factory=list)
    padding: float = 0.0
    self_collision: bool = True
    classes: set[str] | None = None
    base_pose: np.ndarray | None = None
    margin: float = DEFAULT_MARGIN
    counter: CheckCounter = field(default_factory=CheckCounter)

    def __post_init__(self) -> None:
        self.base_pose = np.eye(4) if self.base_pose is None else np.asarray(self.base_pose, dtype=float)
        self._prims = [_primitive(s.shape) for s in self.robot.shapes]
        link_of, local = _robot_frames(self.robot, self._prims)
        self._shape_arrays = _kernel_shapes(self._prims)
        self._robot_arrays = (link_of, local, *self._shape_arrays)
        self._kinematics = _kinematics(self.robot, self.base_pose)
        self._reach_centres, self._reach_radii = _reach_spheres(self.robot, self.base_pose, self._prims)
        self._fcl_robot = [fcl.CollisionObject(p.geometry, fcl.Transform()) for p in self._prims]
        self._shape_link_index = [self.robot.link_index[s.link] for s in self.robot.shapes]
        classes = self.classes
        self._world_prims = [
            i for i, s in enumerate(self.robot.shapes)
            if classes is None or self.robot.collision_classes.get(s.link, "body") in classes
        ]
        body = rigid_bodies(self.robot)
        root_body = body[self.robot.links[0]]
        self._static_prims = {i for i, s in enumerate(self.robot.shapes) if body[s.link] == root_body}
        self.allowed = allowed_collisions(self.robot) if self.self_collision else {}
        pairs = []
        if self.self_collision:
            for i, j in combinations(range(len(self.robot.shapes)), 2):
                a, b = self.robot.shapes[i].link, self.robot.shapes[j].link
                if a != b and frozenset((a, b)) not in self.allowed:
                    pairs.append((i, j))
        self._self_pairs = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        self._self_arrays = _self_pair_arrays(self._self_pairs, self._shape_arrays[5], self.margin)
        self.set_obstacles(self.obstacles)

    # -- world editing
    def set_obstacles(self, obstacles: list[Obstacle]) -> None:
        names = [o.name for o in obstacles]
        duplicates = {n for n in names if names.count(n) > 1}
        if duplicates:
            raise ValueError(f"obstacle names must be unique; repeated: {sorted(duplicates)}")
        self.obstacles = list(obstacles)
        # the kernels see every obstacle, then the witnesses of the inexact ones (indices past
        # len(self.obstacles)); fcl objects are kept in the same order
        placed = [(_primitive(o.shape, self.padding), o.pose) for o in self.obstacles]
        placed += [witness for o in self.obstacles for witness in _witnesses(o, self.padding)]
        self._obstacle_prims = [prim for prim, _ in placed]
        poses = np.array([pose @ prim.offset for prim, pose in placed]).reshape(-1, 4, 4)
        self._obstacle_T = np.ascontiguousarray(poses, dtype=np.float64)
        self._obstacle_arrays = (*_kernel_shapes(self._obstacle_prims), self._obstacle_T)
        self._world_pairs = self._pairs_to_check()
        self._world_arrays = self._world_layout()
        self._fcl_obstacles = [fcl.CollisionObject(prim.geometry, _transform(pose)) for prim, pose in placed]

    def _pairs_to_check(self) -> np.ndarray:
        """(robot primitive, obstacle) pairs to test per configuration.

        Pairs whose obstacle lies beyond the primitive's reach sphere are dropped; parts that
        no joint moves are tested once here, and their pairs proven free are dropped.
        """
        obstacle_centres = self._obstacle_T[:, :3, 3]
        obstacle_radius = self._obstacle_arrays[5]
        pairs = [
            (p, o) for p in self._world_prims for o in range(len(self._obstacle_prims))
            if np.linalg.norm(self._reach_centres[p] - obstacle_centres[o])
            <= self._reach_radii[p] + obstacle_radius[o] + self.margin
        ]
        if self._static_prims and pairs:
            link_of, local = self._robot_arrays[:2]
            link_T = self.robot.fk(self.robot.home()[None, :], self.base_pose)[0]
            prim_T = np.ascontiguousarray(link_T[link_of] @ local)
            robot_shapes, obstacle_shapes = self._shape_arrays[:5], self._obstacle_arrays[:5]
            pairs = [
                (p, o) for p, o in pairs
                if p not in self._static_prims
                or gk.classify_pair(*robot_shapes, prim_T, p, *obstacle_shapes, self._obstacle_T, o, self.margin) != gk.FREE
            ]
        return np.array(pairs, dtype=np.int64).reshape(-1, 2)

    def _world_layout(self) -> tuple:
        """The world pairs grouped by robot primitive, each obstacle's centre and squared
        reach next to it (the kernels' contiguous sphere pass, see geometry_kernels)."""
        pairs = self._world_pairs[np.argsort(self._world_pairs[:, 0], kind="stable")]
        prims, starts = np.unique(pairs[:, 0], return_index=True)
        obstacle = np.ascontiguousarray(pairs[:, 1])
        centres = self._obstacle_T[obstacle, :3, 3]
        reach2 = (self._shape_arrays[5][pairs[:, 0]] + self._obstacle_arrays[5][obstacle] + self.margin) ** 2
        sphere = np.ascontiguousarray(np.vstack([centres.T, reach2[None, :]]).reshape(4, -1))
        return prims.astype(np.int64), np.append(starts, len(pairs)).astype(np.int64), obstacle, sphere

    def move_obstacle(self, name: str, pose: np.ndarray) -> None:
        index = [o.name for o in self.obstacles].index(name)
        old = self.obstacles[index]
        self.obstacles[index] = Obstacle(old.name, old.shape, np.asarray(pose, dtype=float))
        self.set_obstacles(self.obstacles)

    # -- queries
    def is_valid(self, q: np.ndarray) -> bool:
        return bool(self.is_valid_batch(np.asarray(q, dtype=float)[None, :])[0])

    def is_valid_batch(self, Q: np.ndarray) -> np.ndarray:
        """Validity of every configuration of Q (N, dof) -> bool (N,)."""
        Q = self._as_batch(Q)
        status = np.empty(len(Q), dtype=np.int64)
        self._classify(Q, status, stop_at_first=False)
        undecided = np.flatnonzero(status == gk.UNDECIDED)
        for n in undecided:
            status[n] = gk.HIT if self._exact_in_collision(Q[n]) else gk.FREE
        self.counter.configurations += len(Q)
        return status == gk.FREE

    def first_invalid(self, Q: np.ndarray) -> int:
        """Index of the first invalid configuration of Q in the given order, or -1.

        Stops at the first collision, so only the configurations up to it are counted.
        """
        Q = self._as_batch(Q)
        status = np.empty(len(Q), dtype=np.int64)
        start = 0
        while start < len(Q):
            evaluated = self._classify(Q[start:], status[start:], stop_at_first=True)
            self.counter.configurations += evaluated
            last = start + evaluated - 1
            if status[last] == gk.FREE:
                return -1
            if status[last] == gk.HIT or self._exact_in_collision(Q[last]):
                return last
            start = last + 1
        return -1

    def _as_batch(self, Q: np.ndarray) -> np.ndarray:
        Q = np.ascontiguousarray(np.atleast_2d(Q), dtype=np.float64)
        if Q.shape[1] != self.robot.dof:
            raise ValueError(f"configurations have {Q.shape[1]} values, robot {self.robot.name} has {self.robot.dof} joints")
        return Q

    def _classify(self, Q: np.ndarray, out: np.ndarray, stop_at_first: bool) -> int:
        if len(Q) == 0:
            return 0
        return gk.classify_batch(Q, self._kinematics, self._robot_arrays, self._obstacle_arrays, self._world_arrays,
                                 self._self_arrays, self.margin, stop_at_first, out)

    def _exact_in_collision(self, q: np.ndarray) -> bool:
        """Send the undecided pairs of one configuration to python-fcl."""
        self.counter.exact_configurations += 1
        status, rows = gk.undecided_pairs(q, self._kinematics, self._robot_arrays, self._obstacle_arrays,
                                          self._world_arrays, self._self_arrays, self.margin)
        if status == gk.HIT:
            return True
        link_poses = self.robot.fk(q[None, :], self.base_pose)[0]

        def pose(shape: int) -> fcl.Transform:
            return _transform(link_poses[self._shape_link_index[shape]] @ self.robot.shapes[shape].origin)

        for kind, a, b in rows:
            self.counter.exact_pair_queries += 1
            robot_object = self._fcl_robot[a]
            robot_object.setTransform(pose(a))
            if kind == 1:
                other = self._fcl_robot[b]
                other.setTransform(pose(b))
                padding = 0.0
            else:
                other = self._fcl_obstacles[b]
                padding = self._obstacle_prims[b].padding_by_distance
            if fcl.collide(robot_object, other, fcl.CollisionRequest(), fcl.CollisionResult()) > 0:
                return True
            if padding > 0.0 and fcl.distance(robot_object, other, fcl.DistanceRequest(), fcl.DistanceResult()) < padding:
                return True
        return False

    # -- introspection
    @property
    def self_pair_count(self) -> int:
        return len(self._self_pairs)

    def link_pairs_checked(self) -> list[tuple[str, str]]:
        names = {(self.robot.shapes[i].link, self.robot.shapes[j].link) for i, j in self._self_pairs}
        return sorted(names)


class ReferenceChecker:
    """Plain python-fcl, no filters: numpy FK, one manager-vs-manager collide per configuration
    for the world and one fcl query per self pair. The baseline of the benchmark and an
    independent re-check of returned paths."""

    def __init__(self, checker: CollisionChecker):
        self.robot = checker.robot
        self.base_pose = checker.base_pose
        shapes = self.robot.shapes
        self._objects = [fcl.CollisionObject(_primitive(s.shape).geometry, fcl.Transform()) for s in shapes]
        self._world_objects = [self._objects[i] for i in checker._world_prims]
        obstacle_prims = [_primitive(o.shape, checker.padding) for o in checker.obstacles]
        self._padded_meshes = [
            (fcl.CollisionObject(p.geometry, _transform(o.pose)), p.padding_by_distance)
            for o, p in zip(checker.obstacles, obstacle_prims) if p.padding_by_distance > 0
        ]
        self._obstacle_manager = fcl.DynamicAABBTreeCollisionManager()
        self._obstacle_manager.registerObjects(
            [fcl.CollisionObject(p.geometry, _transform(o.pose)) for o, p in zip(checker.obstacles, obstacle_prims)]
        )
        self._obstacle_manager.setup()
        self._robot_manager = fcl.DynamicAABBTreeCollisionManager()
        self._robot_manager.registerObjects(self._world_objects)
        self._robot_manager.setup()
        self._self_pairs = [(self._objects[i], self._objects[j]) for i, j in checker._self_pairs]

    def is_valid(self, q: np.ndarray) -> bool:
        poses = _shape_poses(self.robot, np.asarray(q, dtype=float), self.base_pose)
        for obj, pose in zip(self._objects, poses):
            obj.setTransform(_transform(pose))
        self._robot_manager.update()
        data = fcl.CollisionData(request=fcl.CollisionRequest())
        if self._world_objects and len(self._obstacle_manager.getObjects()):
            self._robot_manager.collide(self._obstacle_manager, data, fcl.defaultCollisionCallback)
            if data.result.is_collision:
                return False
        for mesh, padding in self._padded_meshes:
            for obj in self._world_objects:
                if fcl.distance(obj, mesh, fcl.DistanceRequest(), fcl.DistanceResult()) < padding:
                    return False
        for a, b in self._self_pairs:
            if fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0:
                return False
        return True

    def is_valid_batch(self, Q: np.ndarray) -> np.ndarray:
        return np.array([self.is_valid(q) for q in np.atleast_2d(Q)], dtype=bool)
