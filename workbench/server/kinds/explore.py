"""The ``explore`` job kind: the exploration loop on the job's scene
(:func:`workbench.exploration.loop.explore`): a ``map`` event with the initial map, then
``candidates``, ``visit`` (path and changed voxels) and ``iteration`` (known-C fraction,
known volume, times) events; the final map is the artefact ``map.npz``."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, StrictBool

from workbench.exploration.budgets import MAX_DENSITY, check_box, check_voxels
from workbench.scenes.schema import Scene
from workbench.server.jobs import JobKind, JobRequestError, KindParams
from workbench.server.limits import Limits
from workbench.server.worker import JobContext


class ExploreParams(KindParams):
    method: Literal["M0", "M1", "M2", "M3"] = "M0"
    iterations: int = Field(5, ge=0, le=100)
    seed: int = Field(0, ge=0, le=2**63 - 1)
    score: Literal["mer", "mpv"] = "mer"
    candidates: int = Field(200, ge=1, le=10_000)
    visits: int = Field(10, ge=1, le=1000)
    limit: float | None = Field(None, gt=0, description="M1-M3 distance limit, metric units; default none")
    density: float = Field(10.0, gt=0, le=MAX_DENSITY, description="MER's Poisson density per cubic metre")
    sensor: Literal["point", "ray", "bundle"] = "bundle"
    voxel_size: float = Field(0.05, ge=0.01, le=1.0, description="metres")
    log_odds: StrictBool = False


def check_explore(params: ExploreParams, scene: Scene, limits: Limits) -> None:
    """The scene has an exploration region whose map at ``voxel_size`` is within the voxel limit."""
    region = scene.extensions.get("exploration")
    if region is None:
        raise JobRequestError(f"scene {scene.name} has no exploration region (extensions.exploration)")
    outer = region.get("outer_box") if isinstance(region, dict) else None
    if not isinstance(outer, dict) or "min" not in outer or "max" not in outer:
        raise JobRequestError(f"scene {scene.name}: extensions.exploration needs outer_box with min and max")
    try:
        check_voxels(outer["min"], outer["max"], params.voxel_size, limits.max_voxels,
                     "scene extensions.exploration.outer_box")
        boxes = {"known_free_box": region.get("known_free_box")}
        boxes.update({f"unknown_boxes[{i}]": box for i, box in enumerate(region.get("unknown_boxes") or [])})
        for key, box in boxes.items():
            if not isinstance(box, dict):
                raise JobRequestError(f"scene extensions.exploration.{key}: needs min and max")
            check_box(box.get("min"), box.get("max"), f"scene extensions.exploration.{key}")
    except ValueError as error:
        raise JobRequestError(str(error)) from None


def run_explore(context: JobContext) -> dict:
    from workbench.exploration.loop import ExploreOptions, explore
    from workbench.exploration.sensors import Sensor
    from workbench.server.kinds.scan import map_event

    params = ExploreParams.model_validate(context.params)
    options = ExploreOptions(method=params.method, iterations=params.iterations, seed=params.seed,
                             score=params.score, candidates=params.candidates, visits=params.visits,
                             limit=math.inf if params.limit is None else params.limit, density=params.density,
                             voxel_size=params.voxel_size, log_odds=params.log_odds, sensor=Sensor(params.sensor))
    total = max(1, params.iterations)

    def observer(event: dict) -> None:
        if event["type"] == "map":
            context.emit("map", map_event(event["grid"]))
            return
        context.emit(event["type"], event["data"])
        if event["type"] == "iteration":
            data = event["data"]
            context.progress(data["iteration"] / total, iteration=data["iteration"],
                             known_fraction=data["known_fraction"])

    result = explore(context.world(), options, observer=observer, cancel=context.cancel)
    context.write_artefact("map.npz", result.mapped.grid.to_bytes())
    return result.to_dict(include_paths=True)


EXPLORE = JobKind("explore", run_explore, ExploreParams, check=check_explore,
                  description="exploration loop: view-point candidates (M0-M3), MPV/MER, scans, known-C fraction "
                              "(workbench.exploration.loop)")
