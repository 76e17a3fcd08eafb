"""Scan trajectories: physical-space exploration along a path given in the workspace.

A trajectory (the meander over the KR16 cell's front wall, or any polyline) becomes sensor
positions; inverse kinematics turns each into a configuration with the sensor at the
position, its viewing axis parallel to the floor and facing the view direction, the free
joints starting from the previous configuration so that the arm keeps its posture. Poses out
of reach or in collision are skipped and reported; consecutive configurations are joined by
planning (first the straight line, which is a plan when it is free, else the planner), so
obstacles across the trajectory are bypassed along short paths in C. The sensor scans at
every pose.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from workbench.collision.acm import rigid_bodies
from workbench.collision.checker import Obstacle
from workbench.exploration.budgets import MAX_COORDINATE, MAX_SCAN_POSES, MIN_SPACING, BudgetError
from workbench.exploration.voxels import distance_to_obstacle
from workbench.model.ik import Target, solve_ik
from workbench.planning.problem import Problem, Status, path_length
from workbench.planning.solve import solve

DEFAULT_PLANNER = "rdt-connect"


# ---------------------------------------------------------------------- trajectories
def scan_trajectory(wall_x: float = 1.7, standoff: float = 0.5, half_width: float = 1.0, top: float = 1.8,
                    lines: int = 9, line_spacing: float = 0.2, poses_per_line: int = 17,
                    sensor_link: str = "tool0") -> dict:
    """A meander in the plane ``standoff`` in front of a wall at ``wall_x`` (facing -x):
    ``lines`` horizontal lines across ``2 * half_width``, from ``top`` down by
    ``line_spacing``, alternating in direction. The defaults are the KR16 cell's: 9 lines of
    2 m, z 1.8 .. 0.2 m, 17 poses each."""
    plane_x = round(wall_x - standoff, 6)
    heights = [round(top - line_spacing * i, 6) for i in range(lines)]
    segments = []
    for i, z in enumerate(heights):
        y_from, y_to = (half_width, -half_width) if i % 2 == 0 else (-half_width, half_width)
        segments.append({"from": [plane_x, y_from, z], "to": [plane_x, y_to, z]})
    return {
        "wall": {"point": [wall_x, 0.0, 0.0], "normal": [-1.0, 0.0, 0.0]},
        "standoff": round(standoff, 6),
        "view_direction": [1.0, 0.0, 0.0],
        "sensor_link": sensor_link,
        "orientation": "last link parallel to the floor, sensor looking at the wall",
        "meander": True,
        "line_length": round(2 * half_width, 6),
        "line_spacing": line_spacing,
        "poses_per_line": poses_per_line,
        "pose_count": lines * poses_per_line,
        "lines": segments,
    }


def scan_poses(trajectory: dict, max_poses: int = MAX_SCAN_POSES) -> np.ndarray:
    """The sensor positions (N, 3) of a trajectory, in order: ``poses_per_line`` evenly
    spaced points on each of its ``lines`` (from, to), or points every ``spacing`` metres
    along a ``polyline`` (its corners included). Counted and checked
    (:func:`scan_pose_count`) before any is made."""
    scan_pose_count(trajectory, max_poses)
    if "polyline" in trajectory:
        corners = np.asarray(trajectory["polyline"], dtype=float)
        spacing = float(trajectory.get("spacing", 0.125))
        points = [corners[:1]]
        for a, b in itertools.pairwise(corners):
            count = max(1, math.ceil(np.linalg.norm(b - a) / spacing - 1e-9))
            points.append(a + np.outer(np.arange(1, count + 1) / count, b - a))
        return np.concatenate(points)
    count = trajectory["poses_per_line"]
    return np.concatenate([np.linspace(line["from"], line["to"], count) for line in trajectory["lines"]])


def scan_pose_count(trajectory, max_poses: int = MAX_SCAN_POSES) -> int:
    """How many poses a trajectory gives, from its numbers alone; a :class:`BudgetError`
    naming the field unless its points are three finite coordinates within
    ``MAX_COORDINATE``, ``poses_per_line`` a whole number >= 1, ``spacing`` at least
    ``MIN_SPACING``, and the count at most ``max_poses`` (and :data:`MAX_SCAN_POSES`)."""
    limit = min(max_poses, MAX_SCAN_POSES)
    if not isinstance(trajectory, dict):
        raise BudgetError("scan trajectory must be a mapping with lines and poses_per_line, or a polyline")
    if "polyline" in trajectory:
        corners = trajectory["polyline"]
        if not isinstance(corners, list) or len(corners) < 2:
            raise BudgetError("polyline: needs a list of at least two [x, y, z] points")
        if len(corners) > limit:
            raise BudgetError(f"polyline: {len(corners):,} corners, more than the limit max_scan_poses={limit:,}")
        points = [_point(corner, f"polyline[{i}]") for i, corner in enumerate(corners)]
        spacing = trajectory.get("spacing", 0.125)
        if not (_is_number(spacing) and math.isfinite(spacing) and spacing >= MIN_SPACING):
            raise BudgetError(f"spacing: {spacing!r} is not a length of at least {MIN_SPACING:g} m")
        count = 1 + sum(max(1, math.ceil(math.dist(a, b) / spacing - 1e-9)) for a, b in itertools.pairwise(points))
    else:
        if "lines" not in trajectory or "poses_per_line" not in trajectory:
            raise BudgetError("scan trajectory needs lines (from, to) and poses_per_line, or a polyline")
        per_line, lines = trajectory["poses_per_line"], trajectory["lines"]
        if not (isinstance(per_line, int) and not isinstance(per_line, bool) and per_line >= 1):
            raise BudgetError(f"poses_per_line: {per_line!r} is not a whole number >= 1")
        if not isinstance(lines, list) or not lines:
            raise BudgetError("lines: needs a list of {from: [x, y, z], to: [x, y, z]}")
        for i, line in enumerate(lines):
            if not isinstance(line, dict) or "from" not in line or "to" not in line:
                raise BudgetError(f"lines[{i}]: needs from and to, each [x, y, z]")
            _point(line["from"], f"lines[{i}].from")
            _point(line["to"], f"lines[{i}].to")
        count = len(lines) * per_line
    if count > limit:
        raise BudgetError(f"the trajectory has {count:,} poses, more than the limit max_scan_poses={limit:,}")
    return count


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _point(value, field: str) -> tuple[float, float, float]:
    if not (isinstance(value, list | tuple) and len(value) == 3
            and all(_is_number(v) and math.isfinite(v) and abs(v) <= MAX_COORDINATE for v in value)):
        raise BudgetError(f"{field}: {str(value)[:80]} is not [x, y, z] of finite numbers within "
                          f"+-{MAX_COORDINATE:g} m")
    return tuple(float(v) for v in value)


def sensor_target(position, view=(1.0, 0.0, 0.0), link: str = "tool0") -> Target:
    """The sensor frame ``link`` at ``position``, its viewing axis (x) parallel to the floor
    and within 60 degrees of ``view``."""
    return Target(link, tuple(float(v) for v in position), axes=[((1.0, 0.0, 0.0), (math.nan, math.nan, 0.0), 1.0)],
                  facing=((1.0, 0.0, 0.0), tuple(float(v) for v in view), 0.5))


# ---------------------------------------------------------------------- poses to configurations
@dataclass
class PoseConfiguration:
    """The IK outcome of one scan pose: ``reason`` is ``reachable``, ``out of reach`` (no
    configuration puts the sensor there facing the wall) or ``in collision`` (every one that
    does collides)."""

    index: int
    position: np.ndarray
    configuration: np.ndarray | None
    reason: str


def point_inside_own_body(robot, link: str, point) -> bool:
    """Whether ``point`` (in ``link``'s frame) lies inside a collision shape rigidly attached
    to ``link`` (the KR16's ``tool0`` is the centre of its sensor head's box)."""
    bodies = rigid_bodies(robot)
    home = robot.fk(robot.home()[None, :])[0]
    frame = home[robot.link_index[link]]
    world_point = (frame @ np.append(np.asarray(point, dtype=float), 1.0))[:3]
    for shape in robot.shapes:
        if bodies[shape.link] == bodies[link]:
            placed = Obstacle("part", shape.shape, home[robot.link_index[shape.link]] @ shape.origin)
            if distance_to_obstacle(placed, world_point[None, :])[0] == 0.0:
                return True
    return False


def pose_configuration(world, target: Target, previous: np.ndarray, joints, index: int, seed: int,
                       attempts: int) -> PoseConfiguration:
    """IK for one pose from ``previous`` (free joints start there), telling apart poses out
    of reach and poses in collision: a solution that reaches the target with the right
    facing but is rejected by the checker makes the pose ``in collision``. So does, without
    IK, a target point inside an obstacle when the point lies inside the robot's own body
    (every configuration that puts it there collides)."""
    position = np.asarray(target.position, dtype=float)
    if point_inside_own_body(world.robot, target.link, target.point) and any(
            distance_to_obstacle(o, position[None, :])[0] == 0.0 for o in world.checker.obstacles()):
        return PoseConfiguration(index, position, None, "in collision")
    collided = []

    def is_valid(q: np.ndarray) -> bool:
        valid = world.checker.is_valid(q)
        collided.append(not valid)
        return valid

    result = solve_ik(world.robot, target, previous, joints, base_pose=world.base_pose, is_valid=is_valid,
                      seed=seed, attempts=attempts)
    if result.ok:
        return PoseConfiguration(index, position, result.configuration, "reachable")
    return PoseConfiguration(index, position, None, "in collision" if collided else "out of reach")


# ---------------------------------------------------------------------- the scan
@dataclass
class Segment:
    """One planned piece of the scan: from configuration ``source`` to ``target`` (indices
    into the scan's waypoint list: 0 is the start, then the reached poses, last the goal)."""

    source: int
    target: int
    method: str            # "direct" (the straight line is free) or the planner's name
    status: str
    time_s: float
    collision_checks: int
    length: float          # metric units
    waypoints: int

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class ScanResult:
    scene: str
    planner: str
    path: np.ndarray                          # (n, dof) the joint path, start to goal
    stops: list[int]                          # row of ``path`` at each reached pose
    poses: list[PoseConfiguration]
    segments: list[Segment] = field(default_factory=list)
    ik_time_s: float = 0.0
    planning_time_s: float = 0.0
    sensing_time_s: float = 0.0
    map_summary: dict | None = None
    cancelled: bool = False

    @property
    def skipped(self) -> list[PoseConfiguration]:
        return [p for p in self.poses if p.reason != "reachable"]

    @property
    def path_length(self) -> float:
        return float(sum(s.length for s in self.segments))

    @property
    def collision_checks(self) -> int:
        return int(sum(s.collision_checks for s in self.segments))

    def to_dict(self) -> dict:
        return {
            "scene": self.scene, "planner": self.planner,
            "poses": len(self.poses), "reached": len(self.poses) - len(self.skipped),
            "skipped": [{"index": p.index, "position": p.position.tolist(), "reason": p.reason} for p in self.skipped],
            "configurations": len(self.stops) + 2,
            "path_length": self.path_length, "collision_checks": self.collision_checks,
            "ik_time_s": self.ik_time_s, "planning_time_s": self.planning_time_s,
            "sensing_time_s": self.sensing_time_s,
            "segments": [s.to_dict() for s in self.segments],
            "path": self.path.tolist(), "stops": self.stops, "map": self.map_summary, "cancelled": self.cancelled,
        }


def scan_configurations(world, trajectory: dict, start: np.ndarray, joints=None, seed: int = 0,
                        attempts: int = 8) -> list[PoseConfiguration]:
    """IK of every pose of ``trajectory``, each from the last reachable configuration."""
    view = trajectory.get("view_direction", (1.0, 0.0, 0.0))
    link = trajectory.get("sensor_link", "tool0")
    previous, outcomes = np.asarray(start, dtype=float), []
    for index, position in enumerate(scan_poses(trajectory)):
        outcome = pose_configuration(world, sensor_target(position, view, link), previous, joints, index,
                                     seed + index, attempts)
        if outcome.configuration is not None:
            previous = outcome.configuration
        outcomes.append(outcome)
    return outcomes


def join(world, a: np.ndarray, b: np.ndarray, active: np.ndarray, planner: str, seed: int, time_limit: float,
         direct_first: bool = True) -> tuple[Segment, np.ndarray]:
    """Plan a -> b: the straight line when it is free (and ``direct_first``), else
    ``planner``. The segment and its path (a first, b last; empty when planning failed)."""
    started = time.perf_counter()
    checks = world.checker.counter.configurations
    if direct_first and world.local.check_motion(a, b):
        path = np.array([a, b])
        method, status = "direct", Status.SUCCESS
    else:
        result = solve(world.space, world.checker, Problem(a, b, active_joints=active, seed=seed), planner,
                       time_limit=time_limit)
        path, method, status = result.path, planner, result.status
    elapsed = time.perf_counter() - started
    ok = status is Status.SUCCESS
    segment = Segment(-1, -1, method, str(status), elapsed, world.checker.counter.configurations - checks,
                      path_length(world.space, path) if ok else 0.0, len(path) if ok else 0)
    return segment, (path if ok else np.empty((0, len(a))))


ScanObserver = Callable[[dict], None]


def run_scan(world, trajectory: dict | None = None, start: np.ndarray | None = None, goal: np.ndarray | None = None,
             planner: str = DEFAULT_PLANNER, seed: int = 0, segment_time_limit: float = 2.0, direct_first: bool = True,
             sense=None, observer: ScanObserver | None = None, ik_attempts: int = 8,
             configurations: list[PoseConfiguration] | None = None, cancel=None) -> ScanResult:
    """Scan a trajectory: pose by pose, IK (from the last reached configuration), the join
    planned from there, a scan; then the join to the goal.

    ``trajectory``, ``start`` and ``goal`` default to the scene's (``extensions.scan_trajectory``;
    without a goal the path ends at the last pose). ``sense(q)`` (optional) measures at a
    reached configuration and returns a dict for the observer (e.g. the voxels that changed).
    A pose whose segment cannot be planned within ``segment_time_limit`` is skipped with the
    reason ``no path``. ``configurations`` (of :func:`scan_configurations`) reuses IK results
    (the benchmark times planning alone). ``observer`` gets one event per pose: index, reason, configuration, and the
    sensing result. A set ``cancel`` event stops after the current pose (no goal segment).
    """
    scene = world.scene
    if trajectory is None:
        trajectory = scene.extensions.get("scan_trajectory")
        if trajectory is None:
            raise ValueError(f"scene {scene.name} has no scan trajectory (extensions.scan_trajectory)")
    start = world.configuration(scene.start if scene.start is not None else "home", "start") if start is None else start
    if goal is None and scene.goal is not None:
        goal = world.configuration(scene.goal, "goal")
    active = world.active_indices()
    if not world.checker.is_valid(start):
        raise ValueError(f"scan of {scene.name}: the start configuration is in collision")
    joints = [world.robot.joint_names[i] for i in active]
    positions = scan_poses(trajectory)
    view = trajectory.get("view_direction", (1.0, 0.0, 0.0))
    link = trajectory.get("sensor_link", "tool0")
    result = ScanResult(scene.name, planner, start[None, :].copy(), [], [])
    pieces, current, waypoint = [start[None, :]], start, 0
    rows = 1
    sensing = 0.0

    def measure(q):
        nonlocal sensing
        if sense is None:
            return {}
        began = time.perf_counter()
        report = sense(q)
        sensing += time.perf_counter() - began
        return report

    for index, position in enumerate(positions):
        if cancel is not None and cancel.is_set():
            result.cancelled = True
            break
        if configurations is not None:
            given = configurations[index]
            pose = PoseConfiguration(given.index, given.position, given.configuration, given.reason)
        else:
            began = time.perf_counter()
            pose = pose_configuration(world, sensor_target(position, view, link), current, joints, index,
                                      seed + index, ik_attempts)
            result.ik_time_s += time.perf_counter() - began
        result.poses.append(pose)
        if pose.configuration is not None:
            segment, path = join(world, current, pose.configuration, active, planner, seed + pose.index,
                                 segment_time_limit, direct_first)
            if len(path):
                waypoint += 1
                segment.source, segment.target = waypoint - 1, waypoint
                result.segments.append(segment)
                pieces.append(path[1:])
                rows += len(path) - 1
                result.stops.append(rows - 1)
                current = pose.configuration
            else:
                pose.reason, pose.configuration = "no path", None
        event = {"index": pose.index, "reason": pose.reason,
                 "configuration": None if pose.configuration is None else pose.configuration.tolist()}
        if pose.configuration is not None:
            event["sensed"] = measure(pose.configuration)
        if observer is not None:
            observer(event)
    if goal is not None and not result.cancelled:
        segment, path = join(world, current, goal, active, planner, seed + len(positions), segment_time_limit,
                             direct_first)
        segment.source, segment.target = waypoint, waypoint + 1
        result.segments.append(segment)
        pieces.append(path[1:])
    result.path = np.concatenate(pieces)
    result.planning_time_s = float(sum(s.time_s for s in result.segments))
    result.sensing_time_s = sensing
    return result
