"""From a scene and a request's settings to a plan request: the one place scene settings are
resolved.

The library call :func:`workbench.plan`, the command ``workbench plan``, the benchmarks and the
server's ``plan`` job all go through :func:`resolve_plan_request` and then
:func:`run_plan_request` (or build planners with :func:`workbench.scenes.segments.planner_for`,
which calls the one factory :func:`workbench.planning.planners.make_planner`).

The request's own settings arrive as one validated :class:`~workbench.scenes.settings.PlanSettings`;
what is left to check needs the scene: :func:`check_plan_settings` names a planner option or
sampler parameter that the chosen planner or sampler (the request's or the scene's) does not
have, an unknown task or segment setting, without loading the robot or the geometry stack (a
server can call it when a job is submitted).

A scene's ``planner`` section gives the defaults; the settings replace single fields
(``options`` are merged over the scene's when the planner is the scene's, ``sampler_options``
likewise when the sampler is). A task with intermediate configurations (``via``)
becomes a chain of segments, start → via 1 → ... → goal, planned one after the other
(:mod:`workbench.scenes.segments`); ``use_via=False`` plans it undivided. Per-segment
settings come from ``extensions.task_segments.<task>``: a list with one mapping per segment
of ``planner``, ``sampler``, ``sampler_options``, ``active_joints``, ``options``,
``time_limit`` (each optional).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from functools import partial
from typing import TYPE_CHECKING

from workbench.planning import catalog
from workbench.planning.catalog import SamplerChoice, options_from_dict, sampler_choice
from workbench.planning.options import PlannerOptions
from workbench.scenes.schema import Scene, SceneError, check_planner_numbers
from workbench.scenes.settings import PlanSettings

if TYPE_CHECKING:
    from workbench.planning.planners.base import GrowthObserver
    from workbench.planning.problem import PlanResult, Problem
    from workbench.scenes.world import World

SEGMENT_KEYS = frozenset({"planner", "sampler", "sampler_options", "active_joints", "options", "time_limit"})
TASK_SEGMENTS = "task_segments"  # the scene extension with per-segment settings


@dataclass
class Segment:
    """One leg of a plan: its problem and the planner settings that apply to it."""

    name: str
    problem: Problem
    planner: str
    options: PlannerOptions
    sampler: SamplerChoice
    time_limit: float | None  # None: the rest of the request's time limit


@dataclass
class PlanRequest:
    """A resolved request: the world, the whole problem, the planner settings and the segments
    (one for an undivided problem)."""

    scene: Scene
    world: World
    problem: Problem
    planner: str
    options: PlannerOptions
    sampler: SamplerChoice
    time_limit: float
    seed: int
    task: str | None = None
    segments: list[Segment] = field(default_factory=list)

    @property
    def divided(self) -> bool:
        return len(self.segments) > 1


# ---------------------------------------------------------------------- checking (light)
def check_plan_settings(scene: Scene, settings: PlanSettings | None = None) -> None:
    """Reject what cannot be planned as asked, naming the setting: a planner option or sampler
    parameter the chosen planner or sampler does not have (or of the wrong kind), an unknown
    task, a bad per-segment setting. Loads neither the robot nor the geometry."""
    settings = settings or PlanSettings()
    section = scene.planner
    # the scene's own section: a scene made in code (model_copy) was never validated
    _named("planner.planner", catalog.check_planner_name, section.planner)
    _named("planner.options", lambda _: options_from_dict(section.planner, section.options), None)
    _named("planner.sampler", catalog.check_sampler_name, section.sampler)
    _named("planner.sampler_options", lambda _: sampler_choice(section.sampler, section.sampler_options), None)
    planner = settings.planner or section.planner
    _named("options", lambda _: _options(scene, planner, settings), None)
    _named("sampler_options", lambda _: sampler_of(scene, settings), None)
    if settings.task is not None:
        task = _task(scene, settings.task)
        for i, entry in enumerate(_segment_settings(scene, task.name, len(task.via) + 1)):
            where = f"extensions.{TASK_SEGMENTS}.{task.name}.{i}"
            seg_planner = settings.planner or entry.get("planner", section.planner)
            _named(f"{where}.planner", catalog.check_planner_name, seg_planner)
            _named(f"{where}.sampler", catalog.check_sampler_name, settings.sampler or entry.get("sampler", section.sampler))
            _named(f"{where}.options", partial(_options, scene, settings=settings, segment=entry), seg_planner)
            _named(f"{where}.sampler_options", lambda _, e=entry: sampler_of(scene, settings, e), None)
            check_planner_numbers(f"{where}.", time_limit=entry.get("time_limit"))
    elif scene.start is None:
        raise SceneError(f"scene {scene.name} has no start configuration (name a task?)")
    elif scene.goal is None and not scene.goal_set:
        raise SceneError(f"scene {scene.name} has neither goal nor goal_set")


def _named(where: str, check, value) -> None:
    """Run ``check(value)``; its ValueError becomes a SceneError naming ``where`` (a message that
    names a field inside it, ``sampler_options.per_axis: ...``, is placed under ``where``)."""
    try:
        check(value)
    except ValueError as error:
        message, field = str(error), where.rsplit(".", 1)[-1].rsplit(" ", 1)[-1]
        if message.startswith((f"{field}.", f"{field}:")):
            raise SceneError(where[:len(where) - len(field)] + message) from None
        raise SceneError(f"{where}: {message}") from None


def _options(scene: Scene, planner: str, settings: PlanSettings, segment: dict | None = None) -> PlannerOptions:
    """The planner's options: the scene's ``planner.options`` when ``planner`` is the scene's
    planner (they belong to it), a segment's options, the settings' on top, then
    ``bidirectional`` (the settings', else the scene's ``planner.bidirectional``)."""
    values = dict(scene.planner.options) if planner == scene.planner.planner else {}
    values.update((segment or {}).get("options", {}))
    values.update(settings.options or {})
    if catalog.planner(planner).bidirectional:
        if settings.bidirectional is not None:
            values["bidirectional"] = settings.bidirectional
        else:
            values.setdefault("bidirectional", scene.planner.bidirectional)
    return options_from_dict(planner, values)


def sampler_of(scene: Scene, settings: PlanSettings, segment: dict | None = None) -> SamplerChoice:
    """The sampler and its parameters, by the rule of :func:`_options` (a stored roadmap's sampler too): the scene's
    ``planner.sampler_options`` belong to the scene's sampler, a segment's to its sampler, the
    settings' on top."""
    segment = segment or {}
    name = settings.sampler or segment.get("sampler", scene.planner.sampler)
    values = dict(scene.planner.sampler_options) if name == scene.planner.sampler else {}
    if name == segment.get("sampler", scene.planner.sampler):
        values.update(segment.get("sampler_options", {}))
    values.update(settings.sampler_options or {})
    return sampler_choice(name, values)


def _task(scene: Scene, name: str):
    match = next((t for t in scene.tasks if t.name == name), None)
    if match is None:
        raise SceneError(f"scene {scene.name} has no task {name!r}; tasks: {[t.name for t in scene.tasks]}")
    return match


def _segment_settings(scene: Scene, task: str, count: int) -> list[dict]:
    table = scene.extensions.get(TASK_SEGMENTS, {})
    if not isinstance(table, dict):
        raise SceneError(f"extensions.{TASK_SEGMENTS} must map task names to lists of segment settings")
    unknown_tasks = sorted(set(table) - {t.name for t in scene.tasks})
    if unknown_tasks:
        raise SceneError(f"extensions.{TASK_SEGMENTS}: no task(s) {unknown_tasks} in scene {scene.name}")
    entries = table.get(task)
    if entries is None:
        return [{} for _ in range(count)]
    if not isinstance(entries, list) or len(entries) != count or not all(isinstance(e, dict) for e in entries):
        raise SceneError(f"extensions.{TASK_SEGMENTS}.{task}: give a list of {count} mappings, one per segment")
    for i, entry in enumerate(entries):
        unknown = sorted(set(entry) - SEGMENT_KEYS)
        if unknown:
            raise SceneError(f"extensions.{TASK_SEGMENTS}.{task}.{i}: unknown setting(s) {unknown}; "
                             f"known: {sorted(SEGMENT_KEYS)}")
    return entries


# ---------------------------------------------------------------------- resolving
def resolve_plan_request(scene: Scene, settings: PlanSettings | None = None,
                         world: World | None = None) -> PlanRequest:
    """The plan request for ``scene`` with ``settings``: builds the world unless one is given
    (``settings.resolution`` then must match it), resolves the problem (the scene's, or the
    task's) and the segments. Raises :class:`SceneError` naming a bad setting."""
    from workbench.scenes.world import warm_world

    settings = settings or PlanSettings()
    check_plan_settings(scene, settings)
    if settings.resolution is not None:
        if world is None:
            scene = scene.model_copy(update={"planner": scene.planner.model_copy(
                update={"resolution": float(settings.resolution)})})
        elif abs(world.space.resolution - settings.resolution) > 1e-12:
            raise SceneError(f"resolution {settings.resolution:g} differs from the given world's "
                             f"{world.space.resolution:g}")
    world = world or warm_world(scene)
    section = scene.planner
    planner = settings.planner or section.planner
    sampler = sampler_of(scene, settings)
    options = _options(scene, planner, settings)
    seed = section.seed if settings.seed is None else int(settings.seed)
    time_limit = float(section.time_limit if settings.time_limit is None else settings.time_limit)
    problem = scene_problem(world, settings.task, seed)
    request = PlanRequest(scene, world, problem, planner, options, sampler, time_limit, seed, settings.task)
    if settings.task is not None and settings.use_via:
        request.segments = _task_segments(request, settings)
    if not request.segments:
        request.segments = [Segment(settings.task or scene.name, problem, planner, options, sampler, None)]
    for i, segment in enumerate(request.segments):
        where = "sampler_options" if len(request.segments) == 1 else f"segment {segment.name}: sampler_options"
        _named(where, lambda _, s=segment: s.sampler.parameters.check_dimensions(len(s.problem.active_joints)), None)
    return request


def scene_problem(world: World, task: str | None = None, seed: int | None = None) -> Problem:
    """The scene's planning problem (start to goal or goal set), or a named task's (start to
    goal, undivided), for ``world``."""
    from workbench.planning.problem import Problem

    scene = world.scene
    seed = scene.planner.seed if seed is None else seed
    if task is not None:
        spec = _task(scene, task)
        start = world.configuration(spec.start, f"tasks.{task}.start")
        goal = world.configuration(spec.goal, f"tasks.{task}.goal")
        return Problem(start, goal=goal, active_joints=world.active_indices(spec.active_joints), seed=seed)
    if scene.start is None:
        raise SceneError(f"scene {scene.name} has no start configuration")
    start = world.configuration(scene.start, "start")
    active = world.active_indices()
    if scene.goal_set:
        goals = [world.configuration(g, f"goal_set.{i}") for i, g in enumerate(scene.goal_set)]
        return Problem(start, goal_set=goals, active_joints=active, seed=seed)
    if scene.goal is None:
        raise SceneError(f"scene {scene.name} has neither goal nor goal_set")
    return Problem(start, goal=world.configuration(scene.goal, "goal"), active_joints=active, seed=seed)


def _task_segments(request: PlanRequest, settings: PlanSettings) -> list[Segment]:
    """start → via 1 → ... → goal, each leg with the scene's per-segment settings."""
    from workbench.planning.problem import Problem

    scene, world = request.scene, request.world
    spec = _task(scene, request.task)
    if not spec.via:
        return []
    points = [request.problem.start]
    points += [world.configuration(v, f"tasks.{spec.name}.via.{i}") for i, v in enumerate(spec.via)]
    points.append(request.problem.goal)
    names = ["start"] + [f"via {i + 1}" for i in range(len(spec.via))] + ["goal"]
    segments = []
    for i, entry in enumerate(_segment_settings(scene, spec.name, len(points) - 1)):
        planner = settings.planner or entry.get("planner", request.planner)
        active = entry.get("active_joints", spec.active_joints)
        problem = Problem(points[i], goal=points[i + 1], active_joints=world.active_indices(active),
                          seed=request.seed + i)
        segments.append(Segment(f"{names[i]} → {names[i + 1]}", problem, planner,
                                _options(scene, planner, settings, entry), sampler_of(scene, settings, entry),
                                entry.get("time_limit")))
    return segments


# ---------------------------------------------------------------------- running
def run_plan_request(request: PlanRequest, cancel: threading.Event | None = None,
                     observer: GrowthObserver | None = None, shortcut: bool = True) -> PlanResult:
    """Plan a resolved request: one ``solve`` for an undivided problem, the chain of segments
    otherwise (:func:`workbench.scenes.segments.plan_segments`). The result's path is
    collision-free at the resolution (re-validated)."""
    from workbench.planning.solve import solve
    from workbench.scenes.segments import plan_segments, planner_for

    if request.divided:
        result = plan_segments(request, cancel=cancel, observer=observer, shortcut=shortcut)
    else:
        segment = request.segments[0]
        planner = planner_for(segment, request.world, observer)
        result = solve(request.world.space, request.world.checker, segment.problem, planner,
                       time_limit=request.time_limit, cancel=cancel, shortcut=shortcut)
    result.joint_names = list(request.world.robot.joint_names)
    result.details.setdefault("sampler", request.sampler.name)
    if request.sampler.options:
        result.details.setdefault("sampler_options", request.sampler.options)
    if request.task is not None:
        result.details["task"] = request.task
    return result


__all__ = [
    "PlanRequest",
    "PlanSettings",
    "Segment",
    "check_plan_settings",
    "resolve_plan_request",
    "run_plan_request",
    "sampler_of",
    "scene_problem",
]
