"""What one benchmark worker does, whatever runs it (this process, a process of the local pool,
or a Ray actor): build each scene's world once, warm it up, then plan one seeded run at a time.

A worker keeps its worlds in this module, so every run in that process reuses them.
"""

from __future__ import annotations

import gc
from typing import TYPE_CHECKING

from workbench.planning.problem import Status
from workbench.scenes.schema import Scene
from workbench.scenes.world import World, build_world

if TYPE_CHECKING:
    from workbench.bench.runs import PlannerChoice

WARMUP_TIME_LIMIT = 0.2  # seconds: one discarded run per scene and worker loads compiled code

_worlds: dict[str, World] = {}


def settle() -> None:
    """In a worker process, once loaded: what is loaded stays for the worker's life, so it is
    taken out of the collector's reach (``gc.freeze``); a full collection then walks only what
    the runs make (3 ms instead of about 100 ms of CPU inside a timed run). Never in a process
    that runs the calls itself (it would keep the caller's objects)."""
    gc.freeze()


def load_worlds(scenes: dict[str, Scene], warmup: PlannerChoice | None, time_limits: dict[str, float]) -> None:
    """Load every compiled kernel (the parent prepared them: this loads, never compiles), build
    each scene's world once, and plan each once (not recorded), so that nothing timed loads
    or compiles code."""
    import workbench

    workbench.prepare()
    _worlds.clear()
    _worlds.update({key: build_world(scene) for key, scene in scenes.items()})
    if warmup is not None:
        for key in scenes:
            _plan(key, warmup, seed=0, time_limit=min(WARMUP_TIME_LIMIT, time_limits[key]))


def clear_worlds() -> None:
    """Let the worlds go (runs made in the calling process should not keep them alive)."""
    _worlds.clear()


def _plan(key: str, choice: PlannerChoice, seed: int, time_limit: float):
    import workbench

    world = _worlds[key]
    return workbench.plan(world.scene, planner=choice.name, bidirectional=choice.bidirectional,
                          seed=seed, time_limit=time_limit, world=world)


def plan_run(key: str, choice: PlannerChoice, seed: int, time_limit: float) -> dict:
    """One run of the benchmark: the report's fields (``RUN_FIELDS`` of :mod:`workbench.bench.runs`)."""
    result = _plan(key, choice, seed, time_limit)
    return {"scene": key, "planner": choice.label, "seed": seed, "status": result.status.value,
            "solved": result.status is Status.SUCCESS, "time_s": float(result.planning_time_s),
            "planner_time_s": float(result.details.get("planner_time_s", result.planning_time_s)),
            "path_length": float(result.path_length) if result.status is Status.SUCCESS else 0.0,
            "collision_checks": int(result.collision_checks), "samples": int(result.samples),
            "iterations": int(result.iterations), "graph_vertices": int(result.graph_size)}


def compare_with_ompl(key: str, runs: int, time_limit: float, seed: int, plain_fcl: bool = False) -> dict:
    """:func:`workbench.bench.ompl.compare` on one scene's world (``plain_fcl``: RRTConnect also
    behind plain python-fcl)."""
    from workbench import problem_from_scene
    from workbench.bench.ompl import compare

    world = _worlds[key]
    return compare(world, problem_from_scene(world, seed=seed), runs=runs, time_limit=time_limit, seed=seed,
                   plain_fcl=("RRTConnect",) if plain_fcl else ())
