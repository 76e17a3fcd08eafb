"""``workbench bench mbm``: a MotionBenchMaker-style Panda benchmark, carried by the product.

MotionBenchMaker (Chamzas et al., "MotionBenchMaker: A Tool to Generate and Benchmark Motion
Planning Datasets", RA-L 2022) poses each problem as two MoveIt messages: a planning scene and a
motion-plan request from a fixed start to a joint goal that grasps an object of the scene. This
benchmark makes such problems from the product's own scene generators (never copied data):

* four scenarios: ``bookshelf`` (boards, sides and back, objects on the boards), ``box`` (an
  open box with objects inside), ``cage`` (posts and bars around the robot, boxes inside) and
  ``table`` (a table with objects on it); the generators of :mod:`workbench.bench.panda`, and
  the open box here;
* the start is the Panda's ``default`` posture (MotionBenchMaker's start is fixed per
  scenario too); the goal puts the hand's tool point before one of the objects, approaching it
  as a grasp would (from the front on the boards and in the cage, from above into the box and on
  the table), solved by inverse kinematics collision-free in the padded scene. No planner
  decides which problems are kept.

Each problem is written in MotionBenchMaker's layout and format (``<scenario>/scene0001.yaml``,
``<scenario>/request0001.yaml``: positions and quaternions as lists, objects in the robot's
root link, the joint state with the fingers' mimic joint) and read back through the MoveIt
importer, as a user's files would be. Then, side by side on each problem:

* **ours**: the whole request, timed from the files: import, world set-up, then
  ``workbench.plan`` (RDT-connect, bidirectional, with the Panda bench's options; planning,
  shortcutting and re-validation); then **ours:repeated**, the same request once more, whose
  world is kept warm (:func:`~workbench.scenes.world.warm_world`);
* **OMPL RRTConnect** behind our checker and behind plain python-fcl
  (:mod:`workbench.bench.ompl`), checking each motion at exactly our points, so at our
  resolution; its time is OMPL's planning time (set-up excluded, the path not simplified).

Every returned path is re-checked by plain python-fcl (the
:class:`~workbench.collision.reference.ReferenceChecker`) on points at most a quarter of the
planner's resolution apart, without padding (the obstacles as they are): a path that touches an
obstacle anywhere on those points counts as invalid. The result states both resolutions.
"""

from __future__ import annotations

import itertools
import json
import math
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from workbench.bench import panda
from workbench.model.ik import Target, solve_ik
from workbench.paths import atomic_write
from workbench.scenes.moveit import import_moveit, motion_plan_request_message, planning_scene_message
from workbench.scenes.schema import Scene, parse_scene
from workbench.scenes.world import World, build_world, warm_world

SCENARIOS = ("bookshelf", "box", "cage", "table")
GROUP = "panda_arm"                     # MoveIt's name of the Panda's arm group
TOOL_LINK = "panda_hand_tcp"            # the point between the fingertips
STANDOFF = 0.05                         # m between an object's surface and the tool point
RECHECK_DIVISOR = 4                     # the re-check's points are this much closer than the planner's
OURS = "ours"
OURS_REPEATED = "ours:repeated"         # the same request again: the world is kept warm
OMPL = "ompl:RRTConnect"
OMPL_PLAIN_FCL = "ompl:RRTConnect+plain-fcl"
WARMUP_TIME_LIMIT = 0.2


# ---------------------------------------------------------------------- scenarios
def open_box(rng: np.random.Generator) -> list[dict]:
    """An open box (bottom and four walls, 15-25 cm deep) in front of the robot, 4-8 objects inside."""
    x, y = rng.uniform(0.45, 0.6), rng.uniform(-0.2, 0.2)
    width, depth, height = rng.uniform(0.35, 0.45), rng.uniform(0.3, 0.4), rng.uniform(0.15, 0.25)
    floor = rng.uniform(0.0, 0.2)
    wall = 0.02
    parts = [panda._box("box_bottom", (depth, width, wall), (x, y, floor + wall / 2))]
    middle = floor + wall + height / 2
    parts += [panda._box(f"box_wall_x{i}", (wall, width, height), (x + s * (depth - wall) / 2, y, middle))
              for i, s in enumerate((-1, 1))]
    parts += [panda._box(f"box_wall_y{i}", (depth, wall, height), (x, y + s * (width - wall) / 2, middle))
              for i, s in enumerate((-1, 1))]
    inner = (depth / 2 - wall - 0.06, width / 2 - wall - 0.06)
    return parts + panda._objects(rng, int(rng.integers(4, 9)), (x - inner[0], y - inner[1], floor + wall),
                                  (x + inner[0], y + inner[1], floor + wall), "object")


GENERATORS: dict[str, Callable[[np.random.Generator], list[dict]]] = {
    "bookshelf": panda.shelf, "box": open_box, "cage": panda.cage, "table": panda.table}
TARGET_PREFIXES = {"bookshelf": "item", "box": "object", "cage": "box", "table": "object"}


def _approach(scenario: str, obstacles: list[dict], position: np.ndarray) -> np.ndarray:
    """The direction in which the hand approaches an object (unit vector)."""
    if scenario == "bookshelf":                     # into the shelf, along its depth
        yaw = obstacles[0]["rpy"][2]
        return np.array([math.cos(yaw), math.sin(yaw), 0.0])
    if scenario == "cage":                          # outwards from the robot's column
        horizontal = np.array([position[0], position[1], 0.0])
        return horizontal / np.linalg.norm(horizontal)
    return np.array([0.0, 0.0, -1.0])               # from above: into the box, onto the table


@dataclass(frozen=True)
class GeneratedProblem:
    """One generated problem: its scenario, number (from 1, as MotionBenchMaker numbers its
    files) and scene (obstacles, start, joint goal of the arm)."""

    scenario: str
    index: int
    scene: Scene


def generate_problem(scenario: str, index: int, seed: int = 0, time_limit: float = 1.0,
                     attempts: int = 50) -> GeneratedProblem:
    """Problem ``index`` of ``scenario``: a seeded scene whose start (the ``default`` posture) is
    collision-free and whose goal, found by inverse kinematics, puts the tool point before one of
    the scene's objects, pointing along its approach direction (see the module docstring)."""
    if scenario not in GENERATORS:
        raise ValueError(f"unknown scenario {scenario!r}; scenarios: {list(SCENARIOS)}")
    if index < 1:
        raise ValueError(f"problems are numbered from 1, got {index}")
    rng = np.random.default_rng([seed, SCENARIOS.index(scenario), index])
    name = f"{scenario}_{index:04d}"
    for _ in range(attempts):
        obstacles = GENERATORS[scenario](rng)
        data = {"version": 1, "name": name, "description": f"Panda, MotionBenchMaker-style {scenario} problem",
                "robot": {"urdf": "panda"}, "obstacles": obstacles, "active_joints": GROUP,
                "planner": {"planner": "rdt-connect", "bidirectional": True, "time_limit": time_limit,
                            "seed": seed, "options": dict(panda.PLANNER_OPTIONS)}}
        world = build_world(parse_scene(data, source=name))
        goal = _grasp_goal(world, scenario, obstacles, rng)
        if goal is not None:
            robot = world.robot
            start = robot.named_configurations["default"]
            data["start"] = {joint: float(start[i]) for i, joint in enumerate(robot.joint_names)}
            data["goal"] = {robot.joint_names[i]: float(goal[i]) for i in robot.indices(GROUP)}
            return GeneratedProblem(scenario, index, parse_scene(data, source=name))
    raise RuntimeError(f"{name}: no scene with a free start and a reachable grasp in {attempts} draws")


def _grasp_goal(world: World, scenario: str, obstacles: list[dict], rng: np.random.Generator) -> np.ndarray | None:
    """A collision-free arm configuration before one of the scene's objects (tried in random
    order), or None when the start is not free or no object can be reached."""
    robot = world.robot
    start = robot.named_configurations["default"]
    if not world.checker.is_valid(start):
        return None
    targets = [o for o in obstacles if o["name"].startswith(TARGET_PREFIXES[scenario])]
    for k in rng.permutation(len(targets))[:6]:
        target = targets[int(k)]
        position = np.asarray(target["position"], dtype=float)
        approach = _approach(scenario, obstacles, position)
        size = np.asarray(target["size"], dtype=float)
        reach = 0.5 * (size[2] if approach[2] else float(np.linalg.norm(size[:2])))   # half extent, at most
        pre_grasp = position - approach * (reach + STANDOFF)
        result = solve_ik(robot, Target(TOOL_LINK, tuple(pre_grasp), axes=[((0.0, 0.0, 1.0), tuple(approach), 1.0)]),
                          start, GROUP, base_pose=world.base_pose, is_valid=world.checker.is_valid,
                          seed=int(rng.integers(2**31)), attempts=8)
        if result.ok and world.space.distance(result.configuration, start) > world.space.resolution:
            return result.configuration
    return None


# ---------------------------------------------------------------------- files
@dataclass(frozen=True)
class ProblemFiles:
    """Where a problem's planning scene and motion-plan request were written."""

    scenario: str
    index: int
    scene: Path
    request: Path


def write_problem(problem: GeneratedProblem, folder: str | Path) -> ProblemFiles:
    """``folder/<scenario>/sceneNNNN.yaml`` and ``requestNNNN.yaml``, MotionBenchMaker's layout."""
    scene = problem.scene
    target = Path(folder) / problem.scenario
    target.mkdir(parents=True, exist_ok=True)
    files = ProblemFiles(problem.scenario, problem.index, target / f"scene{problem.index:04d}.yaml",
                         target / f"request{problem.index:04d}.yaml")
    start, goal = dict(scene.start), dict(scene.goal)
    atomic_write(files.scene, _yaml(planning_scene_message(scene, start)))
    atomic_write(files.request, _yaml(motion_plan_request_message(scene, start, goal, GROUP, scene.planner.time_limit)))
    return files


def _yaml(message: dict) -> str:
    """YAML as MotionBenchMaker writes it: lists of numbers on one line (``[x, y, z]``)."""
    return yaml.dump(message, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), sort_keys=False,
                     default_flow_style=None)


def read_problem(files: ProblemFiles) -> tuple[Scene, list[str]]:
    """The scene of a problem's two files, through the MoveIt importer, and its warnings."""
    imported = import_moveit(files.scene, files.request)
    return imported.validated(files.scene.parent), imported.warnings


# ---------------------------------------------------------------------- re-check
def colliding_points(reference, space, path: np.ndarray, resolution: float) -> int:
    """How many points of ``path``, taken at most ``resolution`` apart (weighted L1, metric
    units) along its segments, ``reference`` (plain fcl) finds in collision."""
    path = np.asarray(path, dtype=float)
    points = [path[:1]]
    for a, b in itertools.pairwise(path):
        n = max(1, math.ceil(space.distance(a, b) / resolution - 1e-9))
        points.append(space.interpolate(a, b, np.arange(1, n + 1) / n))
    return int(np.count_nonzero(~reference.is_valid_batch(np.vstack(points))))


# ---------------------------------------------------------------------- runs
def plan_ours(files: ProblemFiles, time_limit: float, seed: int, label: str = OURS) -> tuple[dict, np.ndarray, World]:
    """Our whole request on a problem's files: import, world set-up (built, or kept warm from an
    earlier request on the same scene), plan (with shortcutting and re-validation). Returns the
    run's record, the path (empty without one) and the world."""
    import workbench

    started = time.perf_counter()
    scene, _ = read_problem(files)
    read = time.perf_counter()
    world = warm_world(scene)
    set_up = time.perf_counter()
    result = workbench.plan(scene, planner="rdt-connect", bidirectional=True, options=dict(panda.PLANNER_OPTIONS),
                            seed=seed, time_limit=time_limit, world=world)
    finished = time.perf_counter()
    record = {"planner": label, "solved": result.solved, "status": result.status.value,
              "time_s": finished - started, "import_s": read - started, "setup_s": set_up - started,
              "planner_time_s": float(result.details.get("planner_time_s", result.planning_time_s)),
              "path_length": float(result.path_length)}
    return record, result.path if result.solved else np.empty((0, world.robot.dof)), world


def plan_ompl(world: World, time_limit: float, seed: int, plain_fcl: bool) -> tuple[dict, np.ndarray]:
    """OMPL's RRTConnect on the world's problem (our checker, or plain fcl), at our resolution."""
    from workbench import problem_from_scene
    from workbench.bench.ompl import OmplSetup

    setup = OmplSetup(world, problem_from_scene(world, seed=seed))
    record = setup.solve("RRTConnect", time_limit, plain_fcl, keep_path=True)
    path = record.pop("path")
    return {"planner": OMPL_PLAIN_FCL if plain_fcl else OMPL, "solved": record["solved"],
            "status": record["status"], "time_s": record["time_s"], "import_s": None, "setup_s": None,
            "planner_time_s": record["time_s"], "path_length": record["path_length"]}, path


def run_mbm_benchmark(problems: int = 10, time_limit: float = 1.0, seed: int = 0, output: str | Path | None = None,
                      ompl: bool = True, recheck_padding: float = 0.0, progress: bool = False,
                      scenarios: tuple[str, ...] = SCENARIOS) -> dict:
    """Generate ``problems`` problems per scenario, write them to ``output`` (a folder; default a
    temporary one), read each back and plan it with ours and (``ompl``) OMPL's RRTConnect behind
    our checker and behind plain fcl; re-check every path (see the module docstring). Returns
    the settings, a summary per scenario and planner, and every run."""
    import workbench
    from workbench.bench.ompl import FAIR_MOTION_CHECK, motion_check_statement
    from workbench.collision.reference import ReferenceChecker

    if problems < 1:
        raise ValueError(f"problems must be at least 1, got {problems}")
    if time_limit <= 0:
        raise ValueError(f"time_limit must be positive, got {time_limit}")
    if ompl:
        from workbench.bench.ompl import require_ompl, seed_ompl

        require_ompl()
        seed_ompl(seed)
    workbench.prepare()
    with tempfile.TemporaryDirectory(prefix="workbench-mbm-") as temporary:
        folder = Path(output) if output is not None else Path(temporary)
        generated = [generate_problem(s, i, seed, time_limit) for s in scenarios for i in range(1, problems + 1)]
        files = [write_problem(problem, folder) for problem in generated]
        _warm_up(files[0], ompl)
        runs = []
        for n, problem_files in enumerate(files):
            record, path, world = plan_ours(problem_files, time_limit, seed + n)
            repeated, repeated_path, _ = plan_ours(problem_files, time_limit, seed + n, OURS_REPEATED)
            attempts = [(record, path), (repeated, repeated_path)]
            if ompl:
                attempts += [plan_ompl(world, time_limit, seed + n, plain) for plain in (False, True)]
            reference = ReferenceChecker(world.checker, padding=recheck_padding)
            recheck_resolution = world.space.resolution / RECHECK_DIVISOR
            for record, path in attempts:
                colliding = colliding_points(reference, world.space, path, recheck_resolution) if record["solved"] else 0
                runs.append({"scenario": problem_files.scenario, "problem": problem_files.index, "seed": seed + n,
                             **record, "colliding_points": colliding, "path_valid": colliding == 0})
            if progress:
                print(f"  {problem_files.scenario} {problem_files.index:04d}: "
                      + ", ".join(f"{r['planner']} {'ok' if r['solved'] else r['status']} {r['time_s'] * 1e3:.1f} ms"
                                  for r in runs[-len(attempts):]), file=sys.stderr, flush=True)
        resolution = world.space.resolution
        report = {"settings": {"problems_per_scenario": problems, "scenarios": list(scenarios),
                               "time_limit_s": float(time_limit), "seed": int(seed),
                               "planner": {"name": "rdt-connect:bi", "options": dict(panda.PLANNER_OPTIONS)},
                               "planner_resolution": resolution, "recheck_resolution": resolution / RECHECK_DIVISOR,
                               "recheck_padding_m": float(recheck_padding), "metric_unit_m": world.space.metric_unit,
                               "ompl_motion_check": motion_check_statement(FAIR_MOTION_CHECK, resolution) if ompl else None,
                               "files": str(folder) if output is not None else None},
                  "summaries": summarize(runs), "runs": runs}
        if output is not None:
            atomic_write(folder / "results.json", json.dumps(report, indent=2, allow_nan=False))
    return report


def _warm_up(files: ProblemFiles, ompl: bool) -> None:
    """One unrecorded plan of each kind, on a world of its own (the warm-world cache stays
    empty for the timed runs), so that nothing timed loads compiled code or OMPL's planners."""
    import workbench

    scene, _ = read_problem(files)
    world = build_world(scene)
    workbench.plan(scene, planner="rdt-connect", bidirectional=True, options=dict(panda.PLANNER_OPTIONS),
                   seed=0, time_limit=WARMUP_TIME_LIMIT, world=world)
    if ompl:
        for plain in (False, True):
            plan_ompl(world, WARMUP_TIME_LIMIT, 0, plain)


# ---------------------------------------------------------------------- summary and table
def percentile(values: list[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if values else None


def summarize(runs: list[dict]) -> list[dict]:
    """Per scenario and planner, then per planner over all scenarios (scenario ``"all"``):
    solved, median and p95 time (failed runs count their time), median import (reading the
    files), set-up (import and world) and planner time, and the paths the re-check found
    colliding."""
    planners = list(dict.fromkeys(r["planner"] for r in runs))
    scenarios = list(dict.fromkeys(r["scenario"] for r in runs))
    rows = []
    for scenario in [*scenarios, "all"]:
        for planner in planners:
            mine = [r for r in runs if r["planner"] == planner and scenario in ("all", r["scenario"])]
            times = [r["time_s"] for r in mine]
            set_ups = [r["setup_s"] for r in mine if r["setup_s"] is not None]
            imports = [r["import_s"] for r in mine if r["import_s"] is not None]
            rows.append({"scenario": scenario, "planner": planner, "runs": len(mine),
                         "solved": sum(r["solved"] for r in mine),
                         "median_time_s": statistics.median(times), "p95_time_s": percentile(times, 95),
                         "median_import_s": statistics.median(imports) if imports else None,
                         "median_setup_s": statistics.median(set_ups) if set_ups else None,
                         "median_planner_time_s": statistics.median(r["planner_time_s"] for r in mine),
                         "invalid_paths": sum(r["solved"] and not r["path_valid"] for r in mine)})
    return rows


COLUMNS = ("scenario", "planner", "solved", "median ms", "p95 ms", "import ms", "set-up ms", "planner ms",
           "invalid paths")


def format_report(report: dict) -> str:
    """The settings in words, then one line per scenario and planner (times in ms)."""
    settings = report["settings"]
    lines = [(f"MotionBenchMaker-style Panda benchmark: {settings['problems_per_scenario']} problems per scenario "
              f"({', '.join(settings['scenarios'])}), {settings['time_limit_s']:g} s limit, seed {settings['seed']}"),
             (f"ours: whole request from the files (import, world set-up, plan, shortcut, re-validation), "
              f"rdt-connect:bi {settings['planner']['options']}, resolution {settings['planner_resolution']:g} "
              f"metric units ({settings['metric_unit_m']:g} m each)")]
    if settings["ompl_motion_check"]:
        lines.append(f"OMPL RRTConnect: planning time only, not simplified; {settings['ompl_motion_check']}")
    lines.append(f"every path re-checked by plain fcl at {settings['recheck_resolution']:g} metric units "
                 f"(planner: {settings['planner_resolution']:g}), padding {settings['recheck_padding_m']:g} m")
    if settings["files"]:
        lines.append(f"problem files: {settings['files']}")
    rows = [(s["scenario"], s["planner"], f"{s['solved']}/{s['runs']}", _ms(s["median_time_s"]), _ms(s["p95_time_s"]),
             _ms(s["median_import_s"]), _ms(s["median_setup_s"]), _ms(s["median_planner_time_s"]), str(s["invalid_paths"]))
            for s in report["summaries"]]
    widths = [max(len(str(row[i])) for row in [COLUMNS, *rows]) for i in range(len(COLUMNS))]

    def line(row) -> str:
        return "  ".join(str(v).ljust(w) if i < 2 else str(v).rjust(w) for i, (v, w) in enumerate(zip(row, widths)))

    return "\n".join(lines + ["", line(COLUMNS), "  ".join("-" * w for w in widths), *map(line, rows)])


def _ms(seconds: float | None) -> str:
    return "–" if seconds is None else f"{seconds * 1000:.2f}"
