"""Trajectories of plan jobs, as plain functions the server calls: the check at submission,
the trajectory a worker makes after the plan, and the stored trajectory in an export format.

A plan job with ``params.trajectory`` times its path in the worker (the planner's world, so the
blends are checked by the planner's checker) and stores the samples as the artefact
:data:`TRAJECTORY_FILE`; its result's ``trajectory`` holds the summary, or the ``error`` that
prevented it. ``GET /api/jobs/{id}/trajectory?format=...`` converts the stored samples.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from workbench.trajectory.formats import MEDIA_TYPES, render
from workbench.trajectory.samples import SampledTrajectory
from workbench.trajectory.settings import TrajectorySettings

TRAJECTORY_FILE = "trajectory.json"


class NoTrajectory(LookupError):
    """A job that has no trajectory to give; the message says why."""


def check_trajectory_request(settings: TrajectorySettings, robot, active: np.ndarray) -> None:
    """At submission: every joint named exists, and every ``active`` joint (indices: those the
    plan may move) has the limits the settings need. Raises
    :class:`~workbench.trajectory.limits.TrajectoryError` starting with the field."""
    from workbench.trajectory.limits import resolve_limits

    mask = np.zeros(robot.dof, dtype=bool)
    mask[active] = True
    resolve_limits(robot, settings).require(mask)


def make_trajectory(result, world, settings: TrajectorySettings, write_artefact) -> dict:
    """After a plan: the trajectory's summary, its samples written with
    ``write_artefact(name, text, media_type)``; a plan without a path, or limits that cannot be
    met, give ``{"error": ...}`` (naming the field), and the plan's own result stands."""
    from workbench.trajectory.limits import TrajectoryError
    from workbench.trajectory.parameterize import parameterize_plan

    try:
        samples = parameterize_plan(result, world, settings).sample()
    except TrajectoryError as error:
        return {"error": f"params.trajectory.{error}" if not str(error).startswith("path:") else str(error)}
    write_artefact(TRAJECTORY_FILE, render(samples, "json"), "application/json")
    return {**samples.info, "samples": len(samples), "file": TRAJECTORY_FILE}


def stored_trajectory(job: dict, result: dict, artefact: Path | None, format_name: str) -> tuple[str, str]:
    """A finished plan job's trajectory as (text, media type) in ``format_name``; raises
    :class:`NoTrajectory` saying why a job has none."""
    name = job["id"]
    if job["kind"] != "plan":
        raise NoTrajectory(f"job {name} is a {job['kind']} job; trajectories belong to plan jobs")
    summary = result.get("trajectory")
    if summary is None:
        raise NoTrajectory(f"job {name} was planned without params.trajectory; submit the plan with "
                           '"trajectory": {} (or settings, see GET /api/jobs/kinds) to get one')
    if result.get("status") != "success":
        raise NoTrajectory(f"job {name} found no path (status {result.get('status')}): there is nothing to time")
    if "error" in summary:
        raise NoTrajectory(f"job {name} has no trajectory: {summary['error']}")
    if artefact is None:
        raise NoTrajectory(f"job {name}: the trajectory's file is missing from the server's store")
    samples = SampledTrajectory.from_dict(json.loads(artefact.read_text()))
    return render(samples, format_name), MEDIA_TYPES[format_name]
