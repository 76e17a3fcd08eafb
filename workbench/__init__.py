"""Planning Workbench: sampling-based motion planning, interactive and headless.

The short way in::

    import workbench
    scene = workbench.load_scene("kr16_cell_pillar")
    result = workbench.plan(scene, planner="rdt-connect", seed=0, time_limit=1.0)
    print(result.status, result.path_length, result.collision_checks)
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import TYPE_CHECKING

from workbench.scenes.files import load_scene
from workbench.scenes.schema import Scene, SceneError

if TYPE_CHECKING:
    from workbench.scenes.world import World

__all__ = ["Scene", "SceneError", "World", "build_world", "load_scene", "plan", "problem_from_scene"]


def __getattr__(name: str):
    # The world pulls in the geometry stack (fcl, numba, trimesh); importing the package or
    # its scene schema alone must not.
    if name in ("World", "build_world"):
        from workbench.scenes import world

        return getattr(world, name)
    raise AttributeError(f"module 'workbench' has no attribute {name!r}")


def problem_from_scene(world: World, task: str | None = None, seed: int | None = None):
    """The scene's planning problem (or one of its named tasks) for ``world``."""
    from workbench.planning.problem import Problem

    scene = world.scene
    if task is not None:
        match = next((t for t in scene.tasks if t.name == task), None)
        if match is None:
            raise SceneError(f"scene {scene.name} has no task {task!r}; tasks: {[t.name for t in scene.tasks]}")
        start = world.configuration(match.start, f"tasks.{task}.start")
        goal = world.configuration(match.goal, f"tasks.{task}.goal")
        active = world.active_indices(match.active_joints)
        return Problem(start, goal=goal, active_joints=active, seed=scene.planner.seed if seed is None else seed)
    if scene.start is None:
        raise SceneError(f"scene {scene.name} has no start configuration")
    start = world.configuration(scene.start, "start")
    active = world.active_indices()
    if scene.goal_set:
        goals = [world.configuration(g, f"goal_set.{i}") for i, g in enumerate(scene.goal_set)]
        return Problem(start, goal_set=goals, active_joints=active, seed=scene.planner.seed if seed is None else seed)
    if scene.goal is None:
        raise SceneError(f"scene {scene.name} has neither goal nor goal_set")
    goal = world.configuration(scene.goal, "goal")
    return Problem(start, goal=goal, active_joints=active, seed=scene.planner.seed if seed is None else seed)


def plan(scene: Scene | str | Path, planner: str | None = None, *, bidirectional: bool | None = None,
         seed: int | None = None, time_limit: float | None = None, task: str | None = None,
         cancel: threading.Event | None = None, world: World | None = None):
    """Plan a scene's problem; settings left out come from the scene's ``planner`` section.

    Returns a :class:`~workbench.planning.problem.PlanResult` (never ``None``): its ``status`` says
    whether a path was found; a returned path is collision-free at the resolution.
    """
    from workbench.planning.solve import solve
    from workbench.scenes.world import build_world

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    world = world or build_world(scene)
    settings = scene.planner
    problem = problem_from_scene(world, task, seed if seed is not None else settings.seed)
    result = solve(
        world.space, world.checker, problem, planner or settings.planner,
        bidirectional=settings.bidirectional if bidirectional is None else bidirectional,
        time_limit=settings.time_limit if time_limit is None else time_limit,
        cancel=cancel,
    )
    result.joint_names = list(world.robot.joint_names)
    return result
