"""The exploration loop (configuration-space exploration with a hand-eye robot).

Per iteration: the planning world follows the map; ``candidates`` view points are generated
by the chosen method (M0-M3); MPV or MER scores them; the ``visits`` best are visited in
order of score, each along a path planned in the map of that moment (a candidate that has
become unreachable is passed over); the sensor scans at each and the map is updated.
Progress is the known fraction of C: the share of a fixed random sample of configurations
(``known_samples``, drawn once per run) whose whole body lies in known space
(:mod:`workbench.exploration.mapped_world`). With the ideal update no voxel becomes unknown
again, so the fraction never decreases.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from workbench.exploration.budgets import BudgetError, check_density
from workbench.exploration.mapped_world import METHODS, MappedWorld
from workbench.exploration.nbv import DEFAULT_DENSITY, SCORES, score_candidates, scoring_sensor
from workbench.exploration.sensors import Sensor, hidden_obstacles
from workbench.exploration.viewpoints import generate_candidates
from workbench.exploration.voxels import DEFAULT_VOXEL_SIZE, OCCUPIED, LogOddsModel, scene_map
from workbench.planning.problem import Problem, Status, Termination
from workbench.planning.solve import solve


@dataclass
class ExploreOptions:
    method: str = "M0"
    iterations: int = 5
    candidates: int = 200
    visits: int = 10
    score: str = "mer"
    density: float = DEFAULT_DENSITY          # MER's Poisson density, per cubic metre
    limit: float = math.inf                   # M1-M3 distance limit, metric units
    known_samples: int = 5000
    entropy_samples: int = 300                # C-space sample of the MER density
    scoring_beams: tuple[int, int] | None = (16, 12)
    planner: str = "rdt-connect"
    plan_iterations: int = 20_000             # per visit; an iteration budget keeps runs deterministic under load
    voxel_size: float = DEFAULT_VOXEL_SIZE
    log_odds: bool = False
    seed: int = 0
    sensor: Sensor = field(default_factory=Sensor)

    def __post_init__(self) -> None:
        """Refuse unknown methods and options that ask for unbounded work
        (:mod:`workbench.exploration.budgets`) or make the scores meaningless."""
        if self.method not in METHODS:
            raise ValueError(f"unknown view-point method {self.method!r}; known: {list(METHODS)}")
        if self.score not in SCORES:
            raise ValueError(f"unknown view score {self.score!r}; known: {list(SCORES)}")
        for name in ("iterations", "candidates", "visits", "known_samples", "entropy_samples", "plan_iterations"):
            if getattr(self, name) < (0 if name == "iterations" else 1):
                raise ValueError(f"{name} must be a positive count, got {getattr(self, name)}")
        for name, high in (("iterations", 100), ("candidates", 10_000), ("visits", 1000)):
            if getattr(self, name) > high:
                raise BudgetError(f"{name}: {getattr(self, name)!r} is more than {high:,}")
        check_density(self.density, "density")
        if not (math.isfinite(self.voxel_size) and 0.01 <= self.voxel_size <= 1.0):
            raise BudgetError(f"voxel_size: {self.voxel_size!r} is not a length in [0.01, 1] m")
        if not self.limit > 0:  # NaN fails too; infinity means no limit
            raise BudgetError(f"limit: {self.limit!r} is not a positive distance (or none)")

    def to_dict(self) -> dict:
        data = asdict(self)
        data["limit"] = None if math.isinf(self.limit) else self.limit
        data["sensor"] = self.sensor.to_dict()
        return data


@dataclass
class Motion:
    """One visit: the planned path (in the map of its time) and what the scan there found."""

    iteration: int
    target: np.ndarray
    path: np.ndarray
    status: str
    planning_time_s: float
    changed_voxels: int
    planning_states: np.ndarray | None = None   # the map the path was planned in (kept on request)


@dataclass
class IterationReport:
    iteration: int
    known_fraction: float
    known_volume_m3: float
    occupied_voxels: int
    candidates: int = 0
    candidate_samples: int = 0
    visited: int = 0
    time_s: float = 0.0
    candidate_time_s: float = 0.0
    scoring_time_s: float = 0.0
    motion_time_s: float = 0.0
    sensing_time_s: float = 0.0
    best_score: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class ExplorationResult:
    scene: str
    options: ExploreOptions
    iterations: list[IterationReport]
    motions: list[Motion]
    mapped: MappedWorld
    time_s: float = 0.0

    def to_dict(self, include_paths: bool = False) -> dict:
        data = {"scene": self.scene, "options": self.options.to_dict(), "time_s": self.time_s,
                "iterations": [r.to_dict() for r in self.iterations], "map": self.mapped.grid.summary()}
        if include_paths:
            data["motions"] = [{"iteration": m.iteration, "status": m.status, "path": m.path.tolist(),
                                "changed_voxels": m.changed_voxels} for m in self.motions]
        return data


ExploreObserver = Callable[[dict], None]


def prepare(world, options: ExploreOptions) -> MappedWorld:
    """The scene's map (regions, static voxels, the robot's start volume cleared) and the
    planning worlds over it; the sensor senses known and hidden obstacles."""
    scene = world.scene
    if "exploration" not in scene.extensions:
        raise ValueError(f"scene {scene.name} has no exploration region (extensions.exploration): "
                         "explore an exploration cell such as kr16_explore_open")
    known, hidden = world.checker.obstacles(), hidden_obstacles(world)
    grid = scene_map(scene, known, hidden, options.voxel_size, LogOddsModel() if options.log_odds else None)
    mapped = MappedWorld(world, grid, known + hidden, options.sensor, methods=(options.method,))
    if not mapped.checker(options.method).is_valid(mapped.start):
        raise ValueError(f"exploration of {scene.name}: the start configuration is not free in the map "
                         f"({options.method} rules)")
    return mapped


def known_sample(world, count: int, seed: int) -> np.ndarray:
    """The fixed random configurations (over the active joints) that measure known C."""
    rng = np.random.default_rng(seed)
    active = world.active_indices()
    start = world.configuration(world.scene.start if world.scene.start is not None else "home", "start")
    Q = np.repeat(start[None, :], count, axis=0)
    Q[:, active] = rng.uniform(world.space.lower[active], world.space.upper[active], (count, len(active)))
    return Q


def explore(world, options: ExploreOptions | None = None, observer: ExploreObserver | None = None,
            cancel: threading.Event | None = None, keep_maps: bool = False) -> ExplorationResult:
    """Run the exploration loop on ``world`` (a scene with an exploration region and hidden
    obstacles). ``observer`` gets events: ``map`` (the initial grid, once), ``iteration`` (the
    report), ``candidates`` (their configurations and scores) and ``visit`` (path, changed
    voxel indices and their new states). ``keep_maps``
    stores the planning map of every motion (for independent checks)."""
    options = options or ExploreOptions()
    started = time.perf_counter()
    mapped = prepare(world, options)
    rng = np.random.default_rng(options.seed)
    probe = known_sample(world, options.known_samples, options.seed + 1)
    entropy_probe = probe[: options.entropy_samples]
    scorer = scoring_sensor(options.sensor, options.scoring_beams)
    checker = mapped.checker(options.method)
    active = world.active_indices()
    emit = observer or (lambda event: None)

    def report(iteration: int) -> IterationReport:
        grid = mapped.grid
        return IterationReport(iteration, float(mapped.is_known(probe).mean()), grid.known_volume(),
                               int(np.count_nonzero(grid.states[~grid.static] == OCCUPIED)))

    emit({"type": "map", "grid": mapped.grid})
    reports = [report(0)]
    emit({"type": "iteration", "data": reports[0].to_dict()})
    motions: list[Motion] = []
    current = mapped.start.copy()
    for iteration in range(1, options.iterations + 1):
        if cancel is not None and cancel.is_set():
            break
        began = time.perf_counter()
        candidates = generate_candidates(mapped, options.method, options.candidates, current, rng, options.limit,
                                         cancel=cancel)
        scoring_began = time.perf_counter()
        Q = np.array([c.configuration for c in candidates.candidates]).reshape(-1, world.robot.dof)
        scores = score_candidates(mapped, Q, options.score, scorer, entropy_probe, options.density) if len(Q) else Q[:, 0]
        scoring_time = time.perf_counter() - scoring_began
        emit({"type": "candidates", "data": {"iteration": iteration, "configurations": Q.tolist(),
                                             "scores": scores.tolist()}})
        motion_time = sensing_time = 0.0
        visited = 0
        for index in np.argsort(-scores, kind="stable")[: options.visits]:
            if cancel is not None and cancel.is_set():
                break
            target = Q[index]
            plan_began = time.perf_counter()
            states = mapped.grid.planning_states() if keep_maps else None
            result = solve(world.space, checker, Problem(current, target, active_joints=active,
                                                         seed=options.seed + 1000 * iteration + int(index)),
                           options.planner, time_limit=None, cancel=cancel,
                           termination=Termination.iterations(options.plan_iterations))
            motion_time += time.perf_counter() - plan_began
            if result.status is not Status.SUCCESS:
                motions.append(Motion(iteration, target, np.empty((0, len(current))), str(result.status),
                                      result.planning_time_s, 0, states))
                continue
            if mapped.touches_truth(result.path):
                motions.append(Motion(iteration, target, result.path, "contact", result.planning_time_s, 0, states))
                continue
            sense_began = time.perf_counter()
            changed = mapped.sense(target)
            sensing_time += time.perf_counter() - sense_began
            motions.append(Motion(iteration, target, result.path, "success", result.planning_time_s, len(changed),
                                  states))
            emit({"type": "visit", "data": {"iteration": iteration, "path": result.path.tolist(),
                                            "changed": changed.tolist(),
                                            "states": mapped.grid.states.reshape(-1)[changed].tolist()}})
            current = target
            visited += 1
        entry = report(iteration)
        entry.candidates, entry.candidate_samples = len(candidates.candidates), candidates.samples
        entry.visited, entry.time_s = visited, time.perf_counter() - began
        entry.candidate_time_s, entry.scoring_time_s = candidates.time_s, scoring_time
        entry.motion_time_s, entry.sensing_time_s = motion_time, sensing_time
        entry.best_score = float(scores.max()) if len(scores) else 0.0
        reports.append(entry)
        emit({"type": "iteration", "data": entry.to_dict()})
    return ExplorationResult(world.scene.name, options, reports, motions, mapped, time.perf_counter() - started)
