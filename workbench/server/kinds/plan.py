"""The ``plan`` job kind: plan a scene's problem or one of its tasks, as :func:`workbench.plan`
does (one resolution path, :mod:`workbench.scenes.request`), with ``growth`` and ``progress``
events while the planner runs.

The planner's growth observer hands over batches of new vertices and edges as it adds them;
the job gathers them and sends one ``growth`` event per ``growth_interval`` (default 0.1 s),
so a reader sees the trees or the roadmap grow at a steady rate however fast the planner is.
"""

from __future__ import annotations

import json
import threading
import time

import numpy as np
from pydantic import Field, StrictBool

from workbench.scenes.request import check_plan_settings
from workbench.scenes.schema import Scene, SceneError
from workbench.scenes.settings import PlanSettings
from workbench.server.jobs import JobKind, JobRequestError, KindParams
from workbench.server.kinds.checks import check_time_limit
from workbench.server.limits import Limits
from workbench.server.worker import JobContext
from workbench.tasks import ROADMAP_FILE
from workbench.trajectory.settings import TrajectorySettings


class PlanParams(KindParams, PlanSettings):
    """The plan settings (:class:`~workbench.scenes.settings.PlanSettings`, as :func:`workbench.plan`
    takes them; left out: the scene's) and what only a job has."""

    include_graph: StrictBool = Field(False, description="put the planner's graph into the result (it is always an artefact)")
    growth_interval: float = Field(0.1, ge=0.02, le=10, description="seconds between growth batches")
    roadmap: str | None = Field(None, pattern=r"^[0-9a-f]{8,64}$",
                                description="id of a finished roadmap job: plan on its stored roadmap")
    revalidate: StrictBool = Field(False, description="with roadmap: re-check a stale roadmap against what changed "
                                                "instead of refusing it")
    trajectory: TrajectorySettings | None = Field(None, description=(
        "time-parameterise the found path ({} for the defaults; docs/trajectories.md): the result's trajectory "
        "holds its summary, GET /api/jobs/{id}/trajectory its samples"))

    def settings(self) -> PlanSettings:
        """The plan settings alone."""
        return PlanSettings.model_validate(self.model_dump(include=set(PlanSettings.model_fields), exclude_unset=True))


def check_plan(params: PlanParams, scene: Scene, limits: Limits) -> None:
    """Every setting names something that exists (planner, sampler, options, task), the problem
    is complete, and the time limit is within the server's."""
    if params.roadmap is not None and params.task is not None:
        raise JobRequestError("params.roadmap: a stored roadmap answers the scene's start and goal, not a task")
    if params.time_limit is not None:
        check_time_limit(params.time_limit, limits, "params.time_limit")
    else:
        check_time_limit(scene.planner.time_limit, limits, "scene.planner.time_limit")
    tasks = [task.name for task in scene.tasks]
    if params.task is not None and params.task not in tasks:
        raise JobRequestError(f"params.task: scene {scene.name} has no task {params.task!r}; tasks: {tasks}")
    try:
        check_plan_settings(scene, params.settings())
    except SceneError as error:
        raise JobRequestError(f"params: {error}") from None
    if params.trajectory is not None:
        check_trajectory(params, scene)


def check_trajectory(params: PlanParams, scene: Scene) -> None:
    """The trajectory's joints exist and the joints the plan may move have the limits it needs."""
    from workbench.scenes.world import robot_of
    from workbench.trajectory.jobs import check_trajectory_request
    from workbench.trajectory.limits import TrajectoryError

    robot = robot_of(scene)
    task = next((t for t in scene.tasks if t.name == params.task), None)
    active = (task.active_joints if task is not None else None) or scene.active_joints or robot.default_group
    try:
        check_trajectory_request(params.trajectory, robot, robot.indices(active))
    except TrajectoryError as error:
        raise JobRequestError(f"params.trajectory.{error}") from None


class GrowthEvents:
    """Gathers a planner's growth batches into ``growth`` event data (thread-safe: the planner
    adds, a timer takes)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._batches: list = []
        self.vertices = 0
        self.edges = 0

    def add(self, batch) -> None:
        with self._lock:
            self._batches.append(batch)
            self.vertices, self.edges = batch.counters["vertices"], batch.counters["edges"]

    def take(self) -> dict | None:
        """The event data of everything added since the last call (``None``: nothing new)."""
        with self._lock:
            batches, self._batches = self._batches, []
        if not batches:
            return None
        dof = batches[0].vertices.shape[1] if batches[0].vertices.ndim == 2 else 0
        vertices = np.concatenate([b.vertices.reshape(-1, dof) for b in batches])
        edges = np.concatenate([b.edges.reshape(-1, 2) for b in batches])
        return {
            "first": int(batches[0].first_vertex),
            "vertices": np.round(vertices, 6).tolist(),
            "component": np.concatenate([b.trees for b in batches]).astype(int).tolist(),
            "parents": np.concatenate([b.parents for b in batches]).astype(int).tolist(),
            "edges": edges.astype(int).tolist(),
            "total_vertices": int(batches[-1].counters["vertices"]),
            "total_edges": int(batches[-1].counters["edges"]),
        }


def run_plan(context: JobContext) -> dict:
    """Plan the scene's problem (or task) as :func:`workbench.plan` does; a timer thread sends
    the gathered growth and the progress every ``growth_interval`` seconds."""
    from workbench.scenes.request import resolve_plan_request, run_plan_request

    params = PlanParams.model_validate(context.params)
    scene = context.scene
    # a resolution of the request's own needs a world of its own; the worker keeps the scene's
    request = resolve_plan_request(scene, params.settings(), context.world() if params.resolution is None else None)
    world = request.world
    growth = GrowthEvents()
    checks_before = world.checker.counter.configurations
    started = time.perf_counter()
    done = threading.Event()

    def publish(fraction: float) -> None:
        data = growth.take()
        if data is not None:
            context.emit("growth", data)
        context.progress(fraction, nodes=growth.vertices, edges=growth.edges,
                         checks=world.checker.counter.configurations - checks_before,
                         elapsed_s=round(time.perf_counter() - started, 4))

    def tick() -> None:
        while not done.wait(params.growth_interval):
            publish(min((time.perf_counter() - started) / request.time_limit, 0.99))

    timer = threading.Thread(target=tick, name="growth-events", daemon=True)
    timer.start()
    try:
        if params.roadmap is None:
            result = run_plan_request(request, cancel=context.cancel, observer=growth.add)
        else:
            from workbench.tasks.jobs import plan_on_roadmap

            result = plan_on_roadmap(request, context.input_path(params.roadmap, ROADMAP_FILE), params.revalidate,
                                     cancel=context.cancel, observer=growth.add)
    finally:
        done.set()
        timer.join()
    publish(1.0)
    if result.graph is not None:
        context.write_artefact("graph.json", json.dumps(result.graph.to_dict()), "application/json")
    data = result.to_dict(include_graph=params.include_graph)
    if params.trajectory is not None:
        from workbench.trajectory.jobs import make_trajectory

        data["trajectory"] = make_trajectory(result, world, params.trajectory, context.write_artefact)
    bidirectional = getattr(request.options, "bidirectional", None)
    data.update(scene=scene.name, task=params.task, time_limit=request.time_limit, bidirectional=bidirectional)
    return data


def plan_inputs(params: PlanParams) -> list[tuple[str, str]]:
    return [] if params.roadmap is None else [(params.roadmap, ROADMAP_FILE)]


PLAN = JobKind("plan", run_plan, PlanParams, check=check_plan, inputs=plan_inputs,
               description="plan a scene's problem or task (workbench.plan)")
