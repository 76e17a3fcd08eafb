"""``workbench plan ... --trajectory out.json``: the trajectory flags of the plan command, their
settings (checked before anything is planned), and the file (registered by :mod:`workbench.cli`)."""

from __future__ import annotations

import argparse

from workbench import flags
from workbench.model.joint_limits import MAX_LIMIT
from workbench.trajectory.formats import FORMATS, format_of_file
from workbench.trajectory.settings import MAX_SAMPLE_RATE_HZ, TrajectorySettings

FLAGS = {   # settings field -> the flag that sets it, so that an error names what the user typed
    "max_velocity_scaling_factor": "--max-velocity-scaling", "max_acceleration_scaling_factor": "--max-acceleration-scaling",
    "sample_rate": "--sample-rate", "max_deviation": "--max-deviation", "jerk_limited": "--jerk-limited",
    "velocity_limits": "--velocity-limit", "acceleration_limits": "--acceleration-limit", "jerk_limits": "--jerk-limit",
    "path": "--trajectory",
}


def joint_limit(text: str) -> tuple[str, float]:
    """``JOINT=VALUE`` with VALUE a finite number in (0, MAX_LIMIT]."""
    joint, sep, value = text.partition("=")
    if not sep or not joint.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: write JOINT=VALUE, e.g. A1=2.5")
    return joint.strip(), flags.number(0.0, MAX_LIMIT, above=True)(value)


def add_flags(plan: argparse.ArgumentParser) -> None:
    group = plan.add_argument_group("trajectory", "time-parameterise the found path (docs/trajectories.md)")
    group.add_argument("--trajectory", metavar="FILE", help="write the trajectory: .json, .csv, .yaml (MoveIt's "
                       "RobotTrajectory), or any name with --trajectory-format")
    group.add_argument("--trajectory-format", choices=FORMATS, help="json, csv, moveit (moveit_msgs/RobotTrajectory "
                       "YAML), ros2 (trajectory_msgs/JointTrajectory YAML); default: by the file's suffix")
    group.add_argument("--max-velocity-scaling", type=flags.number(0.0, 1.0, above=True),
                       help="in (0, 1]: share of the velocity limits (MoveIt's max_velocity_scaling_factor; default 1)")
    group.add_argument("--max-acceleration-scaling", type=flags.number(0.0, 1.0, above=True),
                       help="in (0, 1]: share of the acceleration limits (default 1)")
    group.add_argument("--sample-rate", type=flags.number(0.0, MAX_SAMPLE_RATE_HZ, above=True),
                       help="samples per second (default 100)")
    group.add_argument("--max-deviation", type=flags.number(0.0, 10.0),
                       help="metres a corner blend may pass from its corner (default 0.05; 0: stop at every waypoint)")
    group.add_argument("--jerk-limited", action="store_true", help="limit jerk too (Ruckig; stops at every waypoint)")
    for kind, unit in (("velocity", "rad/s"), ("acceleration", "rad/s²"), ("jerk", "rad/s³")):
        group.add_argument(f"--{kind}-limit", type=joint_limit, action="append", metavar="JOINT=VALUE",
                           help=f"a joint's {kind} limit ({unit}, m/... for prismatic joints) instead of the robot's; "
                                "repeatable")


def settings_from_flags(args) -> TrajectorySettings | None:
    """The settings of the trajectory flags (None without ``--trajectory``); a trajectory flag
    without ``--trajectory``, or a bad file name, is an error naming the flag."""
    given = {field: getattr(args, flag.removeprefix("--").replace("-", "_")) for field, flag in FLAGS.items()
             if field != "path"}
    given = {field: value for field, value in given.items() if value not in (None, False)}
    if args.trajectory is None:
        extra = [FLAGS[field] for field in given] + (["--trajectory-format"] if args.trajectory_format else [])
        if extra:
            raise ValueError(f"{', '.join(extra)}: only with --trajectory FILE")
        return None
    format_of_file(args.trajectory, args.trajectory_format)
    for field in ("velocity_limits", "acceleration_limits", "jerk_limits"):
        if field in given:
            given[field] = dict(given[field])
    return TrajectorySettings(**given)


def world_for(args):
    """The world the plan runs in (the trajectory's blends are checked in it too)."""
    from workbench.scenes.files import load_scene
    from workbench.scenes.world import build_world

    scene = load_scene(args.scene)
    if args.resolution is not None:
        scene = scene.model_copy(update={"planner": scene.planner.model_copy(update={"resolution": args.resolution})})
    return build_world(scene)


def write_trajectory(args, settings: TrajectorySettings, result, world) -> dict:
    """Time the plan's path, write the file, and return the trajectory's summary (with
    ``file``); an error names the flag it is about."""
    from workbench.paths import atomic_write
    from workbench.trajectory.formats import render
    from workbench.trajectory.limits import TrajectoryError
    from workbench.trajectory.parameterize import parameterize_plan

    try:
        samples = parameterize_plan(result, world, settings).sample()
    except TrajectoryError as error:
        field, _, rest = str(error).partition(": ")
        raise ValueError(f"{FLAGS.get(field, field)}: {rest}") from None
    name = format_of_file(args.trajectory, args.trajectory_format)
    atomic_write(args.trajectory, render(samples, name))
    return {**samples.info, "samples": len(samples), "file": args.trajectory, "format": name}


def describe(summary: dict) -> str:
    blends = f", {summary['blends']} blended corners" if "blends" in summary else ""
    return (f"trajectory: {summary['duration_s']:.3f} s ({summary['method']}{blends}, {summary['stops']} stops), "
            f"{summary['samples']} samples at {summary['sample_rate']:g} Hz -> {summary['file']} ({summary['format']})")
