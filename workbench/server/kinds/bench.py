"""The ``bench`` job kind: repeated seeded runs of one or more planners on the job's scene and
their statistics (:func:`workbench.bench.runs.run_benchmark`), with JSON, CSV and OMPL-log
artefacts."""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, Field

from workbench.planning import catalog
from workbench.scenes.schema import Scene, catalogue_enum
from workbench.server.jobs import JobKind, JobRequestError, KindParams
from workbench.server.kinds.checks import check_time_limit
from workbench.server.limits import Limits
from workbench.server.worker import JobContext


def _bench_planner(name: str) -> str:
    from workbench.bench.runs import PlannerChoice

    PlannerChoice.parse(name)
    return name


def bench_planner_names() -> list[str]:
    """The names a benchmark takes: every planner, and the tree planners with ``:bi`` or ``:uni``."""
    return [*catalog.planner_names(), *(f"{name}:{way}" for name in catalog.bidirectional_planners()
                                        for way in ("bi", "uni"))]


BenchPlanner = Annotated[str, AfterValidator(_bench_planner), Field(json_schema_extra=catalogue_enum(bench_planner_names))]


class BenchParams(KindParams):
    planners: list[BenchPlanner] = Field(default_factory=list, max_length=32,
                                         description="planner names, optionally ':bi'/':uni'; default: the scene's "
                                                     "planner")
    runs: int = Field(5, ge=1, le=1000, description="runs per planner")
    seed: int = Field(0, ge=0, le=2**63 - 1)
    time_limit: float | None = Field(None, gt=0, le=86400, description="seconds per run; default: the scene's")


def check_bench(params: BenchParams, scene: Scene, limits: Limits) -> None:
    """Runs and time per run within the server's limits."""
    runs = params.runs * max(1, len(params.planners))
    if runs > limits.max_bench_runs:
        raise JobRequestError(f"params.runs: {runs} runs ({params.runs} x {max(1, len(params.planners))} planners) "
                              f"exceed this server's limit max_bench_runs={limits.max_bench_runs}")
    if params.time_limit is not None:
        check_time_limit(params.time_limit, limits, "params.time_limit", " per run")
    else:
        check_time_limit(scene.planner.time_limit, limits, "scene.planner.time_limit", " per run")


def run_bench(context: JobContext) -> dict:
    """:func:`workbench.bench.runs.run_benchmark` on the job's scene, in this worker (the engine
    already spreads jobs over the cores)."""
    from workbench.bench.runs import run_benchmark

    params = BenchParams.model_validate(context.params)
    planners = params.planners or [context.scene.planner.planner]
    context.progress(0.0, runs=0, runs_total=params.runs * len(planners))
    report = run_benchmark([context.scene], planners, runs=params.runs, seed=params.seed,
                           time_limit=params.time_limit, workers=1, progress=False)
    report.write_json(context.artefact_path("bench.json"))
    context.add_artefact("bench.json", "application/json")
    report.write_csv(context.artefact_path("bench.csv"))
    context.add_artefact("bench.csv", "text/csv")
    report.write_csv(context.artefact_path("bench_summary.csv"), summary=True)
    context.add_artefact("bench_summary.csv", "text/csv")
    for path in report.write_ompl_log(context.artefact_path("bench.log")):
        context.add_artefact(path.name, "text/plain")
    context.progress(1.0, runs=len(report.runs), runs_total=len(report.runs))
    return report.to_dict()


BENCH = JobKind("bench", run_bench, BenchParams, check=check_bench, cooperative_cancel=False,
                description="repeated seeded runs and statistics (workbench.bench.runs)")
