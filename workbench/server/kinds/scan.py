"""The ``scan`` job kind: plan and sense a scan trajectory of the job's scene
(:func:`workbench.exploration.scan.run_scan`): a ``map`` event with the initial map, one
``scan_pose`` event per pose (its IK outcome and the voxels its scan changed), the result,
and the sensed map as the artefact ``map.npz``."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, StrictBool

from workbench.scenes.schema import PlannerName, Scene
from workbench.server.jobs import JobKind, JobRequestError, KindParams
from workbench.server.limits import Limits
from workbench.server.worker import JobContext


class ScanParams(KindParams):
    planner: PlannerName = Field("rdt-connect", description="planner for joins whose straight line is blocked")
    seed: int = Field(0, ge=0, le=2**63 - 1)
    segment_time_limit: float = Field(2.0, gt=0, le=86400, description="seconds per join")
    always_plan: StrictBool = Field(False, description="plan every join, even when its straight line is free")
    sensor: Literal["point", "ray", "bundle"] = "bundle"
    trajectory: dict | None = Field(None, description="lines + poses_per_line, or polyline + spacing; "
                                                      "default: the scene's extensions.scan_trajectory")


def check_scan(params: ScanParams, scene: Scene, limits: Limits) -> None:
    """A known planner, a trajectory that gives poses, a join time limit within the server's."""
    from workbench.exploration.scan import scan_pose_count

    trajectory = params.trajectory if params.trajectory is not None else scene.extensions.get("scan_trajectory")
    if trajectory is None:
        raise JobRequestError(f"scene {scene.name} has no scan trajectory; give params.trajectory")
    field = "params.trajectory" if params.trajectory is not None else "scene extensions.scan_trajectory"
    try:
        scan_pose_count(trajectory, limits.max_scan_poses)
    except ValueError as error:
        raise JobRequestError(f"{field}: {error}") from None
    if params.segment_time_limit > limits.max_time_limit_s:
        raise JobRequestError(f"params.segment_time_limit: {params.segment_time_limit:g} s exceeds this server's "
                              f"limit max_time_limit_s={limits.max_time_limit_s:g}")


def run_scan_job(context: JobContext) -> dict:
    from workbench.exploration.scan import run_scan
    from workbench.exploration.sensors import MapSensing, Sensor

    params = ScanParams.model_validate(context.params)
    world = context.world()
    sense = MapSensing(world, Sensor(params.sensor))
    grid = sense.grid
    context.emit("map", map_event(grid))
    total = max(1, len(_poses(params, world)))

    def observer(event: dict) -> None:
        if "sensed" in event:
            event["changed"] = sense.changed.tolist()
            event["states"] = grid.states.reshape(-1)[sense.changed].tolist()
        context.emit("scan_pose", event)
        context.progress((event["index"] + 1) / total, poses=event["index"] + 1)

    result = run_scan(world, params.trajectory, planner=params.planner, seed=params.seed,
                      segment_time_limit=params.segment_time_limit, direct_first=not params.always_plan,
                      sense=sense, observer=observer, cancel=context.cancel)
    result.map_summary = grid.summary()
    context.write_artefact("map.npz", grid.to_bytes())
    return result.to_dict()


def _poses(params: ScanParams, world):
    from workbench.exploration.scan import scan_poses

    return scan_poses(params.trajectory or world.scene.extensions["scan_trajectory"])


def map_event(grid) -> dict:
    """A whole map as event data: the grid, and the flat indices of its free and occupied
    voxels; static voxels (the known obstacles, drawn as themselves) are left out."""
    import numpy as np

    flat, static = grid.states.reshape(-1), grid.static.reshape(-1)
    return {"origin": grid.origin.tolist(), "voxel_size": grid.voxel_size, "shape": list(grid.shape),
            "free": np.flatnonzero(flat == 1).tolist(), "occupied": np.flatnonzero((flat == 2) & ~static).tolist()}


SCAN = JobKind("scan", run_scan_job, ScanParams, check=check_scan,
               description="scan trajectory: IK per pose, planned joins, sensing into a voxel map "
                           "(workbench.exploration.scan)")
