"""One call from a problem to a checked path: plan, shortcut, re-validate.

Example::

    robot = Robot.load("kr16")
    space = ConfigurationSpace(robot)
    checker = CollisionChecker(robot, obstacles, padding=space.padding)
    result = solve(space, checker, Problem(start, goal), planner="rdt-connect", time_limit=1.0)
    print(result.status, result.path_length, result.to_dict())
"""

from __future__ import annotations

import dataclasses
import threading
import time
from itertools import pairwise

import numpy as np

from workbench import compiled
from workbench.collision import preparation as _collision_preparation  # noqa: F401 (declares its steps)
from workbench.collision.checker import CollisionChecker
from workbench.planning import catalog
from workbench.planning.local_planner import CheckedSegments, LocalPlanner
from workbench.planning.planners import GrowthObserver, make_planner
from workbench.planning.problem import PlanResult, Problem, Status, Termination, path_length
from workbench.planning.shortcut import ShortcutOptions, shortcut_path
from workbench.planning.space import ConfigurationSpace

KERNEL_STEPS = ("kinematics", "batch checks", "line checks", "shortcut")
"""The preparation steps (:mod:`workbench.compiled`) a plan needs: :func:`solve` runs them, if
this process has not, before its clock starts, so no plan's time includes compiling."""

PLANNER_LINES_KEPT = 4096
"""Lines found free while planning that the re-validation may skip: the latest ones (a tree
planner's path ends with the edges of its last join; a direct line is the first and only one)."""


def make_termination(time_limit: float | None = None, cancel: threading.Event | None = None,
                     extra: Termination | None = None) -> Termination:
    """Time limit, cancel event and any further condition, whichever comes first."""
    termination = Termination.never() if time_limit is None else Termination.time(time_limit)
    if cancel is not None:
        termination = termination | Termination.cancelled_by(cancel)
    if extra is not None:
        termination = termination | extra
    return termination


def solve(space: ConfigurationSpace, checker: CollisionChecker, problem: Problem, planner="rdt-connect", *,
          bidirectional: bool | None = None, time_limit: float | None = 1.0, seed: int | None = None,
          options=None, sampler="uniform", observer: GrowthObserver | None = None,
          cancel: threading.Event | None = None, termination: Termination | None = None,
          shortcut: bool = True, shortcut_options: ShortcutOptions | None = None) -> PlanResult:
    """Plan ``problem`` and return a path that is collision-free at the resolution.

    The planner (a name in :mod:`~workbench.planning.catalog` or a planner object, e.g. a PRM
    whose roadmap should be reused) validates start and goals (``INVALID_START`` /
    ``INVALID_GOAL``) and plans until it succeeds or ``time_limit``, ``cancel`` or
    ``termination`` stops it. A found path is shortcut within what is left of the time limit
    and then re-validated, densified at the resolution, before ``SUCCESS`` is reported; so are
    the paths to the other reached goals of a goal-set planner (``details["goals"]``, not
    shortcut). Lines that the planner's local planner or the shortcut found free as a whole, at
    the same resolution with the same checker, are the same points and are not checked twice
    (unless the checker's obstacles changed meanwhile).
    ``collision_checks`` counts every configuration checked during the call; the same call on
    the same world counts the same, whatever the checker served before (its line ledgers start
    afresh, see :meth:`CollisionChecker.reset_line_ledgers`).

    Parameters
    ----------
    bidirectional : for the RDT planners, overrides ``options.bidirectional``.
    seed : overrides ``problem.seed``.
    options, sampler, observer : passed to :func:`~workbench.planning.planners.make_planner`
        when ``planner`` is a name (options: an ``Options`` object or a mapping).
    """
    if time_limit is not None and not time_limit > 0:
        raise ValueError(f"time_limit must be a positive number of seconds (or None for no limit), got {time_limit}")
    compiled.prepare(KERNEL_STEPS)
    started = time.perf_counter()
    checks_before = checker.counter.configurations
    if hasattr(checker, "reset_line_ledgers"):
        checker.reset_line_ledgers()      # the same request counts the same checks, whatever came before
    if seed is not None:
        problem = dataclasses.replace(problem, seed=seed)
    if isinstance(planner, str):
        if bidirectional is not None and catalog.planner(planner).bidirectional:
            options = {**(options or {}), "bidirectional": bidirectional} if not dataclasses.is_dataclass(options) \
                else dataclasses.replace(options, bidirectional=bidirectional)
        planner = make_planner(planner, space, checker, options=options, sampler=sampler, observer=observer)
    stop = make_termination(time_limit, cancel, termination)
    checked, versions = CheckedSegments(limit=PLANNER_LINES_KEPT), _versions(checker)
    result = _solve_recording(planner, problem, stop, space, checker, checked)
    result.details["planner_time_s"] = result.planning_time_s
    if result.status is Status.SUCCESS:
        local_planner = LocalPlanner(space, checker)
        raw_length = result.path_length
        path = result.path
        if shortcut:
            remaining = None if time_limit is None else max(0.0, time_limit - (time.perf_counter() - started))
            path = shortcut_path(path, local_planner, make_termination(remaining, cancel), shortcut_options, checked)
        if _versions(checker) != versions:      # the world changed meanwhile: check everything again
            checked = CheckedSegments()
        if not _path_is_valid(problem, local_planner, path, checked):
            if path is not result.path and _path_is_valid(problem, local_planner, result.path):
                path = result.path
                result.details["shortcut_rejected"] = True
            else:
                result.status = Status.INVALID_PATH
                result.message = "the planned path failed re-validation at the resolution"
        returned = (result.goal_index, path) if result.status is Status.SUCCESS else None
        invalid_goals = _invalid_goal_paths(problem, local_planner, result.details.get("goals", []), returned,
                                            checked)
        if invalid_goals:
            result.status = Status.INVALID_PATH
            result.message = f"the paths to goals {invalid_goals} failed re-validation at the resolution"
        result.path = path
        result.path_length = path_length(space, path)
        result.details["raw_path_length"] = raw_length
        result.details["waypoints"] = len(path)
    result.planning_time_s = time.perf_counter() - started
    result.collision_checks = checker.counter.configurations - checks_before
    return result


def _solve_recording(planner, problem: Problem, termination: Termination, space: ConfigurationSpace,
                     checker: CollisionChecker, checked: CheckedSegments) -> PlanResult:
    """``planner.solve``, with the lines its local planner finds free as a whole added to
    ``checked`` (when that local planner checks this space with this checker)."""
    local_planner = getattr(planner, "local_planner", None)
    if not isinstance(local_planner, LocalPlanner) or local_planner.space is not space \
            or local_planner.checker is not checker:
        return planner.solve(problem, termination)
    previous, local_planner.free_lines = local_planner.free_lines, checked
    try:
        return planner.solve(problem, termination)
    finally:
        local_planner.free_lines = previous


def _versions(checker) -> tuple:
    """The checker's layer versions (they change when obstacles or voxels do)."""
    version = getattr(checker, "version", None)
    return () if version is None else tuple(version(layer) for layer in ("static", "movable", "voxels"))


def _invalid_goal_paths(problem: Problem, local_planner: LocalPlanner, goals: list[dict],
                        returned: tuple[int, np.ndarray] | None = None,
                        validated: CheckedSegments | None = None) -> list[int]:
    """The indices of a goal-set planner's goal paths (``details["goals"]``) that fail
    re-validation. The paths run through the same trees, so an edge they share (bit for bit
    the same end points) is checked once, for the first path that has it; so are the edges in
    ``validated`` on entry. ``returned``: the chosen goal and the path returned to it,
    re-validated already; that goal's entry takes it."""
    validated = validated if validated is not None else CheckedSegments()
    if returned is not None:
        for a, b in pairwise(returned[1]):
            validated.add(a, b)
    invalid = []
    for goal in goals:
        if returned is not None and goal["index"] == returned[0] and len(goal["path"]):
            goal["path"], goal["path_length"] = returned[1], path_length(local_planner.space, returned[1])
            continue
        path = np.atleast_2d(np.asarray(goal["path"], dtype=float))
        if not len(goal["path"]):
            continue
        if _path_is_valid(problem, local_planner, path, validated):
            for a, b in pairwise(path):
                validated.add(a, b)
        else:
            invalid.append(goal["index"])
    return invalid


def _path_is_valid(problem: Problem, local_planner: LocalPlanner, path: np.ndarray,
                   checked: CheckedSegments | None = None) -> bool:
    """Starts at the start, ends at a goal, collision-free at the resolution: every point of
    the densified path is checked, in one batch, except the points of segments in ``checked``
    (found free by this local planner already)."""
    if len(path) == 0:
        return False
    path = np.atleast_2d(np.asarray(path, dtype=float))
    starts_at_start = bool(np.all(np.abs(path[0] - problem.start) <= 1e-9))
    reaches_goal = bool(np.any(np.all(np.abs(problem.goals - path[-1]) <= 1e-9, axis=1)))
    if not (starts_at_start and reaches_goal):
        return False
    if checked is None:
        return local_planner.path_is_valid(path)
    space = local_planner.space
    pieces = [] if (path[0], path[0]) in checked else [path[:1]]      # the start, unless checked already
    pieces += [space.line(a, b) for a, b in pairwise(path) if (a, b) not in checked]
    return not pieces or local_planner.checker.first_invalid(np.concatenate(pieces)) < 0
