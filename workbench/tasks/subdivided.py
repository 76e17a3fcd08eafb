"""Subdivided tasks: a chain of segments through intermediate configurations.

The study splits a hard task into legs, start → approach configuration → goal, each planned
with its own planner, sampler and joint subset; its task 4 (pull a box out of a low shelf)
goes through the goal with the right shoulder raised about 17°, so the hand is clear of the
box before it moves in. :func:`plan_segments` plans the legs of a resolved request one after
the other within one time budget and joins their paths; :func:`approach_configuration`
derives such an intermediate configuration from a goal.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from workbench.planning.planners.base import GrowthBatch, GrowthObserver
from workbench.planning.problem import PlanResult, Status, check_endpoints, path_length
from workbench.planning.solve import solve
from workbench.scenes.request import PlanRequest, planner_for
from workbench.scenes.schema import SceneError


def approach_configuration(world, goal: np.ndarray, offsets: dict[str, float], name: str = "approach") -> np.ndarray:
    """``goal`` with the named joints offset (radians or metres), e.g. ``{"right_arm_2":
    np.radians(17)}``; raises :class:`SceneError` naming the joint if the result leaves its
    limits, or naming ``name`` if it is in collision."""
    robot = world.robot
    q = np.array(goal, dtype=float)
    for joint, offset in offsets.items():
        if joint not in robot.joint_index:
            raise SceneError(f"{name}: unknown joint {joint!r} of robot {robot.name}")
        i = robot.joint_index[joint]
        q[i] += float(offset)
        if not robot.lower[i] - 1e-9 <= q[i] <= robot.upper[i] + 1e-9:
            raise SceneError(f"{name}: {joint} = {q[i]:.4f} is outside its limits "
                             f"[{robot.lower[i]:.4f}, {robot.upper[i]:.4f}]")
    if not world.checker.is_valid(q):
        raise SceneError(f"{name}: the configuration is in collision")
    return q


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


def _report(segment, world, result: PlanResult | None) -> dict:
    joints = [world.robot.joint_names[i] for i in segment.problem.active_joints]
    entry = {"name": segment.name, "planner": segment.planner, "sampler": segment.sampler,
             "active_joints": joints, "dof": len(joints)}
    if result is None:
        return {**entry, "status": Status.TIMEOUT.value, "planning_time_s": 0.0, "planner_time_s": 0.0,
                "collision_checks": 0, "samples": 0, "path_length": 0.0, "waypoints": 0, "message": "no time left"}
    return {**entry, "status": result.status.value, "planning_time_s": result.planning_time_s,
            "planner_time_s": result.details.get("planner_time_s", result.planning_time_s),
            "collision_checks": result.collision_checks, "samples": result.samples,
            "path_length": result.path_length, "waypoints": len(result.path), "message": result.message}


def scene_tasks(world) -> list[dict]:
    """The scene's tasks as a viewer lists them: name, description, start, goal, the
    intermediate configurations (arrays) and each segment's planner, sampler and active joints."""
    from workbench.scenes.request import PlanOverrides, resolve_plan_request

    tasks = []
    for task in world.scene.tasks:
        request = resolve_plan_request(world.scene, PlanOverrides(task=task.name), world)
        tasks.append({
            "name": task.name, "description": task.description,
            "start": request.problem.start, "goal": request.problem.goal,
            "via": [segment.problem.goal for segment in request.segments[:-1]],
            "segments": [{"name": s.name, "planner": s.planner, "sampler": s.sampler,
                          "active_joints": [world.robot.joint_names[i] for i in s.problem.active_joints]}
                         for s in request.segments],
        })
    return tasks
