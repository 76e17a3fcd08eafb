"""The study's planning experiments with our models, one function each; the study's figures
and findings beside them are in :mod:`workbench.studies.findings`, the commands in
:mod:`workbench.studies.commands` (``workbench study NAME``), tables in docs/task_planning.md.

* :func:`presets` — a workshop task with the five joint presets and one or more planners
  (task 1 with RDT-connect and RDT-visibility: Table 4.7; task 3 with RDT-connect: Fig. 4.7).
* :func:`abstract_scenes` — the abstract scenes x presets x planners (Fig. 4.5).
* :func:`workshop_tasks` — the five workshop tasks, all 43 joints, undivided (Fig. 4.6).
* :func:`subdivided` — task 4 undivided against divided through its approach configuration,
  with per-segment planners and joint subsets (Table 4.8).
* :func:`second_box` — a second box on the same shelf, reached from task 4's intermediate
  configuration against from the task's start (§4.5.2.2).
* :func:`grasp` — one grasp with RDT-connect, RDTPRM connect-all with no and one
  screwdriver, connect-break with one and two screwdrivers (Table 4.9).
* :func:`stored_roadmap` — queries on a loaded roadmap of the workshop against planning
  from scratch.

Every run is seeded (run i uses seed ``seed + i``); times are the whole request (planning,
shortcut, re-validation) unless a column says "planner" (the planner alone, before
shortcutting). Each case is planned once more before its timed runs (seed ``seed + runs``,
not counted), so no run pays for compiling the collision kernels. ``progress(done, total,
note)`` hears of every finished run.
"""

from __future__ import annotations

import itertools
import statistics
import tempfile
import time
from collections.abc import Callable
from dataclasses import replace
from functools import partial
from pathlib import Path

import numpy as np

import workbench
from workbench.planning.problem import PlanResult, Problem, Status, path_length
from workbench.planning.solve import solve
from workbench.scenes.files import load_scene
from workbench.scenes.world import build_world

WORKSHOP = "justin_workshop"
ABSTRACT_SCENES = ("justin_empty", "justin_wall_0.5", "justin_wall_1.0", "justin_plate", "justin_two_plates")
WORKSHOP_TASKS = ("1_deep_box", "2_waste_bin", "3_tool", "4_shelf_box", "5_sorting_box")

Progress = Callable[..., None]


def no_progress(done, total=None, note=None) -> None:
    """A progress report that goes nowhere."""


def _row(label: str, results: list, **extra) -> dict:
    times = [r.planning_time_s for r in results]
    solved = [r for r in results if r.solved]
    return {"experiment": label, **extra, "runs": len(results), "successes": len(solved),
            "min_s": min(times), "max_s": max(times), "mean_s": statistics.fmean(times),
            "std_s": statistics.stdev(times) if len(times) > 1 else 0.0, "median_s": statistics.median(times),
            "planner_mean_s": statistics.fmean(r.details.get("planner_time_s", r.planning_time_s) for r in results),
            "checks_mean": statistics.fmean(r.collision_checks for r in results),
            "length_mean": statistics.fmean(r.path_length for r in solved) if solved else None}


def _solve(world, start, goal, active, planner: str, time_limit: float, seed: int):
    return solve(world.space, world.checker, Problem(start, goal, active_joints=active, seed=seed), planner,
                 time_limit=time_limit)


def _plan(scene, world, seed: int, **settings):
    return workbench.plan(scene, seed=seed, world=world, **settings)


class _Runs:
    """Seeded runs of every case with a warm-up first, counted for the progress bar."""

    def __init__(self, cases: int, runs: int, seed: int, progress: Progress | None):
        if runs < 1:
            raise ValueError(f"runs must be at least 1, not {runs}")
        self.runs, self.seed, self.total, self.done = runs, seed, cases * runs, 0
        self.progress = progress or no_progress

    def __call__(self, note: str, plan_one: Callable[[int], object]) -> list:
        """``plan_one(seed)`` for the warm-up seed, then ``runs`` timed seeds."""
        self.progress(self.done, self.total, note)
        plan_one(self.seed + self.runs)
        results = []
        for i in range(self.runs):
            results.append(plan_one(self.seed + i))
            self.done += 1
            self.progress(self.done, self.total, note)
        return results


def _preset_endpoints(world, task, preset: str) -> tuple[np.ndarray, np.ndarray, str]:
    """Start and goal of ``task`` for ``preset``: joints a preset leaves out cannot move, so
    start and goal must agree on them. The start takes the goal's values of those joints (the
    reach starts where the goal has them), or, where that start is in collision, the goal takes
    the start's."""
    active = world.robot.indices(preset)
    inactive = np.setdiff1d(np.arange(world.robot.dof), active)
    start, goal = task.start.copy(), task.goal.copy()
    start[inactive] = task.goal[inactive]
    if world.checker.is_valid(start):
        return start, goal, "start takes the goal's inactive joints"
    start, goal = task.start.copy(), task.goal.copy()
    goal[inactive] = task.start[inactive]
    return start, goal, "goal takes the start's inactive joints"


def presets(runs: int = 20, time_limit: float = 10.0, seed: int = 0, task: str = "1_deep_box",
            planners=("rdt-connect", "rdt-visibility"), progress: Progress | None = None) -> list[dict]:
    """A workshop task with each of the robot's five presets and each planner."""
    world = build_world(load_scene(WORKSHOP))
    problem = workbench.problem_from_scene(world, task)
    timed = _Runs(len(world.robot.presets) * len(planners), runs, seed, progress)
    rows = []
    for preset in world.robot.presets:
        active = world.robot.indices(preset)
        start, goal, endpoints = _preset_endpoints(world, problem, preset)
        for planner in planners:
            results = timed(f"{preset} {planner}", partial(_solve, world, start, goal, active, planner, time_limit))
            rows.append(_row("presets", results, task=task, preset=preset, dof=len(active), planner=planner,
                             endpoints=endpoints))
    return rows


def abstract_scenes(runs: int = 20, time_limit: float = 10.0, seed: int = 0,
                    planners=("rdt-connect", "rdt-visibility"), presets=None,
                    progress: Progress | None = None) -> list[dict]:
    """Each abstract scene (zero pose to the right arm stretched forward) planned over each
    preset with each planner; start and goal differ only in the right arm, which every preset
    moves."""
    worlds = [build_world(load_scene(name)) for name in ABSTRACT_SCENES]
    names = list(presets or worlds[0].robot.presets)
    timed = _Runs(len(worlds) * len(names) * len(planners), runs, seed, progress)
    rows = []
    for world in worlds:
        problem = workbench.problem_from_scene(world)
        for preset in names:
            active = world.robot.indices(preset)
            for planner in planners:
                results = timed(f"{world.scene.name} {preset} {planner}",
                                partial(_solve, world, problem.start, problem.goal, active, planner, time_limit))
                rows.append(_row("abstract", results, scene=world.scene.name, preset=preset, dof=len(active),
                                 planner=planner))
    return rows


def workshop_tasks(runs: int = 20, time_limit: float = 10.0, seed: int = 0, planner: str = "rdt-connect",
                   progress: Progress | None = None) -> list[dict]:
    """The five workshop tasks over all 43 joints with one planner, each undivided (task 4
    without its approach configuration), as the study planned them."""
    scene = load_scene(WORKSHOP)
    world = build_world(scene)
    timed = _Runs(len(WORKSHOP_TASKS), runs, seed, progress)
    return [_row("tasks", timed(task, partial(_plan, scene, world, planner=planner, task=task, time_limit=time_limit,
                                              use_via=False)),
                 task=task, dof=world.robot.dof, planner=planner)
            for task in WORKSHOP_TASKS]


SUBDIVIDED_VARIANTS = {
    "undivided rdt-connect (43)": None,
    "divided rdt-connect (43 / 43)": [{}, {}],
    "divided rdt-connect (43 / right arm 7)": [{}, {"active_joints": "right_arm"}],
    "divided rdt-connect (no hands 19 / right arm 7)": [{"active_joints": "no_hands"}, {"active_joints": "right_arm"}],
    "divided rdt-connect / rdt-visibility (19 / 7)": [{"active_joints": "no_hands"},
                                                       {"planner": "rdt-visibility", "active_joints": "right_arm"}],
}


def subdivided(runs: int = 20, time_limit: float = 10.0, seed: int = 0,
               progress: Progress | None = None) -> list[dict]:
    """Task 4 (the low shelf box) undivided and through its approach configuration (the goal
    with the right shoulder raised 17°), with per-segment planners and subsets."""
    base = load_scene(WORKSHOP)
    world = build_world(base)
    timed = _Runs(len(SUBDIVIDED_VARIANTS), runs, seed, progress)
    rows = []
    for label, segments in SUBDIVIDED_VARIANTS.items():
        extensions = dict(base.extensions)
        if segments is not None:
            extensions["task_segments"] = {"4_shelf_box": segments}
        scene = base.model_copy(update={"extensions": extensions})
        results = timed(label, partial(_plan, scene, world, task="4_shelf_box", time_limit=time_limit,
                                       use_via=segments is not None))
        row = _row("subdivided", results, variant=label, divided=segments is not None)
        if segments is not None:
            per_segment = [[r.details["segments"][i] for r in results if len(r.details["segments"]) > i]
                           for i in range(2)]
            row["segment_mean_s"] = [statistics.fmean(s["planning_time_s"] for s in seg) if seg else None
                                     for seg in per_segment]
        rows.append(row)
    return rows


SECOND_BOX_SHIFT = -0.3
"""The second box stands on the lower shelf this far (metres, along y) from task 4's box."""


def second_box_goal(world, intermediate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The grasp of the second box (torso and right arm by inverse kinematics from task 4's
    intermediate configuration, the rest as there) and its own approach configuration (the
    grasp with the shoulder raised, as for task 4)."""
    from workbench.studies.scenes import ARM_AND_TORSO, approach_above, solve_in
    from workbench.studies.scenes import WORKSHOP_TASKS as TASK_TARGETS

    target = next(t.target for t in TASK_TARGETS if t.name == "4_shelf_box")
    x, y, z = target.position
    shifted = replace(target, position=(x, y + SECOND_BOX_SHIFT, z))
    for attempt in range(20):
        goal = solve_in(world, shifted, ARM_AND_TORSO, intermediate, seed=attempt)
        approach = approach_above(world, goal) if goal is not None else None
        if approach is not None:
            return goal, approach
    raise RuntimeError("second box: no collision-free grasp with a free approach found")


def second_box(runs: int = 20, time_limit: float = 10.0, seed: int = 0,
               progress: Progress | None = None) -> list[dict]:
    """After task 4, a second box beside the first on the lower shelf: reached from task 4's
    intermediate configuration (the hand already above the shelf) against from the task's
    start, over all 43 joints and, from the intermediate configuration, over the torso and
    right arm alone; and through the second box's own approach configuration."""
    base = load_scene(WORKSHOP)
    shelf_box = next(o for o in base.obstacles if o.name == "shelf_box")
    x, y, z = shelf_box.position
    second = shelf_box.model_copy(update={"name": "second_shelf_box", "position": [x, y + SECOND_BOX_SHIFT, z]})
    scene = base.model_copy(update={"obstacles": [*base.obstacles, second]})
    world = build_world(scene)
    task = workbench.problem_from_scene(world, "4_shelf_box")
    spec = next(t for t in scene.tasks if t.name == "4_shelf_box")
    intermediate = world.configuration(spec.via[0], "tasks.4_shelf_box.via.0")
    goal, approach = second_box_goal(world, intermediate)
    everything = np.arange(world.robot.dof)
    arm_and_torso = world.robot.indices(["torso_yaw", "torso_bend"] + [f"right_arm_{i}" for i in range(1, 8)])
    cases = [("from the task's start, 43 joints", task.start, None, everything, True),
             ("from the intermediate configuration, 43 joints", intermediate, None, everything, False),
             ("from the intermediate configuration, torso and right arm 9", intermediate, None, arm_and_torso, False),
             ("from the intermediate configuration via the box's approach, 43 joints", intermediate, approach,
              everything, False)]
    timed = _Runs(len(cases), runs, seed, progress)
    rows = []
    for label, start, via, active, from_start in cases:
        if not np.allclose(np.delete(start, active), np.delete(goal, active)):
            raise RuntimeError(f"second box, {label}: start and goal differ in joints that may not move")
        stops = [start, goal] if via is None else [start, via, goal]
        results = timed(label, lambda s, stops=stops, active=active: _chain(world, stops, active, s, time_limit))
        rows.append(_row("second_box", results, method=label, dof=len(active), from_start=from_start))
    return rows


def _chain(world, stops: list[np.ndarray], active, seed: int, time_limit: float) -> PlanResult:
    """RDT-connect stop to stop within one time limit, as one result."""
    started, checks, paths, last = time.perf_counter(), 0, [], None
    for a, b in itertools.pairwise(stops):
        left = time_limit - (time.perf_counter() - started)
        last = solve(world.space, world.checker, Problem(a, b, active_joints=active, seed=seed), "rdt-connect",
                     time_limit=max(left, 1e-3))
        checks += last.collision_checks
        if not last.solved:
            break
        paths.append(last.path if not paths else last.path[1:])
    solved = last.solved and len(paths) == len(stops) - 1
    path = np.concatenate(paths) if solved else np.empty((0, len(stops[0])))
    return PlanResult(status=Status.SUCCESS if solved else last.status, planner="rdt-connect", seed=seed,
                      joint_names=list(world.robot.joint_names), path=path,
                      path_length=path_length(world.space, path) if solved else 0.0,
                      planning_time_s=time.perf_counter() - started, collision_checks=checks)


GRASP_CASES = (
    ("one grasp, rdt-connect", "justin_grasp_cylinder", "rdt-connect", None),
    ("rdtprm connect-all, no screwdriver", "justin_grasp_cylinder", "rdtprm", "connect-all"),
    ("rdtprm connect-all, one screwdriver", "justin_grasp_one_screwdriver", "rdtprm", "connect-all"),
    ("rdtprm connect-break, one screwdriver", "justin_grasp_one_screwdriver", "rdtprm", "connect-break"),
    ("rdtprm connect-break, two screwdrivers", "justin_grasp_two_screwdrivers", "rdtprm", "connect-break"),
)


def grasp(runs: int = 20, time_limit: float = 10.0, seed: int = 0, progress: Progress | None = None) -> list[dict]:
    """The grasp-set experiments; "one grasp" plans to the first grasp of the set alone."""
    timed = _Runs(len(GRASP_CASES), runs, seed, progress)
    rows = []
    for label, name, planner, mode in GRASP_CASES:
        scene = load_scene(name)
        world = build_world(scene)
        problem = workbench.problem_from_scene(world)

        def plan_one(s, scene=scene, world=world, problem=problem, planner=planner, mode=mode):
            if mode is None:
                single = Problem(problem.start, problem.goals[0], active_joints=problem.active_joints, seed=s)
                return solve(world.space, world.checker, single, planner, time_limit=time_limit)
            return workbench.plan(scene, planner, options={"mode": mode}, seed=s, time_limit=time_limit, world=world)

        results = timed(label, plan_one)
        row = _row("grasp", results, case=label, scene=name, mode=mode or "single goal")
        if mode is not None:
            counts = [r.details.get("goal_counts", {}) for r in results]
            row["goals_reached_mean"] = statistics.fmean(c.get("reached", 0) for c in counts)
            row["goals_dropped"] = counts[0].get("dropped", 0) if counts else 0
        rows.append(row)
    return rows


def stored_roadmap(runs: int = 20, time_limit: float = 10.0, seed: int = 0, samples: int = 1000,
                   preset: str = "no_hands_left_arm", progress: Progress | None = None) -> list[dict]:
    """Build a PRM-visibility roadmap of the workshop's static obstacles over ``preset`` (the
    joints task 1 moves: base, torso, right arm), seeded with task 1's start and goal, save
    and load it; then plan task 1 on the loaded roadmap and from scratch with RDT-connect
    over the same joints."""
    from workbench.tasks.roadmaps import build_roadmap, load_roadmap, save_roadmap

    world = build_world(load_scene(WORKSHOP))
    task = workbench.problem_from_scene(world, "1_deep_box")
    active = world.robot.indices(preset)
    report = progress or no_progress
    report(0, None, f"building a roadmap of {samples:,} samples")
    started = time.perf_counter()
    stored = build_roadmap(world, "prm-visibility", active, base=task.start, samples=samples,
                           intermediate=np.array([task.start, task.goal]), seed=seed, time_limit=600.0)
    with tempfile.TemporaryDirectory() as folder:
        path = save_roadmap(stored, Path(folder) / "workshop.npz")
        loaded = load_roadmap(path, world)
    build_s = time.perf_counter() - started
    timed = _Runs(3, runs, seed, progress)
    on_roadmap = timed("query", lambda s: loaded.query(world, task.start, task.goal, time_limit=time_limit, seed=s))
    own_path = timed("query, no shortcut", lambda s: loaded.query(world, task.start, task.goal, time_limit=time_limit,
                                                                  seed=s, shortcut=False))
    scratch = timed("from scratch", lambda s: solve(
        world.space, world.checker, Problem(task.start, task.goal, active_joints=active, seed=s), "rdt-connect",
        time_limit=time_limit))
    label = f"loaded roadmap ({loaded.vertices:,} vertices, built and saved in {build_s:.1f} s)"
    return [_row("roadmap", on_roadmap, method=label, preset=preset, on_roadmap=True),
            _row("roadmap", own_path, method="the same, the roadmap's own path (no shortcut)", preset=preset,
                 on_roadmap=True),
            _row("roadmap", scratch, method="rdt-connect from scratch", preset=preset, on_roadmap=False)]

