"""The ``roadmap`` job kind: build a stored roadmap of the job's scene over its static
obstacles (:func:`workbench.tasks.jobs.build_roadmap_job`); the roadmap is the job's
``roadmap.npz`` artefact."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from workbench.scenes.schema import Scene
from workbench.server.jobs import JobKind, KindParams
from workbench.server.kinds.checks import check_active_joints, check_time_limit
from workbench.server.limits import Limits
from workbench.server.worker import JobContext


class RoadmapParams(KindParams):
    planner: Literal["prm-visibility", "prm-classic", "prm-star"] = "prm-visibility"
    samples: int = Field(2000, ge=1, le=10_000_000, description="samples drawn while building")
    seed: int = Field(0, ge=0, le=2**63 - 1)
    time_limit: float = Field(600.0, gt=0, le=86400, description="seconds")
    active_joints: list[str] | str | None = Field(None, description="group or joint names; default: the scene's")


def check_roadmap(params: RoadmapParams, scene: Scene, limits: Limits) -> None:
    """The time limit is within the server's; the active joints exist."""
    check_time_limit(params.time_limit, limits, "params.time_limit")
    check_active_joints(scene, params.active_joints)


def run_roadmap(context: JobContext) -> dict:
    from workbench.tasks.jobs import ROADMAP_FILE, build_roadmap_job

    params = RoadmapParams.model_validate(context.params)
    context.progress(0.0, samples=0)
    summary = build_roadmap_job(context.world(), context.artefact_path(ROADMAP_FILE).parent, params.planner,
                                params.samples, params.seed, params.time_limit, params.active_joints)
    context.add_artefact(ROADMAP_FILE, "application/octet-stream")
    context.progress(1.0, samples=summary["samples"], nodes=summary["vertices"], edges=summary["edges"])
    return summary


ROADMAP = JobKind("roadmap", run_roadmap, RoadmapParams, check=check_roadmap, cooperative_cancel=False,
                  description="build a stored roadmap of the scene's static obstacles (workbench roadmap build)")
