"""The ``roadmap`` job kind: build a stored roadmap of the job's scene over its static
obstacles (:func:`workbench.tasks.jobs.build_roadmap_job`); the roadmap is the job's
``roadmap.npz`` artefact."""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, Field, field_validator

from workbench.planning import catalog
from workbench.scenes.schema import SamplerName, Scene, catalogue_enum, fitting_options
from workbench.server.jobs import JobKind, KindParams
from workbench.server.kinds.checks import check_active_joints, check_time_limit
from workbench.server.limits import Limits
from workbench.server.worker import JobContext

RoadmapPlanner = Annotated[str, AfterValidator(lambda name: catalog.check_planner_name(name, family="roadmap")),
                           Field(description="a roadmap planner of the catalogue",
                                 json_schema_extra=catalogue_enum(lambda: catalog.planner_names("roadmap")))]


class RoadmapParams(KindParams):
    planner: RoadmapPlanner = "prm-visibility"
    sampler: SamplerName | None = Field(None, description="default: the scene's")
    sampler_options: dict | None = Field(None, description="the sampler's parameters; default: the scene's when "
                                                           "the sampler is the scene's")
    samples: int = Field(2000, ge=1, le=10_000_000, description="samples drawn while building")
    seed: int = Field(0, ge=0, le=2**63 - 1)
    time_limit: float = Field(600.0, gt=0, le=86400, description="seconds")
    active_joints: list[str] | str | None = Field(None, description="group or joint names; default: the scene's")

    _fit = field_validator("sampler_options")(lambda value, info: fitting_options(value, info))


def check_roadmap(params: RoadmapParams, scene: Scene, limits: Limits) -> None:
    """The time limit is within the server's; the active joints exist."""
    check_time_limit(params.time_limit, limits, "params.time_limit")
    check_active_joints(scene, params.active_joints)


def run_roadmap(context: JobContext) -> dict:
    from workbench.tasks.jobs import ROADMAP_FILE, build_roadmap_job

    params = RoadmapParams.model_validate(context.params)
    context.progress(0.0, samples=0)
    summary = build_roadmap_job(context.world(), context.artefact_path(ROADMAP_FILE).parent, params.planner,
                                params.samples, params.seed, params.time_limit, params.active_joints,
                                params.sampler, params.sampler_options,
                                lambda drawn, total: context.progress(min(drawn / total, 0.99), samples=drawn))
    context.add_artefact(ROADMAP_FILE, "application/octet-stream")
    context.progress(1.0, samples=summary["samples"], nodes=summary["vertices"], edges=summary["edges"])
    return summary


ROADMAP = JobKind("roadmap", run_roadmap, RoadmapParams, check=check_roadmap, cooperative_cancel=False,
                  description="build a stored roadmap of the scene's static obstacles (workbench roadmap build)")
