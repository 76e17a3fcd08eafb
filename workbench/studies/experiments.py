"""The study's task-planning experiments with our models, one function (and one
``workbench bench`` target) each; tables and commands are in docs/task_planning.md.

* :func:`presets` — task 1 of the workshop with the five joint presets, RDT-connect against
  RDT-visibility (the study's Table 4.7: min, max, standard deviation and mean time).
* :func:`subdivided` — task 4 undivided against divided through its approach configuration,
  with per-segment planners and joint subsets (Table 4.8).
* :func:`grasp` — one grasp with RDT-connect, RDTPRM connect-all with no and one
  screwdriver, connect-break with one and two screwdrivers (Table 4.9).
* :func:`stored_roadmap` — queries on a loaded roadmap of the workshop against planning
  from scratch.

Every run is seeded (run i uses seed i); times are the whole request (planning, shortcut,
re-validation) unless a column says "planner" (the planner alone, before shortcutting). The
grasp and subdivided experiments plan each case once more before the timed runs (seed
``runs``, not counted), so no run pays for compiling the collision kernels.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import workbench
from workbench.planning.problem import Problem
from workbench.planning.solve import solve
from workbench.scenes.files import load_scene
from workbench.scenes.world import build_world

WORKSHOP = "justin_workshop"
TARGETS = ("presets", "subdivided", "grasp", "roadmap")


def _row(label: str, results: list, **extra) -> dict:
    times = [r.planning_time_s for r in results]
    solved = [r for r in results if r.solved]
    return {"experiment": label, **extra, "runs": len(results), "successes": len(solved),
            "min_s": min(times), "max_s": max(times), "mean_s": statistics.fmean(times),
            "std_s": statistics.stdev(times) if len(times) > 1 else 0.0, "median_s": statistics.median(times),
            "planner_mean_s": statistics.fmean(r.details.get("planner_time_s", r.planning_time_s) for r in results),
            "checks_mean": statistics.fmean(r.collision_checks for r in results),
            "length_mean": statistics.fmean(r.path_length for r in solved) if solved else None}


def presets(runs: int = 20, time_limit: float = 10.0, planners=("rdt-connect", "rdt-visibility")) -> list[dict]:
    """Task 1 with each of the robot's five presets. Joints a preset leaves out cannot move,
    so start and goal must agree on them: the start takes the goal's values of those joints
    (the reach starts where the goal has them), or, where that start is in collision, the goal
    takes the start's (``endpoints`` says which)."""
    scene = load_scene(WORKSHOP)
    world = build_world(scene)
    task = workbench.problem_from_scene(world, "1_deep_box")
    rows = []
    for preset in world.robot.presets:
        active = world.robot.indices(preset)
        inactive = np.setdiff1d(np.arange(world.robot.dof), active)
        start, goal = task.start.copy(), task.goal.copy()
        start[inactive] = task.goal[inactive]
        endpoints = "start takes the goal's inactive joints"
        if not world.checker.is_valid(start):
            start, goal = task.start.copy(), task.goal.copy()
            goal[inactive] = task.start[inactive]
            endpoints = "goal takes the start's inactive joints"
        for planner in planners:
            results = [solve(world.space, world.checker, Problem(start, goal, active_joints=active, seed=seed),
                             planner, time_limit=time_limit) for seed in range(runs)]
            rows.append(_row("presets", results, preset=preset, dof=len(active), planner=planner,
                             endpoints=endpoints, status=results[0].status.value if not results[0].solved else ""))
    return rows


SUBDIVIDED_VARIANTS = {
    "undivided rdt-connect (43)": None,
    "divided rdt-connect (43 / 43)": [{}, {}],
    "divided rdt-connect (43 / right arm 7)": [{}, {"active_joints": "right_arm"}],
    "divided rdt-connect (no hands 19 / right arm 7)": [{"active_joints": "no_hands"}, {"active_joints": "right_arm"}],
    "divided rdt-connect / rdt-visibility (19 / 7)": [{"active_joints": "no_hands"},
                                                       {"planner": "rdt-visibility", "active_joints": "right_arm"}],
}


def subdivided(runs: int = 20, time_limit: float = 10.0) -> list[dict]:
    """Task 4 (the low shelf box) undivided and through its approach configuration (the goal
    with the right shoulder raised 17°), with per-segment planners and subsets."""
    base = load_scene(WORKSHOP)
    world = build_world(base)
    rows = []
    for label, segments in SUBDIVIDED_VARIANTS.items():
        extensions = dict(base.extensions)
        if segments is not None:
            extensions["task_segments"] = {"4_shelf_box": segments}
        scene = base.model_copy(update={"extensions": extensions})
        results = [workbench.plan(scene, task="4_shelf_box", seed=seed, time_limit=time_limit,
                                  use_via=segments is not None, world=world) for seed in (runs, *range(runs))][1:]
        row = _row("subdivided", results, variant=label)
        if segments is not None:
            per_segment = [[r.details["segments"][i] for r in results if len(r.details["segments"]) > i]
                           for i in range(2)]
            row["segment_mean_s"] = [statistics.fmean(s["planning_time_s"] for s in seg) if seg else None
                                     for seg in per_segment]
        rows.append(row)
    return rows


GRASP_CASES = (
    ("one grasp, rdt-connect", "justin_grasp_cylinder", "rdt-connect", None),
    ("rdtprm connect-all, no screwdriver", "justin_grasp_cylinder", "rdtprm", "connect-all"),
    ("rdtprm connect-all, one screwdriver", "justin_grasp_one_screwdriver", "rdtprm", "connect-all"),
    ("rdtprm connect-break, one screwdriver", "justin_grasp_one_screwdriver", "rdtprm", "connect-break"),
    ("rdtprm connect-break, two screwdrivers", "justin_grasp_two_screwdrivers", "rdtprm", "connect-break"),
)


def grasp(runs: int = 20, time_limit: float = 10.0) -> list[dict]:
    """The grasp-set experiments; "one grasp" plans to the first grasp of the set alone."""
    rows = []
    for label, name, planner, mode in GRASP_CASES:
        scene = load_scene(name)
        world = build_world(scene)
        problem = workbench.problem_from_scene(world)
        results = []
        for seed in (runs, *range(runs)):   # the first is the warm-up
            if mode is None:
                single = Problem(problem.start, problem.goals[0], active_joints=problem.active_joints, seed=seed)
                results.append(solve(world.space, world.checker, single, planner, time_limit=time_limit))
            else:
                results.append(workbench.plan(scene, planner, options={"mode": mode}, seed=seed,
                                              time_limit=time_limit, world=world))
        results = results[1:]
        row = _row("grasp", results, case=label, scene=name)
        if mode is not None:
            counts = [r.details.get("goal_counts", {}) for r in results]
            row["goals_reached_mean"] = statistics.fmean(c.get("reached", 0) for c in counts)
            row["goals_dropped"] = counts[0].get("dropped", 0) if counts else 0
        rows.append(row)
    return rows


def stored_roadmap(runs: int = 20, samples: int = 1000, time_limit: float = 10.0,
                   preset: str = "no_hands_left_arm") -> list[dict]:
    """Build a PRM-visibility roadmap of the workshop's static obstacles over ``preset`` (the
    joints task 1 moves: base, torso, right arm), seeded with task 1's start and goal, save
    and load it; then plan task 1 on the loaded roadmap and from scratch with RDT-connect
    over the same joints."""
    from workbench.tasks.roadmaps import build_roadmap, load_roadmap, save_roadmap

    scene = load_scene(WORKSHOP)
    world = build_world(scene)
    task = workbench.problem_from_scene(world, "1_deep_box")
    active = world.robot.indices(preset)
    started = time.perf_counter()
    stored = build_roadmap(world, "prm-visibility", active, base=task.start, samples=samples,
                           intermediate=np.array([task.start, task.goal]), seed=0, time_limit=600.0)
    with tempfile.TemporaryDirectory() as folder:
        path = save_roadmap(stored, Path(folder) / "workshop.npz")
        loaded = load_roadmap(path, world)
    build_s = time.perf_counter() - started
    on_roadmap = [loaded.query(world, task.start, task.goal, time_limit=time_limit, seed=seed) for seed in range(runs)]
    unshortened = [loaded.query(world, task.start, task.goal, time_limit=time_limit, seed=seed, shortcut=False)
                   for seed in range(runs)]
    scratch = [solve(world.space, world.checker, Problem(task.start, task.goal, active_joints=active, seed=seed),
                     "rdt-connect", time_limit=time_limit) for seed in range(runs)]
    label = f"loaded roadmap ({loaded.vertices} vertices, built and saved in {build_s:.1f} s)"
    return [_row("roadmap", on_roadmap, method=label, preset=preset),
            _row("roadmap", unshortened, method="the same, the roadmap's own path (no shortcut)", preset=preset),
            _row("roadmap", scratch, method="rdt-connect from scratch", preset=preset)]


def _base_of(world, task) -> tuple:
    q = world.configuration(task.start)
    return tuple(np.round(q[world.robot.indices("base")], 6))


def run(target: str, runs: int = 20, time_limit: float = 10.0) -> list[dict]:
    """One experiment by name (:data:`TARGETS`)."""
    experiments = {"presets": presets, "subdivided": subdivided, "grasp": grasp, "roadmap": stored_roadmap}
    if target not in experiments:
        raise ValueError(f"unknown experiment {target!r}; known: {list(experiments)}")
    return experiments[target](runs=runs, time_limit=time_limit)


def format_rows(rows: list[dict]) -> str:
    """A table: the row's label columns, then success and times in ms."""
    if not rows:
        return ""
    labels = [k for k in rows[0] if k not in _NUMBERS and k != "experiment"]
    header = labels + ["success", "min ms", "max ms", "σ ms", "mean ms", "median ms", "planner mean ms", "checks"]
    lines = []
    for r in rows:
        lines.append([str(r[k]) for k in labels] + [f"{r['successes']}/{r['runs']}"] +
                     [f"{1e3 * r[k]:.1f}" for k in TIME_COLUMNS] +
                     [f"{r['checks_mean']:.0f}"])
    widths = [max(len(str(x)) for x in column) for column in zip(header, *lines)]
    out = ["  ".join(h.ljust(w) for h, w in zip(header, widths)), "  ".join("-" * w for w in widths)]
    out += ["  ".join(v.ljust(w) if i < len(labels) else v.rjust(w) for i, (v, w) in enumerate(zip(line, widths)))
            for line in lines]
    extras = [(r.get("segment_mean_s"), r.get("goals_reached_mean")) for r in rows]
    for r, (segments, reached) in zip(rows, extras):
        if segments is not None:
            out.append(f"  {r[labels[0]]}: segment means " + " / ".join(
                "–" if s is None else f"{1e3 * s:.1f} ms" for s in segments))
        if reached is not None:
            out.append(f"  {r[labels[0]]}: {reached:.1f} goals reached on average, {r['goals_dropped']} dropped")
    return "\n".join(out)


TIME_COLUMNS = ("min_s", "max_s", "std_s", "mean_s", "median_s", "planner_mean_s")
_NUMBERS = {"runs", "successes", "min_s", "max_s", "mean_s", "std_s", "median_s", "planner_mean_s", "checks_mean",
            "length_mean",
            "segment_mean_s", "goals_reached_mean", "goals_dropped"}
