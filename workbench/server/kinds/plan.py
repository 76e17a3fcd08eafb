"""The ``plan`` job kind: plan a scene's problem or one of its tasks, as :func:`workbench.plan`
does, with growth and progress events while the planner runs."""

from __future__ import annotations

import dataclasses
import json
import math
import time

import numpy as np
from pydantic import Field, field_validator

from workbench.scenes.schema import Scene
from workbench.server.jobs import JobKind, JobRequestError, KindParams
from workbench.server.limits import Limits
from workbench.server.worker import JobContext


class GrowthTracker:
    """New vertices and edges of a planner graph since the last batch.

    Vertices get stable ids in the order they first appear, so batch ``k`` holds the vertices
    ``first .. first + len(vertices) - 1``. Tree planners (component = tree id) append to
    each tree, but ``PlannerGraph`` concatenates the trees, so positions shift as the start
    tree grows: ids are kept per tree. Roadmaps append vertices (components may merge; a
    vertex's component in a batch is the one it had then).
    """

    def __init__(self, trees: bool):
        self.trees = trees
        self.count = 0
        self._tree_ids: dict[int, np.ndarray] = {}
        self._edge_keys = np.empty(0, dtype=np.int64)

    def batch(self, graph) -> dict:
        vertices, edges, component = graph.vertices, np.asarray(graph.edges, dtype=np.int64), graph.component
        first = self.count
        if self.trees:
            stable = np.empty(len(vertices), dtype=np.int64)
            new = np.zeros(len(vertices), dtype=bool)
            for tree in np.unique(component):
                where = np.flatnonzero(component == tree)
                known = self._tree_ids.get(int(tree), np.empty(0, dtype=np.int64))
                fresh = np.arange(self.count, self.count + len(where) - len(known), dtype=np.int64)
                self.count += len(fresh)
                ids = np.concatenate([known, fresh])
                self._tree_ids[int(tree)] = ids
                stable[where] = ids
                new[where[len(known):]] = True
        else:
            stable = np.arange(len(vertices), dtype=np.int64)
            new = stable >= self.count
            self.count = max(self.count, len(vertices))
        order = np.argsort(stable[new], kind="stable")
        if len(edges):
            ends = np.sort(stable[edges], axis=1)
            keys = ends[:, 0] * (1 << 31) + ends[:, 1]
            fresh_edges = ~np.isin(keys, self._edge_keys)
            new_edges = ends[fresh_edges]
            self._edge_keys = np.union1d(self._edge_keys, keys[fresh_edges])
        else:
            new_edges = np.empty((0, 2), dtype=np.int64)
        return {
            "first": int(first),
            "vertices": np.round(vertices[new][order], 6).tolist(),
            "component": component[new][order].astype(int).tolist(),
            "edges": new_edges.tolist(),
            "total_vertices": int(self.count),
            "total_edges": int(len(self._edge_keys)),
        }


class PlanParams(KindParams):
    """Like :func:`workbench.plan`: settings left out come from the scene's ``planner`` section."""

    planner: str | None = Field(None, description="a name of workbench.planning.planners.PLANNERS")
    bidirectional: bool | None = None
    seed: int | None = Field(None, ge=0, le=2**63 - 1)
    time_limit: float | None = Field(None, gt=0, le=86400, description="seconds; default: the scene's")
    task: str | None = Field(None, description="one of the scene's named tasks")
    include_graph: bool = Field(False, description="put the planner's graph into the result (it is always an artefact)")
    growth_interval: float = Field(0.1, ge=0.02, le=10, description="seconds between growth batches")

    @field_validator("planner")
    @classmethod
    def _known_planner(cls, name: str | None) -> str | None:
        from workbench.planning.planners import PLANNERS

        if name is not None and name not in PLANNERS:
            raise ValueError(f"unknown planner {name!r}; known: {sorted(PLANNERS)}")
        return name


def check_plan(params: PlanParams, scene: Scene, limits: Limits) -> None:
    """The task exists, the problem is complete, the time limit within the server's."""
    time_limit = params.time_limit if params.time_limit is not None else scene.planner.time_limit
    if time_limit > limits.max_time_limit_s:
        field = "params.time_limit" if params.time_limit is not None else "scene.planner.time_limit"
        raise JobRequestError(f"{field}: {time_limit:g} s exceeds this server's limit max_time_limit_s="
                              f"{limits.max_time_limit_s:g}")
    if params.task is not None:
        if params.task not in [t.name for t in scene.tasks]:
            raise JobRequestError(f"params.task: scene {scene.name} has no task {params.task!r}; "
                                  f"tasks: {[t.name for t in scene.tasks]}")
        return
    if scene.start is None:
        raise JobRequestError(f"scene: scene {scene.name} has no start configuration (give params.task?)")
    if scene.goal is None and not scene.goal_set:
        raise JobRequestError(f"scene: scene {scene.name} has neither goal nor goal_set")


def run_plan(context: JobContext) -> dict:
    """Plan the scene's problem (or task) as :func:`workbench.plan` does, sampling the
    planner's graph every ``growth_interval`` seconds for progress and growth events."""
    from workbench import problem_from_scene
    from workbench.planning.planners import PLANNERS, TREE_PLANNERS
    from workbench.planning.solve import solve
    from workbench.planning.problem import Termination

    params = PlanParams.model_validate(context.params)
    scene, world = context.scene, context.world()
    settings = scene.planner
    name = params.planner or settings.planner
    bidirectional = settings.bidirectional if params.bidirectional is None else params.bidirectional
    time_limit = params.time_limit if params.time_limit is not None else settings.time_limit
    problem = problem_from_scene(world, params.task, params.seed if params.seed is not None else settings.seed)
    planner_class = PLANNERS[name]
    options = planner_class.Options()
    if name in TREE_PLANNERS:
        options = dataclasses.replace(options, bidirectional=bidirectional)
    planner = planner_class(world.space, world.checker, options)
    tracker = GrowthTracker(trees=name in TREE_PLANNERS)
    checks_before = world.checker.counter.configurations
    started = time.perf_counter()
    last_sample = [-math.inf]

    def publish(graph, fraction: float) -> None:
        batch = tracker.batch(graph)
        if batch["vertices"] or batch["edges"]:
            context.emit("growth", batch)
        context.progress(fraction, nodes=batch["total_vertices"], edges=batch["total_edges"],
                         checks=world.checker.counter.configurations - checks_before,
                         elapsed_s=round(time.perf_counter() - started, 4))

    def sample() -> bool:
        now = time.perf_counter()
        if now - last_sample[0] >= params.growth_interval:
            last_sample[0] = now
            publish(planner.graph(), min((now - started) / time_limit, 0.99))
        return False

    result = solve(world.space, world.checker, problem, planner, time_limit=time_limit, cancel=context.cancel,
                   termination=Termination.when(sample, "progress sampling"))
    result.joint_names = list(world.robot.joint_names)
    if result.graph is not None:
        publish(result.graph, 1.0)
        context.write_artefact("graph.json", json.dumps(result.graph.to_dict()), "application/json")
    data = result.to_dict(include_graph=params.include_graph)
    data.update(scene=scene.name, task=params.task, time_limit=time_limit,
                bidirectional=bidirectional if name in TREE_PLANNERS else None)
    return data


PLAN = JobKind("plan", run_plan, PlanParams, check=check_plan,
               description="plan a scene's problem or task (workbench.plan)")
