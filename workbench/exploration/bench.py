"""The study's exploration experiments as benchmarks (medians over seeded runs).

- :func:`bench_scan`: planning the meander scan of the KR16 cells (IK once per scene, then
  the joins planned ``runs`` times per planner with seeds 0, 1, ...).
- :func:`bench_viewpoints`: the time for ``count`` view-point candidates per method and
  distance limit in the exploration cells (the initial map).
- :func:`bench_explore`: exploration runs per method: known-C fraction per iteration.
- :func:`bench_sensing`: one map update after a scan (sensing, fusion, the checkers' voxel
  layers), per sensor model.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from workbench import terminal
from workbench.exploration.loop import ExploreOptions, explore, prepare
from workbench.exploration.mapped_world import METHODS
from workbench.exploration.scan import run_scan, scan_configurations
from workbench.exploration.sensors import MapSensing, Sensor, sensor_pose
from workbench.exploration.viewpoints import generate_candidates
from workbench.planning import catalog
from workbench.scenes.files import load_scene
from workbench.scenes.world import build_world

SCAN_SCENES = ["kr16_cell_empty", "kr16_cell_pillar_scan", "kr16_cell_block"]
EXPLORE_SCENES = ["kr16_explore_open", "kr16_explore_narrow"]


def _no_progress(done, total=None, note=None) -> None:
    """A progress report that goes nowhere."""


def _median(values) -> float:
    values = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return float(statistics.median(values)) if values else math.nan


def bench_scan(scenes=None, planners=None, runs: int = 20, direct_first: bool = True,
               sense: bool = False, seed: int = 0, segment_time_limit: float = 2.0, progress=None) -> list[dict]:
    """One row per (scene, planner): medians of planning time, path length and checks over
    ``runs`` seeds (``seed``, ``seed + 1``, ...), the successful runs, and the skipped poses (IK
    is done once). ``progress(done, total, note)`` hears of every run."""
    report = progress or _no_progress
    scenes, planners = list(scenes or SCAN_SCENES), list(planners or catalog.planner_names("tree"))
    total = len(scenes) * len(planners) * runs
    rows = []
    for name in scenes:
        report(len(rows) * runs, total, f"{name}: inverse kinematics of the poses")
        world = build_world(load_scene(name))
        start = world.configuration(world.scene.start)
        trajectory = world.scene.extensions.get("scan_trajectory")
        if trajectory is None:
            raise ValueError(f"scene {name} has no scan trajectory (extensions.scan_trajectory)")
        joints = [world.robot.joint_names[i] for i in world.active_indices()]
        began = time.perf_counter()
        poses = scan_configurations(world, trajectory, start, joints)
        ik_time = time.perf_counter() - began
        sensing = MapSensing(world) if sense else None
        for planner in planners:
            results = []
            for run in range(runs):
                report(len(rows) * runs + run, total, f"{name} {planner}")
                results.append(run_scan(world, trajectory, planner=planner, seed=seed + run, direct_first=direct_first,
                                        segment_time_limit=segment_time_limit, configurations=poses, sense=sensing))
            complete = [r for r in results if all(s.status == "success" for s in r.segments)]
            rows.append({
                "scene": name, "planner": planner, "runs": runs, "complete": len(complete),
                "poses": len(poses), "skipped": sum(p.reason != "reachable" for p in poses),
                "configurations": len(results[0].stops) + 2, "ik_time_s": ik_time,
                "planning_time_median_s": _median([r.planning_time_s for r in results]),
                "planning_time_max_s": max(r.planning_time_s for r in results),
                "path_length_median": _median([r.path_length for r in complete]),
                "checks_median": _median([r.collision_checks for r in results]),
                "planned_segments": _median([sum(s.method != "direct" for s in r.segments) for r in results]),
                "sensing_time_median_s": _median([r.sensing_time_s for r in results]) if sense else None,
            })
    return rows


def bench_viewpoints(scenes=None, methods=None, limits=(math.inf, 50.0, 10.0), count: int = 100,
                     runs: int = 5, seed: int = 0, time_limit: float = 30.0, progress=None) -> list[dict]:
    """One row per (scene, method, limit): median time and samples for ``count`` candidates
    from the start in the initial map, over ``runs`` seeds from ``seed`` (each set within
    ``time_limit`` seconds)."""
    report = progress or _no_progress
    scenes, methods = list(scenes or EXPLORE_SCENES), list(methods or METHODS)
    total = len(scenes) * sum(1 if m == "M0" else len(limits) for m in methods) * runs
    rows = []
    for name in scenes:
        for method in methods:
            mapped = prepare(build_world(load_scene(name)), ExploreOptions(method=method))
            for limit in ([math.inf] if method == "M0" else limits):
                sets = []
                for run in range(runs):
                    report(len(rows) * runs + run, total, f"{name} {method} limit {limit:g}")
                    sets.append(generate_candidates(mapped, method, count, mapped.start,
                                                    np.random.default_rng(seed + run), limit, time_limit=time_limit))
                rows.append({"scene": name, "method": method, "limit": None if math.isinf(limit) else limit,
                             "runs": runs, "count": count,
                             "found_median": _median([len(s.candidates) for s in sets]),
                             "time_median_s": _median([s.time_s for s in sets]),
                             "samples_median": _median([s.samples for s in sets])})
    return rows


def bench_explore(scenes=None, methods=None, runs: int = 5, iterations: int = 5, score: str = "mer",
                  seed: int = 0, progress=None) -> list[dict]:
    """One row per (scene, method): median known fraction per iteration over ``runs`` seeds
    from ``seed`` and the median run time; ``progress`` hears of every iteration."""
    report = progress or _no_progress
    scenes, methods = list(scenes or EXPLORE_SCENES), list(methods or METHODS)
    total = len(scenes) * len(methods) * runs * iterations
    rows = []
    for name in scenes:
        for method in methods:
            results = []
            for run in range(runs):
                done = (len(rows) * runs + run) * iterations

                def heard(event, done=done, note=f"{name} {method} seed {seed + run}"):
                    if event["type"] == "iteration":
                        report(done + event["data"]["iteration"], total, note)

                results.append(explore(build_world(load_scene(name)),
                                       ExploreOptions(method=method, iterations=iterations, seed=seed + run,
                                                      score=score), observer=heard))
            fractions = np.array([[r.known_fraction for r in result.iterations] for result in results])
            rows.append({"scene": name, "method": method, "score": score, "runs": runs,
                         "known_fraction_median": np.median(fractions, axis=0).tolist(),
                         "time_median_s": _median([r.time_s for r in results]),
                         "contacts_median": _median([sum(m.status == "contact" for m in r.motions) for r in results])})
    return rows


def format_rows(rows: list[dict]) -> str:
    """A plain table of the rows: times (keys ending in ``_s`` or ``_ms``) in milliseconds,
    counts with thousands separators, lists of fractions as percentages."""
    if not rows:
        return "(no rows)"
    columns = list(rows[0])

    def header(key: str) -> str:
        return key[:-2] + "_ms" if key.endswith("_s") else key

    def cell(key: str, value) -> str:
        if value is None or (isinstance(value, float) and math.isnan(value)):
            return "–"
        if isinstance(value, list):
            return " ".join(f"{100 * v:.0f}" for v in value)
        if key.endswith("_s"):
            return terminal.milliseconds(value)
        if key.endswith("_ms"):
            return f"{value:,.2f}"
        if isinstance(value, float) and math.isinf(value):
            return "inf"
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return terminal.count(value)
        return str(value)

    table = [[header(c) for c in columns]] + [[cell(c, row[c]) for c in columns] for row in rows]
    widths = [max(len(line[i]) for line in table) for i in range(len(columns))]
    return "\n".join("  ".join(v.ljust(w) if isinstance(rows[0][c], str) else v.rjust(w)
                               for v, w, c in zip(line, widths, columns)) for line in table)


def bench_sensing(scenes=None, scans: int = 50, seed: int = 0, progress=None) -> list[dict]:
    """One row per (scene, sensor model): median milliseconds of one scan at random free
    configurations: the measurement (ray casting), the fusion into the map, and handing the
    new states to the four collision checkers of the planning worlds."""
    report = progress or _no_progress
    scenes = list(scenes or EXPLORE_SCENES[:1])
    rows = []
    for name in scenes:
        for model in ("point", "ray", "bundle"):
            report(len(rows), 3 * len(scenes), f"{name} {model}")
            options = ExploreOptions(sensor=Sensor(model))
            mapped = prepare(build_world(load_scene(name)), options)
            candidates = generate_candidates(mapped, "M0", scans, mapped.start, np.random.default_rng(seed))
            timings = []
            for candidate in candidates.candidates:
                pose = sensor_pose(mapped.world.robot, mapped.world.base_pose, candidate.configuration, options.sensor.link)
                began = time.perf_counter()
                observed = mapped.sensor.observe(pose, mapped.truth, mapped.grid)
                sensed = time.perf_counter()
                changed = mapped.grid.integrate(observed)
                fused = time.perf_counter()
                mapped.refresh()
                done = time.perf_counter()
                timings.append((sensed - began, fused - sensed, done - fused, done - began, len(changed)))
            timings = np.array(timings)
            rows.append({"scene": name, "sensor": model, "scans": len(timings),
                         "sense_ms": 1000 * float(np.median(timings[:, 0])),
                         "fuse_ms": 1000 * float(np.median(timings[:, 1])),
                         "checkers_ms": 1000 * float(np.median(timings[:, 2])),
                         "total_ms": 1000 * float(np.median(timings[:, 3])),
                         "total_max_ms": 1000 * float(timings[:, 3].max()),
                         "changed_voxels_median": float(np.median(timings[:, 4]))})
    return rows
