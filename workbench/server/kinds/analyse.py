"""The ``analyse`` job kind: one C-space analysis of :mod:`workbench.analysis.cspace` (the
diagonal, the free ratio, the connectivity) over a joint subset of the job's scene."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, StrictBool

from workbench.scenes.schema import Scene
from workbench.server.jobs import JobKind, KindParams
from workbench.server.kinds.checks import check_active_joints, check_time_limit
from workbench.server.limits import Limits
from workbench.server.worker import JobContext


class AnalyseParams(KindParams):
    analysis: Literal["diagonal", "free_ratio", "connectivity"] = "free_ratio"
    active_joints: list[str] | str | None = Field(None, description="group or joint names; default: the scene's")
    samples: int | None = Field(None, ge=1, le=10_000_000,
                                description="default: 100000 (free_ratio), 1000 (connectivity)")
    seed: int = Field(0, ge=0, le=2**63 - 1)
    with_obstacles: StrictBool = Field(True, description="free_ratio: False checks self-collision only")
    confidence: float = Field(0.95, gt=0, lt=1, description="free_ratio: of the Wilson interval")
    time_limit: float = Field(60.0, gt=0, le=86400, description="connectivity: seconds")


def check_analyse(params: AnalyseParams, scene: Scene, limits: Limits) -> None:
    """The active joints exist; the time limit is within the server's."""
    if params.analysis == "connectivity":
        check_time_limit(params.time_limit, limits, "params.time_limit")
    check_active_joints(scene, params.active_joints)


def run_analyse(context: JobContext) -> dict:
    """The diagonal, the free ratio or the connectivity of the scene's C-space."""
    import workbench.analysis.cspace as analysis

    params = AnalyseParams.model_validate(context.params)
    world = context.world()
    context.progress(0.0, analysis=params.analysis)
    if params.analysis == "diagonal":
        report = analysis.diagonal_report(world, params.active_joints)
    elif params.analysis == "free_ratio":
        report = analysis.free_ratio(world, params.active_joints, samples=params.samples or 100_000,
                                     seed=params.seed, with_obstacles=params.with_obstacles,
                                     confidence=params.confidence)
    else:
        report = analysis.connectivity_report(world, params.active_joints, samples=params.samples or 1000,
                                              seed=params.seed, time_limit=params.time_limit)
    data = report.to_dict()
    data["analysis"] = params.analysis
    context.write_artefact(f"{params.analysis}.txt", report.format_table(), "text/plain")
    return data


ANALYSE = JobKind("analyse", run_analyse, AnalyseParams, check=check_analyse, cooperative_cancel=False,
                  description="C-space analysis: diagonal, free ratio, connectivity (workbench.analysis.cspace)")
