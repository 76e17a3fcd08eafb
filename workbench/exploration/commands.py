"""The ``workbench scan``, ``workbench explore`` and ``workbench bench scan|viewpoints|explore``
commands (registered by :mod:`workbench.cli`)."""

from __future__ import annotations

import json
import math
import sys

from workbench import flags
from workbench.exploration.budgets import MAX_DENSITY

EXIT_OK, EXIT_INCOMPLETE = 0, 2
BENCH_TARGETS = ("scan", "scan:plan-all", "viewpoints", "explore", "sensing")


def add_parsers(commands) -> None:
    scan = commands.add_parser(
        "scan", help="plan a scene's scan trajectory (IK per pose, planned joins) and sense along it",
        description="Exit codes: 0 every segment planned, 2 some segment could not be planned, 1 error.")
    scan.add_argument("scene")
    scan.add_argument("--planner", default="rdt-connect", help="planner for joins whose straight line is blocked")
    scan.add_argument("--seed", type=flags.SEED, default=0)
    scan.add_argument("--segment-time-limit", type=flags.SECONDS, default=2.0, help="seconds per join")
    scan.add_argument("--always-plan", action="store_true", help="plan every join, even when the line is free")
    scan.add_argument("--sensor", choices=["point", "ray", "bundle"], default="bundle")
    scan.add_argument("--map", help="write the sensed voxel map to this .npz file")
    scan.add_argument("--json", action="store_true")
    scan.set_defaults(run=scan_command, prepares="all")

    explore = commands.add_parser(
        "explore", help="exploration loop: view-point candidates, next-best-view, scans, known C per iteration")
    explore.add_argument("scene")
    explore.add_argument("--method", default="M0", choices=["M0", "M1", "M2", "M3"])
    explore.add_argument("--iterations", type=flags.count(0, 100), default=5)
    explore.add_argument("--seed", type=flags.SEED, default=0)
    explore.add_argument("--score", default="mer", choices=["mer", "mpv"])
    explore.add_argument("--candidates", type=flags.count(1, 10_000), default=200)
    explore.add_argument("--visits", type=flags.count(1, 1000), default=10)
    explore.add_argument("--limit", type=flags.number(0.0, 1e6, above=True), help="M1-M3: distance limit, metric units (default none)")
    explore.add_argument("--density", type=flags.number(0.0, MAX_DENSITY, above=True), default=10.0, help="MER's Poisson density per cubic metre")
    explore.add_argument("--sensor", choices=["point", "ray", "bundle"], default="bundle")
    explore.add_argument("--voxel-size", type=flags.number(0.01, 1.0), default=0.05, help="metres")
    explore.add_argument("--log-odds", action="store_true", help="probabilistic map update instead of the ideal one")
    explore.add_argument("--map", help="write the final voxel map to this .npz file")
    explore.add_argument("--json", action="store_true")
    explore.set_defaults(run=explore_command, prepares="all")


def _print_json(data) -> None:
    json.dump(data, sys.stdout, indent=2)
    sys.stdout.write("\n")


def _write_map(path: str | None, grid) -> None:
    if path:
        from workbench.paths import atomic_write

        atomic_write(path, grid.to_bytes())


def scan_command(args) -> int:
    from workbench import terminal
    from workbench.exploration.scan import run_scan, scan_poses
    from workbench.exploration.sensors import MapSensing, Sensor
    from workbench.scenes.files import load_scene
    from workbench.scenes.world import build_world

    world = build_world(load_scene(args.scene))
    scene = world.scene
    sense = MapSensing(world, Sensor(args.sensor))
    grid = sense.grid
    poses = len(scan_poses(scene.extensions["scan_trajectory"])) if "scan_trajectory" in scene.extensions else None
    with terminal.progress_bar(poses, f"scan of {scene.name}", "pose", args.json, every=True) as report:
        reached = 0

        def heard(event) -> None:
            nonlocal reached
            reached += event["reason"] == "reachable"
            report(event["index"] + 1, note=f"pose {event['index'] + 1}: {event['reason']}, {reached} reached")

        result = run_scan(world, planner=args.planner, seed=args.seed, segment_time_limit=args.segment_time_limit,
                          direct_first=not args.always_plan, sense=sense, observer=heard)
    result.map_summary = grid.summary()
    _write_map(args.map, grid)
    data = result.to_dict()
    complete = all(s.status == "success" for s in result.segments)
    if args.json:
        _print_json(data)
    else:
        planned = sum(s.method != "direct" for s in result.segments)
        print(f"{scene.name}: {data['reached']} of {data['poses']} poses reached, {len(data['skipped'])} skipped; "
              f"{len(result.segments)} joins ({planned} planned by {args.planner}, the rest straight lines) in "
              f"{terminal.duration(result.planning_time_s)}, path length {result.path_length:,.1f} units, "
              f"{terminal.count(result.collision_checks)} collision checks; IK {terminal.duration(result.ik_time_s)}, "
              f"sensing {terminal.duration(result.sensing_time_s)}")
        for pose in data["skipped"]:
            x, y, z = pose["position"]
            print(f"  skipped pose {pose['index']:3d} at ({x:.3f}, {y:.3f}, {z:.3f}): {pose['reason']}")
        failed = [s for s in result.segments if s.status != "success"]
        for segment in failed:
            print(f"  join {segment.source} -> {segment.target}: {segment.status}")
        counts = grid.counts()
        print(f"  map: {terminal.count(counts['free'])} free, {terminal.count(counts['occupied'])} occupied, "
              f"{terminal.count(counts['unknown'])} unknown voxels "
              f"of {grid.voxel_size:g} m")
    return EXIT_OK if complete else EXIT_INCOMPLETE


def explore_command(args) -> int:
    from workbench import terminal
    from workbench.exploration.loop import ExploreOptions, explore
    from workbench.exploration.sensors import Sensor
    from workbench.scenes.files import load_scene
    from workbench.scenes.world import build_world

    options = ExploreOptions(method=args.method, iterations=args.iterations, seed=args.seed, score=args.score,
                             candidates=args.candidates, visits=args.visits, density=args.density,
                             limit=math.inf if args.limit is None else args.limit, voxel_size=args.voxel_size,
                             log_odds=args.log_odds, sensor=Sensor(args.sensor))
    with terminal.progress_bar(args.iterations, f"exploring {args.scene}", "iteration", args.json,
                               every=True) as report:
        def heard(event) -> None:
            if event["type"] == "iteration":
                data = event["data"]
                report(data["iteration"], note=f"iteration {data['iteration']}: {100 * data['known_fraction']:.1f} % "
                                               "of C known")

        result = explore(build_world(load_scene(args.scene)), options, observer=heard)
    _write_map(args.map, result.mapped.grid)
    if args.json:
        _print_json(result.to_dict())
        return EXIT_OK
    print(f"{result.scene}: {args.method} with {args.score.upper()}, {args.iterations} iterations, seed {args.seed}, "
          f"{result.time_s:.1f} s")
    print("iteration  known C  known volume  occupied  candidates (samples)  visited  time")
    for r in result.iterations:
        print(f"{r.iteration:9d}  {100 * r.known_fraction:6.1f}%  {r.known_volume_m3:9.3f} m3  {r.occupied_voxels:8d}  "
              f"{r.candidates:10d} ({r.candidate_samples:7d})  {r.visited:7d}  {r.time_s:5.2f} s")
    return EXIT_OK


def bench_command(args) -> int:
    """``workbench bench scan|scan:plan-all|viewpoints|explore|sensing [SCENE...]``; a flag the
    target cannot use is refused by name."""
    from workbench import terminal
    from workbench.exploration.bench import bench_explore, bench_scan, bench_sensing, bench_viewpoints, format_rows
    from workbench.paths import write_rows

    target, scenes = args.targets[0], args.targets[1:] or None
    scan = target in ("scan", "scan:plan-all")
    refused = [flag for flag, given in (("--workers", args.workers is not None),
                                        ("--planner", args.planner and not scan),
                                        ("--time-limit", args.time_limit is not None
                                         and target in ("explore", "sensing")),
                                        ("--compare-ompl", args.compare_ompl), ("--ompl-plain-fcl", args.ompl_plain_fcl))
               if given]
    if refused:
        raise ValueError(f"bench {target} does not use {', '.join(refused)}")
    runs = args.runs or (50 if target == "sensing" else 20)      # sensing: --runs scans
    with terminal.progress_bar(None, f"bench {target}", "run", args.json, every=True) as report:
        if scan:
            rows = bench_scan(scenes, args.planner, runs=runs, direct_first=target == "scan", seed=args.seed,
                              segment_time_limit=args.time_limit or 2.0, progress=report)
        elif target == "sensing":
            rows = bench_sensing(scenes, scans=runs, seed=args.seed, progress=report)
        elif target == "viewpoints":
            rows = bench_viewpoints(scenes, runs=runs, seed=args.seed, time_limit=args.time_limit or 30.0,
                                    progress=report)
        else:
            rows = bench_explore(scenes, runs=runs, seed=args.seed, progress=report)
    written = write_rows(args.output, {"target": target, "seed": args.seed, "rows": rows}, rows) \
        if args.output else []
    if args.json:
        _print_json(rows)
    else:
        print(format_rows(rows))
        if written:
            print("wrote " + ", ".join(written))
    return EXIT_OK
