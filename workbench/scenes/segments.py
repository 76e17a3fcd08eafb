"""Planning a resolved request's chain of segments: start → via 1 → ... → goal.

The study splits a hard task into legs, each planned with its own planner, sampler and joint
subset (see docs/task_planning.md). :func:`plan_segments` plans the legs of a resolved
request one after the other within one time budget and joins their paths;
:func:`planner_for` builds the planner a segment asks for through the one factory
:func:`workbench.planning.planners.make_planner`.
"""

from __future__ import annotations

import threading
import time
from typing import TYPE_CHECKING

import numpy as np

from workbench.planning.planners.base import GrowthBatch, GrowthObserver
from workbench.planning.problem import PlanResult, Status, check_endpoints, path_length
from workbench.planning.solve import solve

if TYPE_CHECKING:
    from workbench.planning.planners.base import Planner
    from workbench.scenes.request import PlanRequest, Segment
    from workbench.scenes.world import World


def planner_for(segment: Segment | PlanRequest, world: World, observer: GrowthObserver | None = None) -> Planner:
    """The planner a segment (or an undivided request) asks for, from the one factory."""
    from workbench.planning.planners import make_planner

    return make_planner(segment.planner, world.space, world.checker, options=segment.options,
                        sampler=segment.sampler, observer=observer, local_planner=world.local)


def _offset_observer(observer: GrowthObserver | None, offset: list[int], segment: int) -> GrowthObserver | None:
    """Global ids continue across segments, so a viewer sees one growing forest."""
    if observer is None:
        return None

    def forward(batch: GrowthBatch) -> None:
        shift = offset[0]
        parents = np.where(batch.parents >= 0, batch.parents + shift, -1)
        observer(GrowthBatch(batch.first_vertex + shift, batch.vertices, batch.trees, parents, batch.edges + shift,
                             {**batch.counters, "segment": segment}, batch.samples_at))

    return forward


def plan_segments(request: PlanRequest, cancel: threading.Event | None = None,
                  observer: GrowthObserver | None = None, shortcut: bool = True) -> PlanResult:
    """Plan the request's segments in order and concatenate their paths.

    Every intermediate configuration is checked before planning starts (a via in collision
    fails at once, naming it). Each segment gets its own time limit when the scene sets one,
    else what is left of the request's; the first segment that fails ends the chain and names
    itself in the message. ``details["segments"]`` reports each segment's planner, sampler,
    active joints, status, time, checks, samples and path length."""
    started = time.perf_counter()
    world = request.world
    checks_before = world.checker.counter.configurations
    reports: list[dict] = []
    pieces: list[np.ndarray] = []
    samples = iterations = 0
    offset = [0]
    status, message = Status.SUCCESS, ""
    for segment in request.segments[:-1]:
        check = check_endpoints(segment.problem, world.space, world.checker)
        start, end = segment.name.split(" → ")
        if check.status is Status.INVALID_START:
            status, message = check.status, f"task {request.task}: {start}: {check.message}"
            break
        if check.status is Status.INVALID_GOAL:
            reason = check.dropped.get(0, check.message)
            verb = "" if reason.startswith("differs") else "is "
            status, message = check.status, f"task {request.task}: {end} {verb}{reason}"
            break
    if status is Status.SUCCESS:
        for index, segment in enumerate(request.segments):
            remaining = request.time_limit - (time.perf_counter() - started)
            limit = segment.time_limit if segment.time_limit is not None else remaining
            if limit <= 0:
                status, message = Status.TIMEOUT, f"segment '{segment.name}' had no time left"
                reports.append(_report(segment, world, None))
                break
            planner = planner_for(segment, world, _offset_observer(observer, offset, index))
            result = solve(world.space, world.checker, segment.problem, planner, time_limit=limit, cancel=cancel,
                           shortcut=shortcut)
            offset[0] += getattr(getattr(planner, "recorder", None), "vertices_total", 0)
            reports.append(_report(segment, world, result))
            samples += result.samples
            iterations += result.iterations
            if not result.solved:
                status = result.status
                message = f"segment '{segment.name}' failed: {result.status.value}" + (
                    f" ({result.message})" if result.message else "")
                break
            pieces.append(result.path if not pieces else result.path[1:])
    path = np.concatenate(pieces) if pieces and status is Status.SUCCESS else np.empty((0, world.space.dof))
    return PlanResult(
        status=status, planner="+".join(dict.fromkeys(s.planner for s in request.segments)), seed=request.seed,
        joint_names=list(world.robot.joint_names), path=path, path_length=path_length(world.space, path),
        planning_time_s=time.perf_counter() - started,
        collision_checks=world.checker.counter.configurations - checks_before, samples=samples,
        iterations=iterations, graph=None, goal_index=0 if status is Status.SUCCESS else -1, message=message,
        details={"divided": True, "segments": reports, "waypoints": len(path),
                 "planner_time_s": sum(r["planner_time_s"] for r in reports)})


def _report(segment: Segment, world: World, result: PlanResult | None) -> dict:
    joints = [world.robot.joint_names[i] for i in segment.problem.active_joints]
    entry = {"name": segment.name, "planner": segment.planner, "sampler": segment.sampler.name,
             "active_joints": joints, "dof": len(joints)}
    if result is None:
        return {**entry, "status": Status.TIMEOUT.value, "planning_time_s": 0.0, "planner_time_s": 0.0,
                "collision_checks": 0, "samples": 0, "path_length": 0.0, "waypoints": 0, "message": "no time left"}
    return {**entry, "status": result.status.value, "planning_time_s": result.planning_time_s,
            "planner_time_s": result.details.get("planner_time_s", result.planning_time_s),
            "collision_checks": result.collision_checks, "samples": result.samples,
            "path_length": result.path_length, "waypoints": len(result.path), "message": result.message}
