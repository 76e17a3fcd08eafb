"""A sampled trajectory written as, and read back from, the formats a robot's software takes.

- ``json``: ``joint_names``, ``time_from_start`` (seconds), ``positions``, ``velocities``,
  ``accelerations`` (one list per sample) and ``info`` (what made it).
- ``csv``: a header ``time_from_start,position_<joint>...,velocity_<joint>...,acceleration_<joint>...``,
  then one row per sample.
- ``moveit``: ``moveit_msgs/RobotTrajectory`` as YAML (what MoveIt's ``move_group`` returns and
  ``ExecuteTrajectory`` takes): a ``joint_trajectory`` and an empty ``multi_dof_joint_trajectory``.
- ``ros2``: ``trajectory_msgs/JointTrajectory`` as YAML (what a ROS 2 ``joint_trajectory_controller``
  takes, e.g. ``ros2 topic pub /arm_controller/joint_trajectory trajectory_msgs/msg/JointTrajectory
  "$(cat out.yaml)"``).

Times in the ROS messages are ``builtin_interfaces/Duration`` (``sec``, ``nanosec``): read back,
they round to the nanosecond; numbers are written with Python's shortest exact representation.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import yaml

from workbench.trajectory.samples import SampledTrajectory

FORMATS = ("json", "csv", "moveit", "ros2")
MEDIA_TYPES = {"json": "application/json", "csv": "text/csv", "moveit": "application/yaml",
               "ros2": "application/yaml"}
SUFFIXES = {".json": "json", ".csv": "csv", ".yaml": "moveit", ".yml": "moveit"}
QUANTITIES = ("position", "velocity", "acceleration")
_Dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)      # libyaml: a 43-joint trajectory in well under a second
_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def check_format(name: str, field: str = "format") -> str:
    if name not in FORMATS:
        raise ValueError(f"{field}: unknown trajectory format {name!r}; formats: {list(FORMATS)}")
    return name


def format_of_file(path: str | Path, explicit: str | None = None, field: str = "--trajectory") -> str:
    """The format named, else the one of the file's suffix (``.yaml``: MoveIt's)."""
    if explicit is not None:
        return check_format(explicit, f"{field}-format")
    suffix = Path(path).suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"{field}: {str(path)!r} has no known suffix ({', '.join(SUFFIXES)}); name the format "
                         f"with {field}-format ({', '.join(FORMATS)})")
    return SUFFIXES[suffix]


def render(samples: SampledTrajectory, name: str, frame_id: str = "world") -> str:
    """The trajectory as text in format ``name`` (:data:`FORMATS`)."""
    check_format(name)
    if name == "json":
        return json.dumps(samples.to_dict())
    if name == "csv":
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(["time_from_start"] + [f"{quantity}_{joint}" for quantity in QUANTITIES
                                               for joint in samples.joint_names])
        table = np.column_stack([samples.time_from_start, samples.positions, samples.velocities,
                                 samples.accelerations])
        writer.writerows([repr(value) for value in row] for row in table.tolist())
        return buffer.getvalue()
    message = _joint_trajectory(samples, frame_id)
    if name == "moveit":
        message = {"joint_trajectory": message, "multi_dof_joint_trajectory": {
            "header": _header(frame_id), "joint_names": [], "points": []}}
    return yaml.dump(message, Dumper=_Dumper, default_flow_style=None, sort_keys=False, width=1 << 30)


def parse(text: str, name: str) -> SampledTrajectory:
    """A trajectory read from ``text`` in format ``name`` (what :func:`render` writes, and such
    messages written by others; ``info`` only from JSON)."""
    check_format(name)
    if name == "json":
        return SampledTrajectory.from_dict(json.loads(text))
    if name == "csv":
        rows = list(csv.reader(io.StringIO(text)))
        header, body = rows[0], np.array(rows[1:], dtype=float).reshape(len(rows) - 1, len(rows[0]))
        joints = [column.removeprefix("position_") for column in header if column.startswith("position_")]
        n = len(joints)
        if header != ["time_from_start"] + [f"{q}_{j}" for q in QUANTITIES for j in joints]:
            raise ValueError("csv: expected the columns time_from_start, position_<joint>..., velocity_<joint>..., "
                             "acceleration_<joint>...")
        return SampledTrajectory(joints, body[:, 0], body[:, 1:1 + n], body[:, 1 + n:1 + 2 * n], body[:, 1 + 2 * n:])
    message = yaml.load(text, Loader=_Loader)
    if name == "moveit":
        message = message["joint_trajectory"]
    points = message["points"]
    times = [point["time_from_start"]["sec"] + 1e-9 * point["time_from_start"]["nanosec"] for point in points]
    return SampledTrajectory(list(message["joint_names"]), times, [p["positions"] for p in points],
                             [p["velocities"] for p in points], [p["accelerations"] for p in points])


def _header(frame_id: str) -> dict:
    return {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id}


def _duration(seconds: float) -> dict:
    nanoseconds = round(seconds * 1e9)
    return {"sec": nanoseconds // 1_000_000_000, "nanosec": nanoseconds % 1_000_000_000}


def _joint_trajectory(samples: SampledTrajectory, frame_id: str) -> dict:
    """``trajectory_msgs/JointTrajectory``: one point per sample, no efforts."""
    points = [{"positions": q, "velocities": v, "accelerations": a, "effort": [], "time_from_start": _duration(t)}
              for t, q, v, a in zip(samples.time_from_start.tolist(), samples.positions.tolist(),
                                    samples.velocities.tolist(), samples.accelerations.tolist(), strict=True)]
    return {"header": _header(frame_id), "joint_names": list(samples.joint_names), "points": points}
