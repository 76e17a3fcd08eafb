"""Job runners for stored roadmaps, as plain functions the server's job kinds call.

:func:`build_roadmap_job` builds and saves a roadmap of a scene (the ``roadmap`` job kind);
:func:`plan_on_roadmap` plans a resolved request on a stored roadmap (a ``plan`` job that
names one).
"""

from __future__ import annotations

import threading
from pathlib import Path

from workbench.planning.problem import PlanResult
from workbench.scenes.request import PlanRequest
from workbench.tasks import ROADMAP_FILE
from workbench.tasks.roadmaps import RoadmapError, build_scene_roadmap, load_roadmap, save_roadmap


def build_roadmap_job(world, artefact_dir: Path, planner: str = "prm-visibility", samples: int = 2000,
                      seed: int = 0, time_limit: float = 600.0, active_joints=None, sampler: str | None = None,
                      sampler_options: dict | None = None, progress=None) -> dict:
    """Build a roadmap of ``world``'s scene (:func:`build_scene_roadmap`), save it as
    ``artefact_dir/roadmap.npz`` and return its summary (``info`` plus ``file``)."""
    stored = build_scene_roadmap(world, planner, samples, seed, time_limit, active_joints, sampler, sampler_options,
                                 progress)
    path = save_roadmap(stored, Path(artefact_dir) / ROADMAP_FILE)
    return {**stored.info(), "file": path.name}


def plan_on_roadmap(request: PlanRequest, roadmap_path: Path, revalidate: bool = False,
                    cancel: threading.Event | None = None, observer=None) -> PlanResult:
    """Plan an undivided request on the stored roadmap at ``roadmap_path`` (loaded for the
    request's world: refused when stale unless ``revalidate``); raises :class:`RoadmapError`."""
    if request.divided:
        raise RoadmapError("a stored roadmap answers one start and goal; plan the task with use_via=False")
    stored = load_roadmap(roadmap_path, request.world, revalidate=revalidate)
    result = stored.solve(request.world, request.problem, request.time_limit, cancel=cancel, observer=observer)
    result.joint_names = list(request.world.robot.joint_names)
    return result
