"""Generate the study's scenes (SPEC §9, §10) into ``scenes/``.

Run ``python -m workbench.studies.scenes`` to rewrite them; the output is deterministic. Poses
that the study describes in the workspace (scan poses, grasps, task goals) become joint
values by numerical inverse kinematics: least squares on the forward kinematics
(:func:`solve_ik`) from several seeded starts, keeping the first solution that is
collision-free in the scene (with the scene's padding).

Conventions: KR16 cells have the robot base at the origin, facing +x, the scanned wall in
front of it; Justin's base joints carry its position on the floor (``base_x``, ``base_y``),
so the robot's base pose stays the identity and the floor coordinates are the world's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import least_squares

from workbench.paths import SCENES_DIR, atomic_write_text
from workbench.model.robot import Robot
from workbench.scenes.world import World, build_world, parse_scene

JUSTIN_X, JUSTIN_Y = 1.2, 1.0          # the abstract scenes' robot position (SPEC §9)
RIGHT_ARM = [f"right_arm_{i}" for i in range(1, 8)]
TORSO = ["torso_yaw", "torso_bend"]
GRASP_POINT = (0.0, -0.075, 0.12)      # in the hand frame: in front of the palm, between the fingers


# ---------------------------------------------------------------------- inverse kinematics
@dataclass
class Target:
    """Place ``point`` (in ``link``'s frame) at ``position``; optionally align link axes
    (``axes``: list of (axis in the link frame, world direction, weight); NaN components of a
    direction are free) and require a link axis to face a direction (``facing``: axis,
    direction, minimum cosine)."""

    link: str
    position: tuple[float, float, float]
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axes: list = field(default_factory=list)
    facing: tuple | None = None

    def faces(self, pose: np.ndarray) -> bool:
        if self.facing is None:
            return True
        axis, direction, min_cos = self.facing
        return float(pose[:3, :3] @ np.asarray(axis, dtype=float) @ np.asarray(direction, dtype=float)) >= min_cos


def solve_ik(world: World, target: Target, joints: list[str], base: np.ndarray, seed: int = 0,
             attempts: int = 40, tolerance: float = 2e-3, regularization: float = 0.05) -> np.ndarray | None:
    """A collision-free configuration meeting ``target`` by moving ``joints`` from ``base``,
    or None. Least squares (scipy, trust region reflective, inside the joint limits) from the
    base and from seeded random starts; a first pass pulls towards the start
    (``regularization`` per radian), so that the solution stays in the start's posture
    family, and a second pass polishes without the pull."""
    robot = world.robot
    indices = robot.indices(joints)
    link = robot.link_index[target.link]
    point = np.append(np.asarray(target.point, dtype=float), 1.0)
    goal = np.asarray(target.position, dtype=float)
    lower, upper = robot.lower[indices], robot.upper[indices]
    rng = np.random.default_rng(seed)

    def configuration(x):
        q = base.copy()
        q[indices] = x
        return q

    def residual(x, x0=None):
        pose = robot.fk(configuration(x)[None, :], world.base_pose)[0, link]
        errors = [(pose @ point)[:3] - goal]
        for axis, direction, weight in target.axes:
            direction = np.asarray(direction, dtype=float)
            bound = ~np.isnan(direction)
            errors.append(weight * (pose[:3, :3] @ np.asarray(axis, dtype=float) - direction)[bound])
        if x0 is not None:
            errors.append(regularization * (x - x0))
        return np.concatenate(errors)

    starts = [np.clip(base[indices], lower, upper)] + [rng.uniform(lower, upper) for _ in range(attempts - 1)]
    for x0 in starts:
        near = least_squares(residual, x0, bounds=(lower, upper), args=(x0,))
        solution = least_squares(residual, near.x, bounds=(lower, upper), xtol=1e-10, ftol=1e-10)
        if np.linalg.norm(solution.fun) > tolerance:
            continue
        q = configuration(solution.x)
        if target.faces(robot.fk(q[None, :], world.base_pose)[0, link]) and world.checker.is_valid(q):
            return q
    return None


# ---------------------------------------------------------------------- writing scenes
def _round(value):
    if isinstance(value, (float, np.floating)):
        return round(float(value), 9) + 0.0
    if isinstance(value, dict):
        return {k: _round(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_round(v) for v in value]
    if isinstance(value, np.ndarray):
        return _round(value.tolist())
    return value


def box(name, size, position, **extra):
    return {"name": name, "shape": "box", "size": list(size), "position": list(position), **extra}


def cylinder(name, radius, length, position, **extra):
    return {"name": name, "shape": "cylinder", "radius": radius, "length": length, "position": list(position), **extra}


def joint_values(robot: Robot, q: np.ndarray, reference: np.ndarray | None = None) -> dict[str, float]:
    """The joints of ``q`` that differ from ``reference`` (default home), by name."""
    reference = robot.home() if reference is None else reference
    return {name: float(q[i]) for i, name in enumerate(robot.joint_names) if abs(q[i] - reference[i]) > 1e-12}


def write_scene(data: dict, header: str, folder: Path = SCENES_DIR) -> Path:
    """Validate ``data`` as a scene and write it atomically as ``<name>.yaml``."""
    data = _round({"version": 1, **data})
    parse_scene(data, source=data["name"])
    text = f"# {header}\n# Generated by workbench/study_scenes.py; edit that and re-run it.\n"
    text += yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110, allow_unicode=True)
    path = Path(folder) / f"{data['name']}.yaml"
    atomic_write_text(path, text)
    return path


def world_of(data: dict) -> World:
    return build_world(parse_scene(_round({"version": 1, **data}), source=data["name"]))


# ---------------------------------------------------------------------- KR16 cells
CELL_MIN, CELL_MAX = (-0.3, -1.0, 0.0), (1.7, 1.0, 2.0)   # 2 x 2 x 2 m, robot base at the origin
KR16_PEDESTAL = 0.3        # robot base height: shoulder (A2) at 0.975 m, mid-height of the scans
SENSOR_PLANE_X = 1.2       # scan poses: 0.5 m in front of the wall


def kr16_cell_obstacles() -> list[dict]:
    """Floor, the scanned wall and the robot's pedestal. The cell's other sides stay open: the
    scan lines span the whole 2 m wall, so side walls would cut off their end poses. Surfaces
    under the robot's base stop 4 cm short of it, so that their padding never touches it."""
    (x0, y0, _), (x1, y1, z1) = CELL_MIN, CELL_MAX
    cx, cy, t = (x0 + x1) / 2, (y0 + y1) / 2, 0.05
    return [
        box("floor", (x1 - x0, y1 - y0, 0.02), (cx, cy, -0.05)),
        box("pedestal", (0.5, 0.5, KR16_PEDESTAL - 0.04), (0.0, 0.0, (KR16_PEDESTAL - 0.04) / 2)),
        box("wall_front", (t, y1 - y0, z1), (x1 + t / 2, cy, z1 / 2)),
    ]


def scan_trajectory() -> dict:
    """The meander on the front wall (SPEC §9): 9 lines of 2 m, z 1.8 .. 0.2 m, 17 poses each."""
    heights = [round(1.8 - 0.2 * i, 6) for i in range(9)]
    lines = []
    for i, z in enumerate(heights):
        y_from, y_to = (1.0, -1.0) if i % 2 == 0 else (-1.0, 1.0)
        lines.append({"from": [SENSOR_PLANE_X, y_from, z], "to": [SENSOR_PLANE_X, y_to, z]})
    return {
        "wall": {"point": [CELL_MAX[0], 0.0, 0.0], "normal": [-1.0, 0.0, 0.0]},
        "standoff": round(CELL_MAX[0] - SENSOR_PLANE_X, 6),
        "view_direction": [1.0, 0.0, 0.0],
        "sensor_link": "tool0",
        "orientation": "last link parallel to the floor, sensor looking at the wall",
        "meander": True,
        "line_length": 2.0,
        "line_spacing": 0.2,
        "poses_per_line": 17,
        "pose_count": 153,
        "lines": lines,
    }


def scan_poses(trajectory: dict) -> np.ndarray:
    """The 153 sensor positions of a scan trajectory, in meander order."""
    n = trajectory["poses_per_line"]
    points = [np.linspace(line["from"], line["to"], n) for line in trajectory["lines"]]
    return np.concatenate(points)


def kr16_sensor_target(position, view=(1.0, 0.0, 0.0)) -> Target:
    """The sensor (tool0) at ``position``, its axis parallel to the floor (SPEC §10) and
    looking at the wall (within 60 deg of ``view``)."""
    return Target("tool0", tuple(position), axes=[((1.0, 0.0, 0.0), (math.nan, math.nan, 0.0), 1.0)],
                  facing=((1.0, 0.0, 0.0), view, 0.5))


def kr16_endpoints(world: World, poses: np.ndarray, retreat: float = 0.25) -> tuple[np.ndarray, np.ndarray]:
    """Start near the first and goal near the last free pose of the trajectory, the sensor
    pulled back from the wall by ``retreat``."""
    base = world.robot.configuration({"A2": -1.3, "A3": 1.0, "A5": 0.3})   # arm raised, sensor forward
    found = []
    for candidates in (poses, poses[::-1]):
        for pose in candidates:
            aimed = base.copy()
            aimed[0] = -math.atan2(pose[1], pose[0])   # A1 turns about -z
            q = solve_ik(world, kr16_sensor_target(pose - np.array([retreat, 0.0, 0.0])), world.robot.joint_names,
                         aimed, attempts=8)
            if q is not None:
                found.append(q)
                break
        else:
            raise RuntimeError(f"no free configuration near any scan pose of {world.scene.name}")
    return found[0], found[1]


def kr16_cell(name: str, description: str, extra_obstacles: list[dict]) -> dict:
    data = {"name": name, "description": description,
            "robot": {"urdf": "kr16", "base_position": [0.0, 0.0, KR16_PEDESTAL]},
            "obstacles": kr16_cell_obstacles() + extra_obstacles, "active_joints": "arm",
            "planner": {"planner": "rdt-connect", "bidirectional": True, "time_limit": 4.0, "seed": 0},
            "extensions": {"scan_trajectory": scan_trajectory()}}
    world = world_of(data)
    start, goal = kr16_endpoints(world, scan_poses(data["extensions"]["scan_trajectory"]))
    data["start"] = joint_values(world.robot, start)
    data["goal"] = joint_values(world.robot, goal)
    return data


def kr16_scenes() -> list[tuple[dict, str]]:
    pillar = cylinder("pillar", 0.06, 2.0, (SENSOR_PLANE_X + 0.05, 0.35, 1.0))
    block = box("block", (0.6, 1.0, 2.0), (CELL_MAX[0] - 0.3, -0.5, 1.0))
    return [
        (kr16_cell("kr16_cell_empty", "KR16 hand-eye cell, 2 x 2 x 2 m, no obstacle; meander scan of the front wall.", []),
         "KR16 cell without obstacles (SPEC §9)."),
        (kr16_cell("kr16_cell_pillar_scan", "KR16 cell with a pillar in front of the robot, standing in the scan "
                   "plane: it blocks a narrow part of every scan line.", [pillar]),
         "KR16 cell with a pillar across the scan trajectory (SPEC §9)."),
        (kr16_cell("kr16_cell_block", "KR16 cell with a large block covering the right half of the scanned wall "
                   "(seen from the robot); the scan poses in front of it drop out.", [block]),
         "KR16 cell with a block over the right half of the wall (SPEC §9)."),
    ]


def exploration_cell(name: str, known_free: tuple, description: str) -> dict:
    """SPEC §10: known-free region, 0.5 m unknown zones on every side but the front (-x,
    behind the robot, where the cell is open to the operator), same outer extents."""
    outer_min = (CELL_MIN[0], CELL_MIN[1] - 0.5, 0.0)
    outer_max = (CELL_MAX[0] + 0.5, CELL_MAX[1] + 0.5, CELL_MAX[2] + 0.5)
    (kx0, ky0, kz0), (kx1, ky1, kz1) = known_free
    unknown = [  # a partition of outer box minus known box (minus the front opening)
        {"name": "unknown_back", "min": [kx1, ky0, kz0], "max": [outer_max[0], ky1, kz1]},
        {"name": "unknown_left", "min": [outer_min[0], ky1, kz0], "max": [outer_max[0], outer_max[1], kz1]},
        {"name": "unknown_right", "min": [outer_min[0], outer_min[1], kz0], "max": [outer_max[0], ky0, kz1]},
        {"name": "unknown_top", "min": [outer_min[0], outer_min[1], kz1], "max": list(outer_max)},
    ]
    hidden = [  # ground truth, outside the 2 x 2 x 2 m cell, so it is the same for both variants
        box("cabinet", (0.4, 0.35, 1.2), (0.6, 1.25, 0.6)),
        box("crate", (0.5, 0.4, 0.5), (-0.1, -1.25, 0.25)),
        cylinder("column", 0.12, 2.0, (1.95, -0.6, 1.0)),
        box("shelf_board", (0.4, 1.2, 0.03), (1.95, 0.4, 1.1)),
        box("lamp", (0.3, 0.3, 0.15), (0.5, 0.0, 2.3)),
    ]
    data = {"name": name, "description": description,
            "robot": {"urdf": "kr16", "base_position": [0.0, 0.0, KR16_PEDESTAL]},
            "obstacles": [box("floor", (outer_max[0] - outer_min[0], outer_max[1] - outer_min[1], 0.02),
                              ((outer_min[0] + outer_max[0]) / 2, (outer_min[1] + outer_max[1]) / 2, -0.05)),
                          box("pedestal", (0.5, 0.5, KR16_PEDESTAL - 0.04), (0.0, 0.0, (KR16_PEDESTAL - 0.04) / 2))],
            "hidden_obstacles": hidden, "active_joints": "arm",
            "start": "home", "goal": "home",
            "extensions": {"exploration": {
                "known_free_box": {"min": list(known_free[0]), "max": list(known_free[1])},
                "outer_box": {"min": list(outer_min), "max": list(outer_max)},
                "unknown_boxes": unknown,
                "front": "-x (open side; neither known nor an obstacle)",
                "unknown_thickness": 0.5}}}
    return data


def exploration_scenes() -> list[tuple[dict, str]]:
    open_cell = (CELL_MIN, CELL_MAX)
    narrow = ((CELL_MIN[0], -0.4, 0.0), (CELL_MAX[0], 0.6, CELL_MAX[2]))   # 1 m wide, 0.1 m to the left (+y)
    return [
        (exploration_cell("kr16_explore_open", open_cell,
                          "Exploration: the 2 x 2 x 2 m cell is known-free, surrounded by 0.5 m unknown zones."),
         "KR16 exploration cell, open variant (SPEC §10)."),
        (exploration_cell("kr16_explore_narrow", narrow,
                          "Exploration: known-free region 1 x 2 x 2 m, shifted 0.1 m left; same outer unknown extents."),
         "KR16 exploration cell, narrow variant (SPEC §10)."),
    ]


# ---------------------------------------------------------------------- Justin, abstract scenes
def justin_base(extra: dict | None = None) -> dict:
    return {"base_x": JUSTIN_X, "base_y": JUSTIN_Y, **(extra or {})}


def lowest_free_height(data: dict, obstacle: dict, configuration: dict, low: float, step: float = 0.005) -> float:
    """The lowest centre height, from ``low`` up in ``step``s, at which ``obstacle`` (added to
    the scene ``data``) leaves ``configuration`` collision-free with the scene's padding."""
    z = low
    while True:
        placed = {**obstacle, "position": [*obstacle["position"][:2], z]}
        world = world_of({**data, "obstacles": data["obstacles"] + [placed]})
        if world.checker.is_valid(world.configuration(configuration)):
            return z
        z += step


def justin_abstract(name: str, description: str, obstacles: list[dict]) -> dict:
    robot = Robot.load("justin")
    forward = joint_values(robot, robot.named_configurations["right_arm_forward"])
    return {"name": name, "description": description, "robot": {"urdf": "justin"}, "obstacles": obstacles,
            "start": justin_base(), "goal": justin_base(forward), "active_joints": "right_arm",
            "planner": {"planner": "rdt-connect", "bidirectional": True, "time_limit": 10.0, "seed": 0}}


def justin_abstract_scenes() -> list[tuple[dict, str]]:
    thickness = 0.03
    plate_size, plate_centre = (1.0, 1.6, thickness), (JUSTIN_X + 0.45 + 0.5, JUSTIN_Y)
    empty = justin_abstract("justin_empty", "Justin at x 1.2, y 1.0, no obstacles; zero pose to right arm forward.", [])
    # the plate at shoulder height, as low as the stretched arm of the goal allows (+1 cm)
    plate_z = lowest_free_height(empty, box("plate", plate_size, (*plate_centre, 0.0)), empty["goal"], 1.48) + 0.01

    def wall(distance):  # behind the robot: the goal (arm forward) stays free, as in the study
        return box("wall", (0.05, 4.0, 2.5), (JUSTIN_X - distance - 0.025, JUSTIN_Y, 1.25))

    upper = box("plate", plate_size, (*plate_centre, plate_z))
    lower = box("plate_lower", plate_size, (*plate_centre, plate_z - 0.5))
    return [
        (empty, "Justin abstract scene: empty (SPEC §9)."),
        (justin_abstract("justin_wall_0.5", "A vertical wall behind Justin, 0.5 m from the robot's centre.", [wall(0.5)]),
         "Justin abstract scene: wall 0.5 m from the robot centre (SPEC §9)."),
        (justin_abstract("justin_wall_1.0", "A vertical wall behind Justin, 1.0 m from the robot's centre.", [wall(1.0)]),
         "Justin abstract scene: wall 1.0 m from the robot centre (SPEC §9)."),
        (justin_abstract("justin_plate", "A horizontal plate in front of Justin at shoulder height, just above the "
                         "stretched right arm of the goal.", [upper]),
         "Justin abstract scene: horizontal plate at shoulder height (SPEC §9)."),
        (justin_abstract("justin_two_plates", "Two horizontal plates 0.5 m apart in front of Justin (a deep shelf); "
                         "the goal reaches into it.", [upper, lower]),
         "Justin abstract scene: two plates 0.5 m apart, a deep shelf (SPEC §9)."),
    ]


def scene_problems(world: World) -> list[str]:
    """Configurations of a scene that are in collision: start, goal, goal set (but for the
    grasps declared blocked by obstacles), tasks (with their via configurations). Empty when
    the scene is usable."""
    scene, problems = world.scene, []
    named = [("start", scene.start), ("goal", scene.goal)]
    blocked = set(scene.extensions.get("grasp_set", {}).get("blocked_goals", []))
    named += [(f"goal_set[{i}]", spec) for i, spec in enumerate(scene.goal_set or []) if i not in blocked]
    for task in scene.tasks:
        named += [(f"task {task.name} start", task.start), (f"task {task.name} goal", task.goal)]
        named += [(f"task {task.name} via[{i}]", spec) for i, spec in enumerate(task.via)]
    for label, spec in named:
        if spec is not None and not world.checker.is_valid(world.configuration(spec, label)):
            problems.append(f"{scene.name}: {label} is in collision")
    return problems


# ---------------------------------------------------------------------- Justin, workshop
HAND_DOWN = ((0.0, 0.0, 1.0), (0.0, 0.0, -1.0), 1.0)        # fingers point down
ARM_AND_TORSO = TORSO + RIGHT_ARM
TABLE_TOP = 0.80


def table(name: str, x: tuple, y: tuple, top: float = TABLE_TOP, slab: float = 0.04, leg: float = 0.05) -> list[dict]:
    """A table top with four legs, over the floor rectangle x, y."""
    parts = [box(f"{name}_top", (x[1] - x[0], y[1] - y[0], slab), ((x[0] + x[1]) / 2, (y[0] + y[1]) / 2, top - slab / 2))]
    height = top - slab
    for i, (lx, ly) in enumerate([(x[0], y[0]), (x[0], y[1]), (x[1], y[0]), (x[1], y[1])]):
        cx = lx + leg / 2 if lx == x[0] else lx - leg / 2
        cy = ly + leg / 2 if ly == y[0] else ly - leg / 2
        parts.append(box(f"{name}_leg_{i}", (leg, leg, height), (cx, cy, height / 2)))
    return parts


def open_box(name: str, centre: tuple, outer: tuple, wall: float = 0.01, bottom: float = 0.0,
             dividers: int = 0) -> list[dict]:
    """An open-topped box standing at height ``bottom`` (walls, floor, optional dividers
    across x)."""
    (cx, cy), (sx, sy, sz) = centre, outer
    z = bottom + sz / 2
    parts = [box(f"{name}_floor", (sx, sy, wall), (cx, cy, bottom + wall / 2)),
             box(f"{name}_wall_x0", (wall, sy, sz), (cx - sx / 2 + wall / 2, cy, z)),
             box(f"{name}_wall_x1", (wall, sy, sz), (cx + sx / 2 - wall / 2, cy, z)),
             box(f"{name}_wall_y0", (sx, wall, sz), (cx, cy - sy / 2 + wall / 2, z)),
             box(f"{name}_wall_y1", (sx, wall, sz), (cx, cy + sy / 2 - wall / 2, z))]
    for i in range(1, dividers + 1):
        parts.append(box(f"{name}_divider_{i}", (wall, sy, sz), (cx - sx / 2 + i * sx / (dividers + 1), cy, z)))
    return parts


def workshop_obstacles() -> list[dict]:
    """3.4 x 3.6 m floor; L-shaped table (along the back wall x = 3.4 and the left wall
    y = 3.6); wall shelves at 1.45 m and 1.9 m above table A; boxes, a tool, a waste bin."""
    floor = [box("floor", (3.4, 3.6, 0.04), (1.7, 1.8, -0.03)),   # top 1 cm below the base (padding 5 mm)
             box("wall_back", (0.05, 3.6, 2.5), (3.425, 1.8, 1.25)),
             box("wall_left", (3.4, 0.05, 2.5), (1.7, 3.625, 1.25))]
    tables = table("table_a", (2.6, 3.4), (0.9, 2.8)) + table("table_b", (1.0, 2.6), (2.8, 3.6))
    shelves = [box(f"shelf_{int(h * 100)}", (0.35, 1.6, 0.03), (3.225, 1.8, h - 0.015)) for h in (1.45, 1.9)]
    shelves += [box(f"shelf_side_{i}", (0.35, 0.02, 0.5), (3.225, y, 1.675)) for i, y in enumerate((1.0, 2.6))]
    items = (open_box("deep_box", (2.85, 1.3), (0.40, 0.35, 0.35), bottom=TABLE_TOP)
             + [box("shelf_box", (0.25, 0.20, 0.06), (3.25, 1.8, 1.45 + 0.03)),   # flat, deep on the shelf
                box("crate", (0.4, 0.3, 0.25), (3.0, 2.4, TABLE_TOP + 0.125)),
                cylinder("tool_handle", 0.015, 0.22, (1.6, 3.05, TABLE_TOP + 0.015), rpy=[0.0, math.pi / 2, 0.0]),
                box("tool_head", (0.04, 0.10, 0.03), (1.73, 3.05, TABLE_TOP + 0.015)),
                box("pliers", (0.18, 0.05, 0.02), (1.3, 3.3, TABLE_TOP + 0.01)),
                cylinder("waste_bin", 0.16, 0.45, (1.0, 0.35, 0.225))]
             + open_box("sorting_box", (2.1, 2.95), (0.36, 0.2, 0.08), bottom=TABLE_TOP, dividers=2))
    return floor + tables + shelves + items


@dataclass
class WorkshopTask:
    name: str
    description: str
    base: tuple[float, float, float]          # base x, y, yaw of start and goal
    target: Target
    hand: dict[str, float] = field(default_factory=dict)   # hand preshape of the goal


WORKSHOP_TASKS = [
    WorkshopTask("1_deep_box", "reach into a deep box on the table", (2.15, 1.55, 0.0),
                 Target("right_hand", (2.85, 1.3, TABLE_TOP + 0.22), GRASP_POINT, [HAND_DOWN])),
    WorkshopTask("2_waste_bin", "from a rest pose reach and grasp the waste bin", (1.0, 1.15, -math.pi / 2),
                 Target("right_hand", (1.0 + 0.16, 0.35, 0.45 - 0.02), GRASP_POINT,
                        [HAND_DOWN, ((0.0, -1.0, 0.0), (-1.0, 0.0, 0.0), 1.0)])),
    WorkshopTask("3_tool", "grasp a tool lying on the table", (1.85, 2.2, math.pi / 2),
                 Target("right_hand", (1.6, 3.05, TABLE_TOP + 0.015), GRASP_POINT,
                        [((0.0, -1.0, 0.0), (0.0, 0.0, -1.0), 1.0), ((1.0, 0.0, 0.0), (math.nan, 0.0, 0.0), 1.0)])),
    WorkshopTask("4_shelf_box", "pull out a hard-to-reach box from the lower wall shelf", (2.15, 2.05, 0.0),
                 Target("right_hand", (3.13, 1.8, 1.45 + 0.06 + 0.02), GRASP_POINT,     # over its top front edge
                        [((0.0, 0.0, 1.0), (1.0, 0.0, 0.0), 1.0), ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0), 1.0)])),
    WorkshopTask("5_sorting_box", "grasp a small item from a narrow sorting box", (1.85, 2.38, math.pi / 2),
                 Target("right_hand", (2.1, 2.95, TABLE_TOP + 0.05), (0.0, 0.0, 0.27),   # fingertips
                        [HAND_DOWN, ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), 1.0)]),  # spread along the compartment
                 hand={"right_thumb_flex1": 0.5}),                                 # thumb tucked in
]
SHOULDER_RAISE = math.radians(17.0)   # task 4's approach: the goal with the shoulder raised


def rest_at(robot: Robot, base: tuple) -> np.ndarray:
    x, y, yaw = base
    return robot.configuration({"base_x": x, "base_y": y, "base_yaw": yaw}, robot.named_configurations["rest"])


def workshop_scenes() -> list[tuple[dict, str]]:
    data = {"name": "justin_workshop",
            "description": "Workshop, 3.4 x 3.6 m: L-shaped work table, wall shelves at 1.45 m and 1.9 m behind "
                           "table A, boxes, tools and a waste bin; five tasks (SPEC §9).",
            "robot": {"urdf": "justin"}, "obstacles": workshop_obstacles(),
            "planner": {"planner": "rdt-connect", "bidirectional": True, "time_limit": 60.0, "seed": 0}}
    world = world_of(data)
    robot = world.robot
    tasks = []
    for number, task in enumerate(WORKSHOP_TASKS):
        start = rest_at(robot, task.base)
        needs_via = task.name.startswith("4")
        for seed in range(number, number + 20):
            goal = solve_ik(world, task.target, ARM_AND_TORSO, robot.configuration(task.hand, start), seed=seed)
            via = approach_above(world, goal) if needs_via and goal is not None else None
            if goal is not None and (via is not None or not needs_via):
                break
        else:
            raise RuntimeError(f"workshop task {task.name}: no collision-free goal (and approach) found")
        spec = {"name": task.name, "description": task.description,
                "start": joint_values(robot, start), "goal": joint_values(robot, goal)}
        if needs_via:
            spec["via"] = [joint_values(robot, via)]
        tasks.append(spec)
    data["tasks"] = tasks
    data["start"], data["goal"] = tasks[0]["start"], tasks[0]["goal"]
    return [(data, "Justin workshop with the study's five tasks (SPEC §9).")]


def approach_above(world: World, goal: np.ndarray, min_lift: float = 0.03) -> np.ndarray | None:
    """Task 4's approach configuration (SPEC §5): the goal with the right shoulder joint
    (right_arm_2) turned by 17 deg so that the hand rises (by ``min_lift`` at least) and is
    clear of the box; None when neither direction gives a free configuration that lifts."""
    robot, index = world.robot, world.robot.joint_index["right_arm_2"]
    hand = robot.link_index["right_hand"]
    height = robot.fk(goal[None, :])[0, hand, 2, 3]
    for sign in (1.0, -1.0):
        q = goal.copy()
        q[index] += sign * SHOULDER_RAISE
        if robot.lower[index] <= q[index] <= robot.upper[index] and \
                robot.fk(q[None, :])[0, hand, 2, 3] - height >= min_lift and world.checker.is_valid(q):
            return q
    return None


# ---------------------------------------------------------------------- Justin, grasp sets
GRASP_TABLE = table("table", (1.7, 2.5), (0.2, 1.8), top=0.75)
GRASP_CYLINDER = (1.95, 0.8, 0.75, 0.04, 0.30)    # x, y, standing on z, radius, height
GRASP_ACTIVE = ARM_AND_TORSO


def grasp_targets() -> list[Target]:
    """15 grasps around the cylinder: 3 heights x 5 approach directions (-30 .. 60 deg about
    the direction towards the robot); palm facing the axis, finger flex axis vertical, thumb up."""
    x, y, z, _, height = GRASP_CYLINDER
    targets = []
    for level in (0.4, 0.6, 0.8):
        for angle in np.radians(np.linspace(-30.0, 60.0, 5)):
            approach = np.array([-math.cos(angle), -math.sin(angle), 0.0])   # from the axis towards the hand
            targets.append(Target("right_hand", (x, y, z + level * height), GRASP_POINT,
                                  [((0.0, 1.0, 0.0), tuple(approach), 1.0),
                                   ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), 1.0)]))   # thumb up
    return targets


def screwdriver(name: str, x: float, y: float, z: float) -> list[dict]:
    """A cordless screwdriver standing on its battery: battery, grip, motor body."""
    return [box(f"{name}_battery", (0.09, 0.07, 0.05), (x, y, z + 0.025)),
            cylinder(f"{name}_grip", 0.02, 0.11, (x, y, z + 0.05 + 0.055)),
            box(f"{name}_body", (0.18, 0.05, 0.06), (x + 0.04, y, z + 0.16 + 0.03))]


def _blocked(data: dict, extra: list[dict], goals: list[np.ndarray]) -> set[int]:
    world = world_of({**data, "obstacles": data["obstacles"] + extra})
    return {i for i, q in enumerate(goals) if not world.checker.is_valid(q)}


def _place(data: dict, goals, fixed: list[dict], already: set[int], want: int, candidates) -> tuple[list[dict], set[int]]:
    """The first candidate screwdriver placement that blocks ``want`` more grasps (else the
    closest count), so the variants block about as many grasps as the study's."""
    best = None
    for candidate in candidates:
        blocked = _blocked(data, fixed + candidate, goals) - already
        if not _blocked(data, candidate, [world_of(data).configuration(data["start"])]):
            score = abs(len(blocked) - want)
            if best is None or score < best[0]:
                best = (score, candidate, blocked)
            if score == 0:
                break
    return best[1], best[2]


def grasp_scenes() -> list[tuple[dict, str]]:
    x, y, z, radius, height = GRASP_CYLINDER
    base = {"name": "justin_grasp_cylinder", "robot": {"urdf": "justin"},
            "obstacles": GRASP_TABLE + [cylinder("cylinder", radius, height, (x, y, z + height / 2))],
            "start": justin_base(), "active_joints": GRASP_ACTIVE,
            "planner": {"planner": "rdt-connect", "bidirectional": True, "time_limit": 60.0, "seed": 0}}
    world = world_of(base)
    start = world.configuration(base["start"])
    goals = []
    for number, target in enumerate(grasp_targets()):
        q = solve_ik(world, target, GRASP_ACTIVE, start, seed=number)
        if q is None:
            raise RuntimeError(f"grasp {number}: no collision-free configuration found")
        goals.append(q)
    base["goal_set"] = [joint_values(world.robot, q) for q in goals]
    # beside: on the right (-y), the side of the grasps that approach from the right
    one, blocked_one = _place(base, goals, [], set(), 4,
                              [screwdriver("screwdriver", x + dx, y - dy, z)
                               for dy in np.arange(0.08, 0.30, 0.01) for dx in (0.0, -0.04, 0.04)])
    two, blocked_two = _place(base, goals, one, blocked_one, 5,
                              [screwdriver("screwdriver_front", x - dx, y + dy, z)
                               for dx in np.arange(0.08, 0.30, 0.01) for dy in (0.0, 0.04, 0.08, -0.04)])

    def variant(name: str, description: str, obstacles: list[dict], blocked: set[int]) -> dict:
        grasp_set = {"grasp_point": list(GRASP_POINT), "link": "right_hand", "cylinder": list(GRASP_CYLINDER),
                     "mode": "connect-all (RDTPRM, SPEC §5)", "blocked_goals": sorted(int(i) for i in blocked)}
        return {**base, "name": name, "description": description, "obstacles": base["obstacles"] + obstacles,
                "extensions": {"grasp_set": grasp_set}}

    return [
        (variant("justin_grasp_cylinder", "A cylinder on a table in front of Justin with 15 grasp configurations.",
                 [], set()),
         "Justin grasp set: cylinder with 15 grasps (SPEC §5, §9)."),
        (variant("justin_grasp_one_screwdriver", f"The cylinder with a cordless screwdriver beside it, which blocks "
                 f"{len(blocked_one)} grasps.", one, blocked_one),
         "Justin grasp set with one screwdriver beside the cylinder (SPEC §9)."),
        (variant("justin_grasp_two_screwdrivers", f"The cylinder with a screwdriver beside it and a second one in "
                 f"front: {len(blocked_one)} + {len(blocked_two)} grasps blocked.", one + two, blocked_one | blocked_two),
         "Justin grasp set with a second screwdriver in front (SPEC §9)."),
    ]


# ---------------------------------------------------------------------- all
def all_scenes() -> list[tuple[dict, str]]:
    return kr16_scenes() + exploration_scenes() + justin_abstract_scenes() + workshop_scenes() + grasp_scenes()


def main() -> None:
    for data, header in all_scenes():
        problems = scene_problems(world_of(data))
        if problems:
            raise RuntimeError("; ".join(problems))
        print(f"wrote {write_scene(data, header)}")


if __name__ == "__main__":
    main()
