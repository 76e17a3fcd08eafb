"""What the panels say about jobs and results, in plain words with units: one place, so every
tab says "timed out" the same way and no path length is shown without its unit."""

from __future__ import annotations

OUTCOMES = {
    "success": "found a path",
    "timeout": "timed out without a path",
    "cancelled": "cancelled",
    "iteration_limit": "stopped at its iteration limit without a path",
    "invalid_start": "cannot start: the start is not valid",
    "invalid_goal": "cannot start: the goal is not valid",
    "no_path": "found no path",
    "no_path_in_roadmap": "found no path in the roadmap",
    "invalid_path": "failed: the path did not pass its final collision check",
}


def outcome(result: dict) -> str:
    """``found a path in 0.412 s``, ``timed out without a path after 5 s (the time limit)``,
    with the planner's own message after it."""
    status = result["status"]
    words = OUTCOMES.get(status, status.replace("_", " "))
    seconds = result.get("planning_time_s")
    if status == "timeout" and result.get("time_limit"):
        words += f" after {result['time_limit']:g} s (the time limit)"
    elif seconds is not None:
        words += f" in {seconds:.3f} s"
    message = result.get("message")
    return words + (f": {message}" if message else "")


def path_length(length: float, metric_unit: float) -> str:
    """A path length in the planner's metric units and what they mean: ``123.4 units of 1 cm``
    (no point of the robot moves farther than that along the path)."""
    return f"{length:.1f} units of {_unit(metric_unit)}"


def length_unit(metric_unit: float) -> str:
    """A table column's unit: ``units of 1 cm``."""
    return f"units of {_unit(metric_unit)}"


def _unit(metric_unit: float) -> str:
    if metric_unit >= 1.0:
        return f"{metric_unit:g} m"
    if metric_unit >= 0.01:
        return f"{100 * metric_unit:g} cm"
    return f"{1000 * metric_unit:g} mm"


def job_news(events: list[dict]) -> str | None:
    """What a batch of a job's events says about its place in the queue: the newest ``waiting``
    reason (``waiting for a free worker (1 of 1 busy)``), or ``running`` once it started."""
    if any(e["type"] == "state" and (e.get("data") or {}).get("state") == "running" for e in events):
        return "running"
    waiting = next((e["data"] for e in reversed(events) if e["type"] == "waiting"), None)
    return None if waiting is None else waiting["reason"]


def stopped(what: str, job: dict) -> str:
    """A job that ended without a result: ``plan 1234abcd cancelled``, ``... failed: reason``.
    A cancelled job says only that (the server's note on a result it discarded is for the API)."""
    state = job["state"]
    if state == "cancelled":
        return f"{what} {job['id'][:8]} cancelled"
    if state == "interrupted":
        return f"{what} {job['id'][:8]} interrupted: the server stopped before it ended"
    return f"{what} {job['id'][:8]} {state}" + (f": {job['error']}" if job.get("error") else "")
