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
from workbench.scenes.request import scene_problem as problem_from_scene
from workbench.scenes.schema import Scene, SceneError
from workbench.scenes.settings import PlanSettings

if TYPE_CHECKING:
    from workbench.scenes.world import World

__all__ = ["PlanSettings", "Scene", "SceneError", "World", "build_world", "load_scene", "plan", "prepare",
           "problem_from_scene"]


def __getattr__(name: str):
    # The world pulls in the geometry stack (fcl, numba, trimesh); importing the package or
    # its scene schema alone must not.
    if name in ("World", "build_world"):
        from workbench.scenes import world

        return getattr(world, name)
    raise AttributeError(f"module 'workbench' has no attribute {name!r}")


def prepare(steps=None, progress=None):
    """Compile, or load from numba's cache, the workbench's compiled kernels: on a machine's
    first run this takes about half a CPU-minute, afterwards well under a second. Every plan
    prepares what it needs before its clock starts; call this first to do it all up front
    (``steps``: names of :mod:`workbench.compiled` steps, None: all; ``progress`` as for
    :func:`workbench.compiled.prepare`). Returns the reports of the steps run now."""
    from workbench.compiled import prepare as run_steps

    import_kernels()
    return run_steps(steps, progress)


def import_kernels() -> None:
    """Import every module that declares compiled kernels and their preparation steps (this
    compiles and loads nothing: a worker does it while it waits for the kernels to be ready)."""
    from workbench.collision import preparation  # noqa: F401  (each import declares its steps)
    from workbench.exploration import raycast  # noqa: F401
    from workbench.model import kinematics  # noqa: F401
    from workbench.planning import shortcut, solve  # noqa: F401


def plan(scene: Scene | str | Path, planner: str | None = None, *, bidirectional: bool | None = None,
         seed: int | None = None, time_limit: float | None = None, task: str | None = None,
         sampler: str | None = None, sampler_options: dict | None = None, options: dict | None = None,
         resolution: float | None = None, use_via: bool = True, cancel: threading.Event | None = None,
         world: World | None = None, observer=None, settings: PlanSettings | None = None):
    """Plan a scene's problem, or one of its tasks; settings left out come from the scene's
    ``planner`` section (see :mod:`workbench.scenes.request`). A task with intermediate
    configurations is planned segment by segment unless ``use_via=False``. The settings may
    come as keywords or as one :class:`~workbench.scenes.settings.PlanSettings` (not both).

    Returns a :class:`~workbench.planning.problem.PlanResult` (never ``None``): its ``status`` says
    whether a path was found; a returned path is collision-free at the resolution. An unknown
    planner, sampler, option or task, or a value out of range, raises :class:`SceneError` naming it.
    """
    from workbench.scenes.request import resolve_plan_request, run_plan_request

    keywords = {"planner": planner, "bidirectional": bidirectional, "seed": seed, "time_limit": time_limit,
                "task": task, "sampler": sampler, "sampler_options": sampler_options, "options": options,
                "resolution": resolution}
    given = {key: value for key, value in keywords.items() if value is not None}
    if settings is None:
        settings = PlanSettings.checked(**given, use_via=use_via)
    elif given or not use_via:
        raise SceneError(f"give the settings as keywords or as settings=PlanSettings(...), not both "
                         f"({', '.join(given) or 'use_via'} given too)")
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    request = resolve_plan_request(scene, settings, world)
    return run_plan_request(request, cancel=cancel, observer=observer)
