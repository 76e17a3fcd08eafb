"""Subdivided tasks: intermediate configurations and a scene's chains of segments.

The study splits a hard task into legs, start → approach configuration → goal, each planned
with its own planner, sampler and joint subset; its task 4 (pull a box out of a low shelf)
goes through the goal with the right shoulder raised about 17°, so the hand is clear of the
box before it moves in. :func:`approach_configuration` derives such an intermediate
configuration from a goal; :func:`scene_tasks` lists a scene's tasks with their segments for
a viewer. The chain itself is resolved in :mod:`workbench.scenes.request` and planned by
:func:`workbench.scenes.segments.plan_segments`.
"""

from __future__ import annotations

import numpy as np

from workbench.scenes.request import PlanSettings, resolve_plan_request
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


def scene_tasks(world) -> list[dict]:
    """The scene's tasks as a viewer lists them: name, description, start, goal, the
    intermediate configurations (arrays) and each segment's planner, sampler and active joints."""
    tasks = []
    for task in world.scene.tasks:
        request = resolve_plan_request(world.scene, PlanSettings(task=task.name), world)
        tasks.append({
            "name": task.name, "description": task.description,
            "start": request.problem.start, "goal": request.problem.goal,
            "via": [segment.problem.goal for segment in request.segments[:-1]],
            "segments": [{"name": s.name, "planner": s.planner, "sampler": s.sampler.name,
                          "active_joints": [world.robot.joint_names[i] for i in s.problem.active_joints]}
                         for s in request.segments],
        })
    return tasks
