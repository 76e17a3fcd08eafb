"""Mesh-robot planning benchmark: the Panda (triangle-mesh links, MoveIt's SRDF) among
MoveIt-style scenes of primitives, generated from a seed.

Four kinds of scene, each with 20-40 obstacles: a ``table`` with objects on it, a ``shelf``
(boards, sides, back, objects on the boards), a ``cage`` (posts and top bars around the
robot, boxes inside) and loose ``boxes``. Each generated scene holds one problem: a start and
a goal of the arm group, both collision-free, not joined by a straight line, and joined by
RDT-connect within :data:`SOLVABLE_WITHIN` seeded iterations (a pair it cannot join is drawn
again: of the first twenty scenes only ``table`` seed 3 draws such pairs, eight of them, most
likely with their ends on both sides of the table). The scenes state how RDT-connect plans them
(:data:`PLANNER_OPTIONS`). Every scene is planned ``runs`` times by each planner through
:func:`workbench.bench.runs.run_benchmark` (the same statistics, tables and files as
``workbench bench``; ``--compare-ompl`` adds OMPL's RRTConnect behind the same checker,
``--ompl-plain-fcl`` OMPL's RRTConnect behind plain python-fcl as well).
"""

from __future__ import annotations

import numpy as np

from workbench.model.robot import Robot
from workbench.planning.planners import make_planner
from workbench.planning.problem import Problem, Termination
from workbench.scenes.schema import Scene, parse_scene
from workbench.scenes.world import build_world

KINDS = ("table", "shelf", "cage", "boxes")
ARM = [f"panda_joint{i}" for i in range(1, 8)]
PLANNER_OPTIONS = {"step_size": 250.0, "join": "visibility"}
"""RDT-connect as the scenes state it: extensions of at most 250 metric units (about a tenth of
the arm's diagonal of 2265) and joins only along whole free lines. On these scenes, against the
unbounded connect rule: half the collision checks and under half the time (median)."""


def _box(name: str, size, position, yaw: float = 0.0) -> dict:
    return {"name": name, "shape": "box", "size": [float(s) for s in size], "position": [float(p) for p in position],
            "rpy": [0.0, 0.0, float(yaw)]}


def _objects(rng: np.random.Generator, count: int, low, high, prefix: str) -> list[dict]:
    """Small boxes (4-12 cm) standing at random places of the region [low, high]."""
    parts = []
    for i in range(count):
        size = rng.uniform(0.04, 0.12, 3)
        position = rng.uniform(low, high)
        position[2] = low[2] + size[2] / 2
        parts.append(_box(f"{prefix}{i}", size, position, rng.uniform(0, np.pi)))
    return parts


def table(rng: np.random.Generator) -> list[dict]:
    x, top = rng.uniform(0.45, 0.6), rng.uniform(0.2, 0.4)
    parts = [_box("table_top", (0.6, 1.2, 0.03), (x, 0.0, top - 0.015))]
    parts += [_box(f"table_leg{i}", (0.04, 0.04, top - 0.03), (x + dx, dy, (top - 0.03) / 2))
              for i, (dx, dy) in enumerate([(-0.27, -0.57), (-0.27, 0.57), (0.27, -0.57), (0.27, 0.57)])]
    return parts + _objects(rng, int(rng.integers(15, 30)), (x - 0.28, -0.58, top), (x + 0.28, 0.58, top), "object")


def shelf(rng: np.random.Generator) -> list[dict]:
    x, yaw = rng.uniform(0.55, 0.7), rng.uniform(-0.4, 0.4)
    heights = np.sort(rng.uniform(0.1, 1.0, 3))
    rotation = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])

    def place(position):
        xy = rotation @ np.asarray(position[:2])
        return (xy[0], xy[1], position[2])

    parts = [_box(f"board{i}", (0.3, 0.9, 0.02), place((x, 0.0, h)), yaw) for i, h in enumerate(heights)]
    parts += [_box(f"side{i}", (0.3, 0.02, 1.1), place((x, s * 0.46, 0.55)), yaw) for i, s in enumerate((-1, 1))]
    parts.append(_box("back", (0.02, 0.94, 1.1), place((x + 0.16, 0.0, 0.55)), yaw))
    for i, h in enumerate(heights):
        for item in _objects(rng, int(rng.integers(4, 9)), (x - 0.12, -0.4, h + 0.01), (x + 0.12, 0.4, h + 0.01),
                             f"item{i}_"):
            item["position"] = list(map(float, place(item["position"])))
            item["rpy"][2] += yaw
            parts.append(item)
    return parts


def cage(rng: np.random.Generator) -> list[dict]:
    half, height = rng.uniform(0.6, 0.75), rng.uniform(1.1, 1.3)
    corners = [(-half, -half), (-half, half), (half, -half), (half, half)]
    parts = [_box(f"post{i}", (0.04, 0.04, height), (cx, cy, height / 2)) for i, (cx, cy) in enumerate(corners)]
    parts += [_box(f"bar_x{i}", (2 * half, 0.04, 0.04), (0.0, s * half, height)) for i, s in enumerate((-1, 1))]
    parts += [_box(f"bar_y{i}", (0.04, 2 * half, 0.04), (s * half, 0.0, height)) for i, s in enumerate((-1, 1))]
    boxes = []
    while len(boxes) < int(rng.integers(12, 28)):
        item = _objects(rng, 1, (-half + 0.1, -half + 0.1, 0.0), (half - 0.1, half - 0.1, 0.0), f"box{len(boxes)}")[0]
        item["position"][2] = float(rng.uniform(0.05, height - 0.1))
        if np.hypot(*item["position"][:2]) > 0.3:            # clear of the robot's base column
            boxes.append(item)
    return parts + boxes


def boxes(rng: np.random.Generator) -> list[dict]:
    parts = []
    while len(parts) < int(rng.integers(20, 40)):
        size = rng.uniform(0.05, 0.25, 3)
        position = rng.uniform((-0.9, -0.9, 0.0), (0.9, 0.9, 1.2))
        if np.hypot(*position[:2]) > 0.3 + 0.5 * np.linalg.norm(size[:2]):
            parts.append(_box(f"box{len(parts)}", size, position, rng.uniform(0, np.pi)))
    return parts


GENERATORS = {"table": table, "shelf": shelf, "cage": cage, "boxes": boxes}


SOLVABLE_WITHIN = 5000
"""Iterations of RDT-connect (seeded) in which a drawn problem must be solved to be kept: about
a hundred times what the median problem needs. A pair it cannot join in that many has its ends
in different components of C_free, or behind passages so narrow that a one-second benchmark
says nothing about it; it is drawn again. The test is deterministic (no clock)."""


def generate_scene(kind: str, seed: int, time_limit: float = 1.0, attempts: int = 2000) -> Scene:
    """One seeded scene of ``kind`` with a start and a goal that a straight line does not join
    and that RDT-connect joins within :data:`SOLVABLE_WITHIN` iterations."""
    if kind not in GENERATORS:
        raise ValueError(f"unknown Panda scene kind {kind!r}; kinds: {list(GENERATORS)}")
    rng = np.random.default_rng(seed)
    data = {"version": 1, "name": f"panda_{kind}_{seed}", "description": f"Panda, MoveIt-style {kind} scene (seed {seed})",
            "robot": {"urdf": "panda"}, "obstacles": GENERATORS[kind](rng), "active_joints": "arm",
            "start": "default", "goal": "default",
            "planner": {"planner": "rdt-connect", "bidirectional": True, "time_limit": time_limit, "seed": seed,
                        "options": dict(PLANNER_OPTIONS)}}
    world = build_world(parse_scene(data, source=data["name"]))
    robot: Robot = world.robot
    arm = robot.indices(ARM)
    base = robot.named_configurations["default"]
    found = []
    for _ in range(attempts):
        q = base.copy()
        q[arm] = rng.uniform(robot.lower[arm], robot.upper[arm])
        if not world.checker.is_valid(q) or (found and world.local.check_motion(found[0], q)):
            continue
        found.append(q)
        if len(found) == 2:
            if _solvable(world, found[0], found[1], seed):
                break
            found = []
    if len(found) < 2:
        raise RuntimeError(f"no start/goal pair found in {data['name']}")
    data["start"], data["goal"] = ({j: float(q[robot.joint_index[j]]) for j in ARM} for q in found)
    return parse_scene(data, source=data["name"])


def _solvable(world, start: np.ndarray, goal: np.ndarray, seed: int) -> bool:
    planner = make_planner("rdt-connect", world.space, world.checker, options=dict(PLANNER_OPTIONS))
    problem = Problem(start, goal, active_joints=world.robot.indices(ARM), seed=seed)
    return planner.solve(problem, Termination.iterations(SOLVABLE_WITHIN)).solved


def panda_scenes(per_kind: int = 5, seed: int = 0, time_limit: float = 1.0) -> list[Scene]:
    return [generate_scene(kind, seed + i, time_limit) for kind in KINDS for i in range(per_kind)]
