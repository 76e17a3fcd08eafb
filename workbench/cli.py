"""The ``workbench`` command: headless access to the engine."""

from __future__ import annotations

import argparse
import json
import sys

from workbench import flags, terminal

EXIT_OK, EXIT_ERROR, EXIT_NO_PATH, EXIT_INVALID_PROBLEM = 0, 1, 2, 3


PLANNING_STEPS = ("kinematics", "allowed collisions", "batch checks", "line checks", "shortcut")
"""The compiled kernels planning needs (:mod:`workbench.compiled`); exploration and the
benchmarks prepare them all."""


def _print_json(data) -> None:
    json.dump(data, sys.stdout, indent=2)
    sys.stdout.write("\n")


def prepare_with_progress(steps: tuple[str, ...] | None = None) -> list:
    """:func:`workbench.prepare` with a progress bar on stderr once a step had to compile (a
    first run compiles for about half a minute; later runs load in well under a second and
    show nothing), and one line saying what happened when it compiled."""
    import time

    from tqdm import tqdm

    import workbench

    bar = None
    started = time.perf_counter()

    def progress(done: int, total: int, step, report) -> None:
        nonlocal bar
        if bar is None and report is not None and report.compiled:
            bar = tqdm(total=total, initial=done, unit="step", file=sys.stderr, leave=False,
                       bar_format="{desc} {n_fmt}/{total_fmt} [{elapsed}]")
        elif bar is not None:
            if report is None:
                bar.set_description_str(f"preparing the planner (first run only): {step.serves}")
            else:
                bar.update(1)

    reports = workbench.prepare(steps, progress)
    if bar is not None:
        bar.close()
    compiled = [r for r in reports if r.compiled]
    if compiled:
        print(f"prepared the planner in {time.perf_counter() - started:.0f} s ({len(compiled)} of {len(reports)} "
              "steps compiled, cached for every later run)", file=sys.stderr)
    return reports


def cmd_prepare(args) -> int:
    reports = prepare_with_progress()
    from workbench import compiled

    rows = [r.to_dict() for r in compiled.prepared_reports()]
    if args.json:
        _print_json({"steps": rows})
        return EXIT_OK
    print(f"{'step':<20} {'':<9} {'CPU s':>7} {'wall s':>7} {'peak RSS':>9}  serves")
    for r in rows:
        print(f"{r['name']:<20} {'compiled' if r['compiled'] else 'loaded':<9} {r['cpu_s']:>7.2f} {r['wall_s']:>7.2f} "
              f"{r['peak_rss_mb']:>6.0f} MB  {r['serves']}")
    if not reports:
        print("(already prepared)")
    return EXIT_OK


def cmd_info(args) -> int:
    from workbench.model.robot import Robot
    from workbench.planning.space import ConfigurationSpace

    robot = Robot.load(args.robot)
    space = ConfigurationSpace(robot)
    info = {
        "name": robot.name,
        "urdf": str(robot.urdf_path),
        "dof": robot.dof,
        "joints": [
            {"name": n, "lower": float(lo), "upper": float(hi), "weight_m": float(w)}
            for n, lo, hi, w in zip(robot.joint_names, robot.lower, robot.upper, space.weights)
        ],
        "groups": robot.groups,
        "presets": robot.presets,
        "named_configurations": sorted(robot.named_configurations),
        "metric_unit_m": robot.metric_unit,
        "resolution": space.resolution,
        "diagonal": space.diagonal(),
        "checks_to_cross_diagonal": space.checks_to_cross_diagonal(),
    }
    if args.json:
        _print_json(info)
        return EXIT_OK
    print(f"{info['name']}: {info['dof']} planned joints, diagonal {info['diagonal']:.1f} units "
          f"({info['checks_to_cross_diagonal']} checks at resolution {info['resolution']:g})")
    for joint in info["joints"]:
        print(f"  {joint['name']:<22} [{joint['lower']:+8.3f}, {joint['upper']:+8.3f}]  "
              f"weight {joint['weight_m']:.3f} m")
    for name, joints in info["groups"].items():
        print(f"  group {name}: {len(joints)} joints")
    return EXIT_OK


def _option_values(pairs: list[str] | None, flag: str = "--option") -> dict | None:
    """``KEY=VALUE`` pairs; values are read as JSON scalars (``true``/``false``, finite numbers,
    ``null``), anything else as a string: ``yes`` stays the string "yes", which a boolean
    option refuses, and ``nan`` a string, which a number option refuses."""
    if not pairs:
        return None

    def constant(name: str):
        raise ValueError(name)

    values = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ValueError(f"{flag} {pair!r}: write KEY=VALUE")
        try:
            parsed = json.loads(value, parse_constant=constant)
        except ValueError:
            parsed = value
        values[key.strip()] = parsed if isinstance(parsed, (bool, int, float, str, type(None))) else value
    return values


PLAN_FLAGS = {"planner": "--planner", "bidirectional": "--bidirectional/--unidirectional", "seed": "--seed",
              "time_limit": "--time-limit", "task": "--task", "sampler": "--sampler",
              "sampler_options": "--sampler-option", "options": "--option", "resolution": "--resolution",
              "use_via": "--no-via"}
"""Each plan setting's flag: an error names the flag."""


def plan_settings(args):
    """The plan settings of ``workbench plan``'s flags, validated once here (an error names the flag)."""
    from pydantic import ValidationError

    from workbench.scenes.settings import PlanSettings

    values = {"planner": args.planner, "bidirectional": args.bidirectional, "seed": args.seed,
              "time_limit": args.time_limit, "task": args.task, "sampler": args.sampler,
              "sampler_options": _option_values(args.sampler_option, "--sampler-option"),
              "options": _option_values(args.option), "resolution": args.resolution, "use_via": not args.no_via}
    try:
        return PlanSettings.model_validate({key: value for key, value in values.items() if value is not None})
    except ValidationError as error:
        parts = []
        for item in error.errors():
            field = str(item["loc"][0]) if item["loc"] else ""
            message, flag = item["msg"].removeprefix("Value error, "), PLAN_FLAGS.get(field, field)
            if message.startswith(f"{field}."):      # a parameter inside it: sampler_options.per_axis: ...
                parts.append(f"{flag} {message[len(field) + 1:]}")
            else:
                parts.append(f"{flag}: {message}")
        raise ValueError("; ".join(parts)) from None


def cmd_plan(args) -> int:
    import workbench
    from workbench.planning.problem import Status
    from workbench.trajectory import commands as trajectory

    plan = plan_settings(args)
    settings = trajectory.settings_from_flags(args)        # bad trajectory flags are named before planning
    world = trajectory.world_for(args) if settings else None
    result = workbench.plan(args.scene, settings=plan, world=world)
    data = result.to_dict(include_graph=args.graph)
    if settings and result.solved:
        data["trajectory"] = trajectory.write_trajectory(args, settings, result, world)
    if args.json:
        _print_json(data)
    else:
        print(f"{data['planner']}: {data['status']} in {1000 * data['planning_time_s']:.1f} ms, "
              f"path length {data['path_length']:.1f} units over {len(data['path'])} waypoints, "
              f"{data['collision_checks']} collision checks, {data['samples']} samples, "
              f"{data['graph_vertices']} graph vertices")
        if result.message:
            print(f"  {result.message}")
        for segment in result.details.get("segments", []):
            print(f"  {segment['name']:<16} {segment['planner']:<15} {segment['dof']:>2} joints  "
                  f"{segment['status']:<10} {1000 * segment['planning_time_s']:8.1f} ms "
                  f"{segment['collision_checks']:>8} checks")
        for goal in result.details.get("goals", []):
            length = "" if goal["path_length"] is None else f", path {goal['path_length']:.1f}"
            reason = f" ({goal['reason']})" if goal["reason"] else ""
            print(f"  goal {goal['index']:>2}: {goal['fate']}{reason}{length}")
        if "trajectory" in data:
            print(f"  {trajectory.describe(data['trajectory'])}")
    if settings and not result.solved:
        raise ValueError(f"--trajectory: nothing written, the plan ended {result.status.value} without a path to time")
    if result.status is Status.SUCCESS:
        return EXIT_OK
    if result.status in (Status.INVALID_START, Status.INVALID_GOAL):
        return EXIT_INVALID_PROBLEM
    if result.status is Status.INVALID_PATH:
        return EXIT_ERROR
    return EXIT_NO_PATH


def cmd_analyse(args) -> int:
    from workbench.analysis.cspace import connectivity_report, diagonal_report, free_ratio
    from workbench.scenes.files import load_scene
    from workbench.scenes.world import build_world

    world = build_world(load_scene(args.scene))
    active = args.group
    if active and "," in active:
        active = [name.strip() for name in active.split(",")]

    def done(report) -> None:          # each part as soon as it is ready
        if not args.json:
            print(("\n" if reports else "") + report.format_table(), flush=True)
        reports.append(report)

    reports: list = []
    done(diagonal_report(world, active))
    with terminal.progress_bar(args.samples, "free ratio", "sample", args.json) as report:
        done(free_ratio(world, active, samples=args.samples, seed=args.seed, progress=report))
    if args.roadmap_samples > 0:
        with terminal.progress_bar(args.roadmap_samples, "connectivity roadmap", "sample", args.json) as report:
            done(connectivity_report(world, active, samples=args.roadmap_samples, seed=args.seed,
                                     time_limit=args.time_limit, progress=report))
    if args.json:
        _print_json({"scene": world.scene.name, "reports": [r.to_dict() for r in reports]})
    return EXIT_OK


def cmd_roadmap(args) -> int:
    from workbench.scenes.files import load_scene
    from workbench.scenes.world import build_world
    from workbench.tasks import roadmaps

    if args.action == "info":
        info = roadmaps.read_roadmap(args.target).info()
        warning = roadmaps.connectivity_note(info)
        if args.json:
            _print_json({**info, "warning": warning})
        else:
            print(f"{args.target}: {info['planner']} roadmap, {terminal.count(info['vertices'])} vertices, "
                  f"{terminal.count(info['edges'])} edges, {terminal.count(info['components'])} components, "
                  f"{terminal.count(info['samples'])} samples, {len(info['active_joints'])} active joints, built in "
                  f"{terminal.duration(info['build_time_s'])}; keep-out {info['keep_out']}")
            for note in info["notes"]:
                print(f"  {note}")
            if warning:
                print(warning, file=sys.stderr)
        return EXIT_OK
    world = build_world(load_scene(args.target))
    seed = 0 if args.seed is None else args.seed
    if args.action == "build":
        samples = args.samples or 2000
        with terminal.progress_bar(samples, "building the roadmap", "sample", args.json) as report:
            stored = roadmaps.build_scene_roadmap(
                world, args.planner or "prm-visibility", samples, seed, args.time_limit or 600.0,
                _joint_list(args.group) if args.group else None, args.sampler,
                _option_values(args.sampler_option, "--sampler-option"), report)
        path = roadmaps.save_roadmap(stored, args.output or f"{world.scene.name}.roadmap.npz")
        info = stored.info()
        warning = roadmaps.connectivity_note(info)
        if args.json:
            _print_json({**info, "path": str(path), "warning": warning})
        else:
            print(f"wrote {path}: {terminal.count(info['vertices'])} vertices, {terminal.count(info['edges'])} edges, "
                  f"{terminal.count(info['components'])} {'component' if info['components'] == 1 else 'components'}, "
                  f"{terminal.count(info['samples'])} samples drawn in {terminal.duration(info['build_time_s'])}")
            for note in info["notes"]:
                print(f"  {note}")
            if warning:
                print(warning, file=sys.stderr)
        return EXIT_OK
    import workbench
    from workbench.planning.problem import Status

    if args.roadmap is None:
        raise ValueError("roadmap query needs a roadmap file: workbench roadmap query SCENE ROADMAP")
    stored = roadmaps.load_roadmap(args.roadmap, world, revalidate=args.revalidate)
    problem = workbench.problem_from_scene(world, args.task, seed)
    result = stored.query(world, problem.start, problem.goal if problem.goal is not None else problem.goals[0],
                          time_limit=args.time_limit or 5.0, seed=seed)
    data = result.to_dict()
    if args.json:
        _print_json({**data, "notes": stored.notes})
    else:
        print(f"{data['planner']} (stored roadmap): {data['status']} in {terminal.duration(data['planning_time_s'])}, "
              f"path length {data['path_length']:.1f} units, {terminal.count(data['collision_checks'])} collision checks")
        if result.message:
            print(f"  {result.message}")
        for note in stored.notes:
            print(f"  {note}")
    return EXIT_OK if result.status is Status.SUCCESS else EXIT_NO_PATH


# ---------------------------------------------------------------------- flags a command does not use
_NOT_GIVEN = object()


def given_flags(argv: list[str]) -> dict[str, str]:
    """The options given on the command line, ``dest`` -> flag (``time_limit`` ->
    ``--time-limit``), told apart from defaults by parsing again with every default replaced
    by a marker (so ``--seed 0`` counts as given, and abbreviations resolve as argparse
    resolves them)."""
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for sub in commands.choices.values():
        # a repeatable flag appends to its default, which stays None: a list means given
        sub.set_defaults(**{a.dest: _NOT_GIVEN for a in sub._actions if a.option_strings and a.dest != "help"
                            and not isinstance(a, argparse._AppendAction)})
    parsed = vars(parser.parse_args(argv))
    flag_of = {a.dest: max(a.option_strings, key=len) for a in commands.choices[parsed["command"]]._actions
               if a.option_strings and a.dest != "help"}
    return {dest: flag_of[dest] for dest, value in parsed.items()
            if dest in flag_of and value is not _NOT_GIVEN and value is not None}


BENCH_SCENE_FLAGS = ("planner", "runs", "time_limit", "workers", "backend", "address", "compare_ompl",
                     "ompl_plain_fcl", "output", "seed")
STUDY_FLAGS = ("runs", "time_limit", "seed", "output", "planner")   # an experiment refuses a planner it cannot take
EXPLORATION_FLAGS = ("runs", "seed", "output")
ACTION_FLAGS: dict[str, dict[str, tuple[str, ...]]] = {
    "roadmap": {"build": ("output", "planner", "samples", "group", "sampler", "sampler_option", "time_limit", "seed"),
                "query": ("task", "revalidate", "time_limit", "seed"),
                "info": ()},
    "bench": {"scenes": BENCH_SCENE_FLAGS, "panda": BENCH_SCENE_FLAGS,
              "checker": ("configurations", "repeats", "seed"), "world": ("configurations", "seed"),
              "load": ("runs", "time_limit", "seed", "workers", "users", "backend"),
              "startup": ("runs", "output"), "gui-proxy": ("runs",), "trajectory": ("runs", "seed"),
              "presets": STUDY_FLAGS, "subdivided": STUDY_FLAGS, "grasp": STUDY_FLAGS, "roadmap": STUDY_FLAGS,
              "mbm": ("problems", "time_limit", "seed", "output", "no_ompl"),
              "scan": (*EXPLORATION_FLAGS, "planner", "time_limit"),
              "scan:plan-all": (*EXPLORATION_FLAGS, "planner", "time_limit"),
              "viewpoints": (*EXPLORATION_FLAGS, "time_limit"), "explore": EXPLORATION_FLAGS,
              "sensing": EXPLORATION_FLAGS},
}
"""The flags each action (``roadmap``) or target (``bench``) uses besides ``--json``; any other
given flag is refused by name."""

FLAG_RULES = {  # command -> (flag, unused when, why)
    "plan": [("graph", lambda a: not a.json, "only with --json (the graph is part of the JSON)"),
             ("no_via", lambda a: a.task is None, "only with --task (a scene's own problem has no via configurations)")],
    "analyse": [("time_limit", lambda a: a.roadmap_samples == 0,
                 "only with --roadmap-samples above 0 (it bounds the connectivity roadmap)")],
    "explore": [("limit", lambda a: a.method == "M0", "only with --method M1, M2 or M3 (M0 has no distance limit)"),
                ("density", lambda a: a.score == "mpv", "only with --score mer (MPV uses no density)")],
    "users": [("role", lambda a: a.action not in ("add", "role"), "only with users add and users role")],
    "serve": [("ray_address", lambda a: a.backend != "ray", "only with --backend ray")],
}
"""Flags that one value of another flag makes meaningless."""


def bench_target(targets: list[str]) -> str:
    """What ``workbench bench`` measures: a named benchmark, or ``scenes`` (scene names or files)."""
    return targets[0] if targets[0] in ACTION_FLAGS["bench"] and targets[0] != "scenes" else "scenes"


def refuse_unused_flags(args, given: dict[str, str]) -> None:
    """Refuse, by name, every given flag the command, action or target does not use: no
    option is silently ignored."""
    refused = []
    if args.command in ACTION_FLAGS:
        action = bench_target(args.targets) if args.command == "bench" else args.action
        used = {*ACTION_FLAGS[args.command][action], "json"}
        unused = [flag for dest, flag in given.items() if dest not in used]
        if args.command == "roadmap" and args.action != "query" and args.roadmap is not None:
            unused.insert(0, f"a second file ({args.roadmap})")
        if unused:
            uses = ", ".join(flag_names(args.command, used - {"json"})) or "no flags"
            name = f"{args.command} {'SCENE...' if action == 'scenes' else action}"
            refused.append(f"{name} does not use {', '.join(unused)} (it uses {uses})")
    for dest, unused_when, why in FLAG_RULES.get(args.command, ()):
        if dest in given and unused_when(args):
            refused.append(f"{given[dest]}: {why}")
    if refused:
        raise ValueError("; ".join(refused))


def flag_names(command: str, dests) -> list[str]:
    """The flags of ``command`` for ``dests``, in the order of its help."""
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return [max(a.option_strings, key=len) for a in commands.choices[command]._actions
            if a.option_strings and a.dest in dests]


def _joint_list(text: str):
    return [name.strip() for name in text.split(",")] if "," in text else text


def cmd_schema(args) -> int:
    from workbench.scenes.schema import scene_json_schema

    _print_json(scene_json_schema())
    return EXIT_OK


def cmd_import(args) -> int:
    from pathlib import Path

    from workbench.scenes.moveit import import_moveit

    imported = import_moveit(args.scene, args.request, robot=args.robot, root_link=args.root_link,
                             mesh_prefix=Path(args.output).stem)
    for warning in imported.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    scene = imported.save(args.output)
    print(f"{args.output}: {len(scene.obstacles)} obstacles, robot {scene.robot.urdf}, "
          f"{len(imported.meshes)} mesh files, {len(imported.warnings)} warnings")
    return EXIT_OK


STUDY_TARGETS = ("presets", "subdivided", "grasp", "roadmap")
"""The ``bench`` targets that run a study experiment (``workbench study NAME``)."""


def cmd_bench(args) -> int:
    from workbench.exploration.commands import BENCH_TARGETS, bench_command

    if args.targets == ["startup"]:
        return _bench_startup(args)
    if args.targets == ["gui-proxy"]:
        from workbench.bench.gui_proxy import format_report, run_gui_proxy_benchmark

        with terminal.progress_bar(None, "bench gui-proxy", "update", args.json, every=True) as progress:
            report = run_gui_proxy_benchmark(updates=args.runs or 200, progress=progress)
        if args.json:
            _print_json(report)
        else:
            print(format_report(report))
        return EXIT_OK
    if args.targets == ["mbm"]:
        return _bench_mbm(args)
    if args.targets[0] == "trajectory":
        from workbench.bench.trajectory import format_report, run_trajectory_benchmark

        with terminal.progress_bar(None, "bench trajectory", "step", args.json, every=True) as progress:
            report = run_trajectory_benchmark(runs=args.runs or 20, seed=args.seed, scenes=args.targets[1:] or None,
                                              progress=progress)
        if args.json:
            _print_json(report)
        else:
            print(format_report(report))
        return EXIT_OK
    single_process = (*BENCH_TARGETS, *STUDY_TARGETS, "checker", "world")
    if args.targets[0] in single_process and (args.backend != "pool" or args.address):
        raise ValueError(f"--backend ray and --address apply to benchmarks of scenes and planners (and 'panda'), "
                         f"not to 'bench {args.targets[0]}'")
    if args.targets[0] in STUDY_TARGETS:
        from workbench.studies.commands import bench_study

        return bench_study(args)
    if args.targets == ["load"]:
        from workbench.bench.load import format_load_report, run_load_test

        with terminal.progress_bar(None, "bench load", "stage", args.json, every=True) as progress:
            report = run_load_test(jobs=args.runs or 200, time_limit=args.time_limit or 0.5, seed=args.seed,
                                   workers=args.workers, users=args.users,
                                   backend="ray" if args.backend == "ray" else "processes", progress=progress)
        if args.json:
            _print_json(report)
        else:
            print(format_load_report(report))
        return EXIT_OK if report["ok"] else EXIT_ERROR
    if args.targets[0] in BENCH_TARGETS:
        return bench_command(args)
    args.runs = args.runs or 20
    if args.targets in (["checker"], ["world"]):
        if args.targets == ["checker"]:
            from workbench.bench.checker import format_report, run_checker_benchmark

            with terminal.progress_bar(None, "bench checker", "scene", args.json, every=True) as progress:
                report = run_checker_benchmark(configurations=args.configurations, repeats=args.repeats,
                                               seed=args.seed, progress=progress)
        else:
            from workbench.bench.world import format_report, run_world_benchmark

            with terminal.progress_bar(None, "bench world", "part", args.json, every=True) as progress:
                report = run_world_benchmark(configurations=args.configurations, seed=args.seed, progress=progress)
        if args.json:
            _print_json(report)
        else:
            print(format_report(report))
        return EXIT_OK
    from workbench.bench.runs import run_benchmark

    planners = args.planner or ["rdt-connect"]
    targets = args.targets
    if targets == ["panda"]:   # the mesh-robot benchmark: generated MoveIt-style Panda scenes
        from workbench.bench.panda import panda_scenes

        targets = panda_scenes(per_kind=5, seed=args.seed, time_limit=args.time_limit or 1.0)
    from workbench.bench.ompl import OmplMissingError
    from workbench.bench.ray_backend import RayMissingError

    try:
        report = run_benchmark(targets, planners, runs=args.runs, seed=args.seed, time_limit=args.time_limit,
                               workers=args.workers, progress=not args.json, compare_ompl=args.compare_ompl,
                               backend=args.backend, address=args.address, ompl_plain_fcl=args.ompl_plain_fcl)
    except (OmplMissingError, RayMissingError) as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_ERROR
    if args.json:
        _print_json(report.to_dict())
    else:
        print(report.format_table())
    written = []
    if args.output:
        stem = args.output
        report.write_json(f"{stem}.json")
        report.write_csv(f"{stem}.csv")
        report.write_csv(f"{stem}.summary.csv", summary=True)
        written += [f"{stem}.json", f"{stem}.csv", f"{stem}.summary.csv"]
        written += [str(p) for p in report.write_ompl_log(f"{stem}.log")]
    if written and not args.json:
        print("wrote " + ", ".join(written))
    return EXIT_OK


def _bench_mbm(args) -> int:
    from workbench.bench.mbm import format_report, run_mbm_benchmark
    from workbench.bench.ompl import OmplMissingError

    if args.backend != "pool" or args.address:
        raise ValueError("--backend ray and --address do not apply to 'bench mbm' (one process, one core)")
    try:
        report = run_mbm_benchmark(problems=args.problems, time_limit=args.time_limit or 1.0, seed=args.seed,
                                   output=args.output, ompl=not args.no_ompl, progress=not args.json)
    except OmplMissingError as error:
        print(f"error: {error} (or leave OMPL out: --no-ompl)", file=sys.stderr)
        return EXIT_ERROR
    if args.json:
        _print_json(report)
    else:
        print(format_report(report))
    return EXIT_OK


def _bench_startup(args) -> int:
    from workbench.bench.startup import format_report, run_startup_benchmark

    report = run_startup_benchmark(runs=args.runs or 3,
                                   progress=None if args.json else lambda text: print(text, file=sys.stderr))
    if args.json:
        _print_json(report)
    else:
        print(format_report(report))
    if args.output:
        from workbench.paths import atomic_write

        atomic_write(f"{args.output}.json", json.dumps(report, indent=2))
    return EXIT_OK


def _positive(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive whole number")
    return int(text)


def _port(text: str) -> int:
    if not text.isdigit() or not 1 <= int(text) <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not a port number (1-65535)")
    return int(text)


def cmd_users(args) -> int:
    from workbench.server.store import Store
    from workbench.server.users import Users

    names = args.name or []
    if args.action != "list" and not names:
        raise ValueError(f"users {args.action} needs a user name: workbench users {args.action} NAME")
    if args.action not in ("list", "add") and len(names) > 1:
        raise ValueError(f"users {args.action} takes one user name, not {len(names)}")
    if args.action == "role" and not args.role:
        raise ValueError("users role needs --role viewer|planner|admin")
    store = Store(args.data_dir, mark_interrupted=False)
    try:
        users = Users(store)
        if args.action == "list":
            listed = users.list()
            if args.json:
                _print_json(listed)
            else:
                for user in listed:
                    print(f"{user['name']:<24} {user['role']:<8} since {user['created_at']}")
                if not listed:
                    print("no users: the server is one person's (its --token, if any, grants everything)")
            return EXIT_OK
        tokens = {}
        if args.action == "add":
            tokens = {name: users.add(name, args.role or "planner") for name in names}
        elif args.action == "token":
            tokens = {names[0]: users.new_token(names[0])}
        elif args.action == "role":
            users.set_role(names[0], args.role)
        else:
            users.remove(names[0])
    finally:
        store.close()
    if args.json:
        _print_json([{"name": name, "token": token} for name, token in tokens.items()])
    for name, token in tokens.items() if not args.json else ():
        print(f"token of {name} (shown once; the server keeps only its hash): {token}")
        print(f"  it opens the workbench at http://HOST:PORT/gui/?token={token}")
    return EXIT_OK


def cmd_serve(args) -> int:
    import socket
    import sqlite3

    import uvicorn

    from workbench.scenes.files import load_scene
    from workbench.server.access import Access
    from workbench.server.api import Settings, create_app
    from workbench.server.store import Store

    if args.scene:
        load_scene(args.scene)  # a SceneError names the scene before anything starts
    overrides = {"data_dir": args.data_dir, "gui_port": args.gui_port, "default_scene": args.scene,
                 "max_concurrent_jobs": args.jobs, "host": args.host, "token": args.token,
                 "backend": args.backend, "ray_address": args.ray_address,
                 "allowed_hosts": args.allow_host}
    settings = Settings(**{key: value for key, value in overrides.items() if value is not None})
    Access.for_bind(settings.host, settings.token)  # ValueError: a non-loopback bind needs a token
    try:
        Store(settings.data_dir, mark_interrupted=False).close()
    except (OSError, sqlite3.Error) as error:
        print(f"error: cannot use the data directory {settings.data_dir}: {error}", file=sys.stderr)
        return EXIT_ERROR
    # IPPROTO_TCP explicitly: asyncio sets TCP_NODELAY only on sockets that say so, and without
    # it small responses wait ~40 ms for delayed ACKs
    listener = socket.socket(socket.AF_INET6 if ":" in args.host else socket.AF_INET, socket.SOCK_STREAM,
                             socket.IPPROTO_TCP)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        listener.bind((args.host, args.port))
    except OSError as error:
        listener.close()
        print(f"error: cannot listen on {args.host}:{args.port}: {error.strerror or error} "
              "(is another server running there? choose another --port)", file=sys.stderr)
        return EXIT_ERROR
    url = f"http://{args.host}:{args.port}"
    if not args.no_gui:
        from workbench.gui.app import port_taken_message

        taken = port_taken_message(settings.gui_host, settings.gui_port)
        if taken:
            listener.close()
            print(f"error: {taken}", file=sys.stderr)
            return EXIT_ERROR
    gui = "" if args.no_gui else f", 3D workbench on http://{settings.gui_host}:{settings.gui_port}/"
    print(f"Planning Workbench on {url}/ (API docs: /docs){gui}, data in {settings.data_dir}", flush=True)
    app = create_app(settings, gui_api_url=None if args.no_gui else url)
    server = uvicorn.Server(uvicorn.Config(app, log_level=args.log_level, timeout_graceful_shutdown=3))
    server.run(sockets=[listener])  # the socket bound above: no race for the port
    return EXIT_OK if server.started else EXIT_ERROR


class _Parser(argparse.ArgumentParser):
    """argparse with bad input exiting 1, as every other bad input does (2 means "no path" or
    "incomplete" for the commands that plan)."""

    def error(self, message: str):
        self.print_usage(sys.stderr)
        self.exit(EXIT_ERROR, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from workbench.planning import catalog
    from workbench.trajectory.commands import add_flags as add_trajectory_flags

    parser = _Parser(prog="workbench",
                                     description="Planning Workbench: sampling-based motion planning, headless.")
    commands = parser.add_subparsers(dest="command", required=True)

    info = commands.add_parser("info", help="joints, limits, metric weights and groups of a robot")
    info.add_argument("robot", help="built-in robot name (kr16, justin, lwr) or URDF path")
    info.add_argument("--json", action="store_true")
    info.set_defaults(run=cmd_info)

    plan = commands.add_parser(
        "plan", help="plan a scene's problem and print the result",
        description="Exit codes: 0 path found, 2 no path found (timeout, no path, cancelled), "
                    "3 invalid start or goal, 1 error (bad input; with --trajectory also a plan without a path).")
    plan.add_argument("scene", help="scene file or built-in scene name")
    plan.add_argument("--planner", help=f"one of {catalog.describe_planners()} (default: the scene's)")
    direction = plan.add_mutually_exclusive_group()
    direction.add_argument("--bidirectional", dest="bidirectional", action="store_true", default=None)
    direction.add_argument("--unidirectional", dest="bidirectional", action="store_false")
    plan.add_argument("--seed", type=int)
    plan.add_argument("--time-limit", type=float, help="seconds (default: the scene's)")
    plan.add_argument("--task", help="one of the scene's named tasks (planned through its via configurations)")
    plan.add_argument("--no-via", action="store_true", help="plan the task undivided, ignoring its via configurations")
    plan.add_argument("--sampler", help=f"one of {catalog.describe_samplers()} (default: the scene's)")
    plan.add_argument("--sampler-option", action="append", metavar="KEY=VALUE",
                      help="sampler parameter (repeatable), e.g. --sampler grid --sampler-option per_axis=3")
    plan.add_argument("--option", action="append", metavar="KEY=VALUE",
                      help="planner option over the scene's (repeatable), e.g. --option mode=connect-all")
    plan.add_argument("--resolution", type=float, help="metric units (default: the scene's, else the robot's)")
    plan.add_argument("--graph", action="store_true", help="include the planner's graph in the JSON")
    plan.add_argument("--json", action="store_true")
    add_trajectory_flags(plan)
    plan.set_defaults(run=cmd_plan, prepares=PLANNING_STEPS)

    analyse = commands.add_parser(
        "analyse", help="C-space analysis of a scene: diagonal, free ratio, connectivity")
    analyse.add_argument("scene")
    analyse.add_argument("--group", help="joint group, or comma-separated joint names (default: the scene's)")
    analyse.add_argument("--samples", type=flags.count(1, 10_000_000), default=100_000, help="uniform samples for the free ratio")
    analyse.add_argument("--roadmap-samples", type=flags.count(0, 10_000_000), default=1000,
                         help="PRM-visibility samples for the connectivity report (0: skip)")
    analyse.add_argument("--time-limit", type=flags.SECONDS, default=60.0, help="seconds for the roadmap")
    analyse.add_argument("--seed", type=flags.SEED, default=0)
    analyse.add_argument("--json", action="store_true")
    analyse.set_defaults(run=cmd_analyse, prepares=PLANNING_STEPS)

    roadmap = commands.add_parser(
        "roadmap", help="stored roadmaps of a scene's static obstacles: build, query, info",
        description="build SCENE: a roadmap over the static obstacles, clear of the keep-out volumes and with the "
                    "intermediate configurations of extensions.roadmap (and the tasks' via configurations), saved "
                    "with a fingerprint. query SCENE ROADMAP: plan the scene's problem (or --task) on it; a roadmap "
                    "whose fingerprint no longer matches is refused (--revalidate re-checks it against the changed "
                    "obstacles). info ROADMAP: what a file holds.")
    roadmap.add_argument("action", choices=["build", "query", "info"])
    roadmap.add_argument("target", help="scene (build, query) or roadmap file (info)")
    roadmap.add_argument("roadmap", nargs="?", help="roadmap file (query)")
    roadmap.add_argument("--output", help="roadmap file to write (build; default SCENE.roadmap.npz)")
    roadmap.add_argument("--planner", choices=catalog.planner_names("roadmap"),
                         help="build: a roadmap planner (default prm-visibility)")
    roadmap.add_argument("--sampler", choices=catalog.sampler_names(), help="build: default the scene's")
    roadmap.add_argument("--sampler-option", action="append", metavar="KEY=VALUE",
                         help="build: sampler parameter (repeatable)")
    roadmap.add_argument("--samples", type=flags.count(1, 10_000_000), help="build: samples drawn (default 2,000)")
    roadmap.add_argument("--group", help="joint group or comma-separated joints (default: the scene's)")
    roadmap.add_argument("--task", help="query: one of the scene's tasks")
    roadmap.add_argument("--revalidate", action="store_true", help="query: re-check a stale roadmap")
    roadmap.add_argument("--time-limit", type=flags.SECONDS, help="seconds (build: default 600; query: default 5)")
    roadmap.add_argument("--seed", type=flags.SEED, help="build, query (default 0)")
    roadmap.add_argument("--json", action="store_true")
    roadmap.set_defaults(run=cmd_roadmap, prepares=PLANNING_STEPS)

    prepare = commands.add_parser(
        "prepare", help="compile (first run: about half a minute) or load every compiled kernel, and say what it cost",
        description="Every other command prepares what it needs by itself; this does it all up front (a Docker "
                    "build, a new machine) and prints each step: compiled or loaded, CPU and wall seconds.")
    prepare.add_argument("--json", action="store_true")
    prepare.set_defaults(run=cmd_prepare)

    schema = commands.add_parser("schema", help="print a JSON Schema")
    schema.add_argument("what", choices=["scene"])
    schema.set_defaults(run=cmd_schema)

    importer = commands.add_parser(
        "import", help="import a scene from another tool: moveit (PlanningScene YAML/JSON or .scene text)",
        description="Unsupported parts (attached objects, octomaps, path constraints, unknown frames) are "
                    "named in warnings on stderr. Mesh parts are written as OBJ files next to the output.")
    importer.add_argument("format", choices=["moveit"])
    importer.add_argument("scene", help="moveit_msgs/PlanningScene as YAML or JSON, or a .scene file")
    importer.add_argument("--request", help="moveit_msgs/MotionPlanRequest (YAML/JSON): start state, joint goals")
    importer.add_argument("--robot", help="workbench robot (default: the scene's robot_model_name)")
    importer.add_argument("--root-link", help="a further name of the planning frame (besides world)")
    importer.add_argument("-o", "--output", required=True, help="scene file to write (.yaml or .json)")
    importer.set_defaults(run=cmd_import)

    bench = commands.add_parser(
        "bench", help="benchmarks: planners over scenes, or 'checker' for the collision checker",
        description="workbench bench SCENE... --planner A --planner B --runs 20 --seed 0 [--output STEM] "
                    "runs every (scene, planner) N times with seeds seed, seed+1, ... on all cores "
                    "(--backend ray: as Ray actors, same runs and seeds). "
                    "Planner names may end in :bi or :uni. 'workbench bench checker' measures the "
                    "collision checker against plain python-fcl.")
    bench.add_argument("targets", nargs="+",
                       help="scene names/files, 'checker', 'world' (editing the collision world, voxels), 'panda' "
                            "(mesh robot among generated MoveIt-style scenes), 'load' (the API load test), "
                            "'startup' (a first run's compile cost and start-up times, cold and warm), "
                            "'gui-proxy' (the 3D workbench through the API's /gui against its own port), "
                            "'trajectory [SCENE...]' (time parameterisation: time, optimality, limits at 1 kHz; "
                            "every scene, or those named), "
                            "'mbm' (MotionBenchMaker-style Panda problems, written and read in its file format, "
                            "ours against OMPL RRTConnect; --output DIR keeps the files and results.json), "
                            "an exploration benchmark ('scan' and 'scan:plan-all' [SCENE...]: the meander scans, "
                            "joins planned where the line is blocked or always; 'viewpoints', 'explore', 'sensing' "
                            "[SCENE...]: view-point candidates, the exploration loop, one map update per sensor), "
                            "or a task-planning experiment of the study: presets, subdivided, grasp, roadmap "
                            "(as workbench study NAME)")
    bench.add_argument("--planner", action="append", help="planner (repeatable), default rdt-connect")
    bench.add_argument("--runs", type=_positive, help="runs per scene and planner (default 20; 'startup': warm "
                                                       "repetitions, default 3; 'sensing': scans, default 50; "
                                                       "'load': plan jobs, default 200; "
                                                       "the study targets: see workbench study list)")
    bench.add_argument("--time-limit", type=flags.SECONDS, help="seconds per run (default: the scene's)")
    bench.add_argument("--workers", type=_positive,
                       help="processes, or Ray actors (default: all cores; on a Ray cluster, its CPUs)")
    bench.add_argument("--backend", choices=["pool", "ray"], default="pool",
                       help="where the runs go: local processes (pool) or Ray actors (ray; needs "
                            "pip install 'planning-workbench[ray]')")
    bench.add_argument("--address", help="with --backend ray: the cluster (auto, HOST:6379, ray://HOST:10001); "
                                         "default: a local Ray instance with --workers CPUs for the sweep")
    bench.add_argument("--users", type=flags.count(0, 1000), default=0,
                       help="load: a lab server with this many users (their jobs, tokens, the cross-user check)")
    bench.add_argument("--compare-ompl", action="store_true", help="also run OMPL's RRTConnect and PRM")
    bench.add_argument("--ompl-plain-fcl", action="store_true",
                       help="also run OMPL's RRTConnect behind plain python-fcl, no filters (implies --compare-ompl)")
    bench.add_argument("--output", help="write STEM.json, STEM.csv, STEM.summary.csv and OMPL's STEM.log")
    bench.add_argument("--configurations", type=flags.count(1, 1_000_000), default=1000, help="batch size (checker)")
    bench.add_argument("--repeats", type=flags.count(1, 1000), default=7, help="repeats (checker)")
    bench.add_argument("--seed", type=flags.SEED, default=0)
    bench.add_argument("--problems", type=flags.count(1, 10_000), default=10, help="problems per scenario (mbm)")
    bench.add_argument("--no-ompl", action="store_true", help="mbm: ours only (OMPL's bindings not needed)")
    bench.add_argument("--json", action="store_true")
    bench.set_defaults(run=cmd_bench, prepares="all")

    from workbench.exploration.commands import add_parsers as add_exploration_parsers
    from workbench.studies.commands import add_parsers as add_study_parsers

    add_exploration_parsers(commands)
    add_study_parsers(commands)

    serve = commands.add_parser("serve", help="the REST API and landing page (uvicorn)",
                                description="Refuses to start if the port is taken. Settings not given here "
                                            "come from WORKBENCH_* environment variables.")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=_port, default=8000)
    serve.add_argument("--token", help="access token (16+ characters; default $WORKBENCH_TOKEN); needed unless "
                       "--host is a loopback address")
    serve.add_argument("--allow-host", action="append", metavar="NAME",
                       help="a host name clients use to reach the server (Host header); repeatable; '*' for any")
    serve.add_argument("--gui-port", type=_port, help="port of the 3D workbench (default 8080)")
    serve.add_argument("--no-gui", action="store_true", help="the API only, without the 3D workbench")
    serve.add_argument("--data-dir", help="database and artefacts (default ~/.local/share/workbench)")
    serve.add_argument("--scene", help="the scene the 3D workbench opens; default scene of jobs that name none")
    serve.add_argument("--jobs", type=flags.count(1, 256), help="concurrent jobs (default: one per core)")
    serve.add_argument("--backend", choices=["processes", "ray"],
                       help="where jobs run: this machine's worker processes (default) or Ray actors "
                            "(pip install 'planning-workbench[ray]')")
    serve.add_argument("--address", dest="ray_address",
                       help="with --backend ray: the cluster (auto, HOST:6379, ray://HOST:10001); "
                            "default: a new local Ray instance with --jobs CPUs")
    serve.add_argument("--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"])
    serve.set_defaults(run=cmd_serve)

    users = commands.add_parser(
        "users", help="the users of a lab server: add (prints the token), token, role, remove, list",
        description="A server with users needs a user's token on every request (loopback too); roles: viewer "
                    "(reads and watches what is shared), planner (stores scenes, runs jobs, changes its own), "
                    "admin (everything). The server's --token acts as an admin. See docs/security.md.")
    users.add_argument("action", choices=["add", "token", "role", "remove", "list"])
    users.add_argument("name", nargs="*", help="the user (add: one or more; token, role, remove: one)")
    users.add_argument("--role", choices=["viewer", "planner", "admin"], help="add (default planner), role")
    users.add_argument("--data-dir", help="the server's data directory (default ~/.local/share/workbench)")
    users.add_argument("--json", action="store_true")
    users.set_defaults(run=cmd_users)
    return parser


def main(argv: list[str] | None = None) -> int:
    from workbench.model.robot import RobotModelError
    from workbench.scenes.schema import SceneError
    from workbench.server.store import StoreError

    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    try:
        refuse_unused_flags(args, given_flags(argv))
        prepares = getattr(args, "prepares", None)
        if getattr(args, "action", None) == "info" or getattr(args, "targets", None) in (["startup"], ["gui-proxy"]):
            prepares = None          # roadmap info reads a file; these benchmarks measure servers they start
        if prepares is not None:
            if isinstance(getattr(args, "scene", None), str):
                from workbench.scenes.files import load_scene

                load_scene(args.scene)      # a bad scene is named at once, not after preparing
            prepare_with_progress(None if prepares == "all" else prepares)
        return args.run(args)
    except (RobotModelError, SceneError, StoreError, ValueError, OSError) as error:  # OSError: an unwritable --output
        print(f"error: {_one_line(error)}", file=sys.stderr)
        return EXIT_ERROR


def _one_line(error: Exception) -> str:
    """A settings error (pydantic's, several lines) as one line naming each field."""
    from pydantic import ValidationError

    from workbench.scenes.schema import field_errors

    return field_errors(error, whole="settings") if isinstance(error, ValidationError) else str(error)


if __name__ == "__main__":
    sys.exit(main())
