"""Side-by-side timing against OMPL's RRTConnect and PRM on the workbench's own problems.

OMPL is an optional dependency (``pip install "planning-workbench[ompl]"``); it is imported
only when a comparison runs.

How the comparison is made fair
-------------------------------
* **Same validity test.** OMPL's state-validity callback is the workbench's
  ``world.checker.is_valid`` (same robot model, padded obstacles, self-collision matrix), so
  every collision check OMPL makes is counted by ``checker.counter`` like ours. On request
  (``plain_fcl``) an OMPL planner also runs behind plain python-fcl, the
  :class:`~workbench.collision.reference.ReferenceChecker` of the same world (no filters: what
  a user without this checker would have); those runs are named ``ompl:<planner>+plain-fcl``.
* **Same space.** OMPL plans over the problem's active joints only, inside the same joint
  limits; the inactive joints keep the start's values, as in our planners.
* **Same checking density.** OMPL measures L2 distance and checks motions every
  ``fraction * maximum extent``; we check every ``resolution`` metric units of the weighted
  L1 metric. OMPL therefore plans in scaled coordinates ``x_i = w_i q_i`` (``w``: our joint
  weights in metric units per joint unit), where its L2 distance is the weighted L2 distance.
  Two motion-checking modes:

  - ``"matched"`` (default, and what every comparison of the product uses): a motion
    validator (Python) that checks exactly our points: ``ceil(weighted L1 / resolution)`` of
    them, in our bisection order (end point first), one ``is_valid`` call each on the
    configuration. OMPL's motion checks are then at our resolution, neither denser nor
    coarser. Measured with a check that does nothing, the validator costs 1.8 us a point,
    less than the 3.3 us OMPL's own validator pays to hand each state to the callback as a
    configuration; both are small next to ``is_valid`` itself. Every result states the resolution
    (:func:`motion_check_statement`).
  - ``"discrete"``: OMPL's own ``DiscreteMotionValidator`` with a longest valid segment of
    ``resolution / sqrt(k)`` (k active joints). Because the weighted L1 length of a motion is
    at most ``sqrt(k)`` times its weighted L2 length, OMPL then checks every motion at least as
    densely as we do (measured on random motions: 1.3x as many checks on average for the KR16,
    k = 6; 1.4x for the LWR, k = 7): a handicap for OMPL, kept to show its size.

* **Same termination and measurement.** The same time limit; time is OMPL's own
  ``getLastPlanComputationTime`` (set-up excluded), ours ``PlanResult.planning_time_s``
  (endpoint checks included). Neither side simplifies its path. Runs are interleaved (ours,
  RRTConnect, PRM for each seed) so drifts in machine load hit all planners alike.

What remains different
----------------------
* Our planners check a whole line with one batched call into the compiled checker; OMPL pays
  a Python callback per configuration (measured and reported as
  ``checker_us_per_call`` vs ``checker_us_per_batched_config``). A native C++ checker
  would make OMPL faster; this compares planners *behind this workbench's checker*.
  ``check_ratio`` (median collision checks / ours) compares the planners' work without it.
* OMPL's RRTConnect extends by at most its range (default 0.2 x maximum extent) per step and
  repeats steps to connect; our RDT-connect goes to the farthest free point in one line
  check. OMPL uses its own nearest-neighbour structure (GNAT) under L2; we use weighted L1.
* OMPL's PRM grows its roadmap until a solution appears (two threads: one grows, one checks
  for a solution); the roadmap is rebuilt from scratch for every run.
* OMPL's random generator can be seeded only once per process (``RNG.setSeed``): OMPL runs are
  reproducible as a sequence within one process, not one by one.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable

import numpy as np

from workbench.planning.local_planner import bisection_order
from workbench.planning.problem import Problem, Termination, path_length

OMPL_PLANNERS = ("RRTConnect", "PRM")
PLAIN_FCL = "+plain-fcl"    # suffix of the runs behind plain python-fcl
MOTION_CHECKS = ("matched", "discrete")
FAIR_MOTION_CHECK = "matched"
REFERENCE = "rdt-connect:bi"
WARMUP_TIME_LIMIT = 0.2  # seconds

_STATUS = {"Timeout": "timeout", "Approximate solution": "timeout", "Invalid start": "invalid_start",
           "Invalid goal": "invalid_goal", "Abort": "cancelled"}  # OMPL's status -> ours (unsolved runs)
_seeded = False


def run_name(planner: str, plain_fcl: bool = False) -> str:
    """The name of an OMPL planner's runs: ``ompl:<planner>``, plus ``+plain-fcl`` behind plain fcl."""
    return f"ompl:{planner}{PLAIN_FCL if plain_fcl else ''}"


class OmplMissingError(ImportError):
    """OMPL's Python bindings are not installed."""


def require_ompl():
    """The ``ompl.base``, ``ompl.geometric`` and ``ompl.util`` modules, or a clear error."""
    try:
        from ompl import base, geometric, util
    except ImportError as error:
        raise OmplMissingError(
            "the OMPL comparison needs OMPL's Python bindings: "
            "pip install 'planning-workbench[ompl]' (or pip install 'ompl>=2.0')") from error
    return base, geometric, util


class OmplSetup:
    """One problem of a world expressed for OMPL: scaled active-joint space, validity callback
    and motion checking (see the module docstring). ``solve`` builds a fresh OMPL
    ``SimpleSetup`` per run, so runs share no roadmap or tree."""

    def __init__(self, world, problem: Problem, motion_check: str = FAIR_MOTION_CHECK):
        if motion_check not in MOTION_CHECKS:
            raise ValueError(f"motion_check must be one of {MOTION_CHECKS}, got {motion_check!r}")
        self.ob, self.og, self.ou = require_ompl()
        self.ou.setLogLevel(self.ou.LOG_WARN)
        self.world = world
        self.problem = problem
        self.motion_check = motion_check
        self.active = problem.active_joints
        weights = world.space.unit_weights[self.active]
        # a joint that moves nothing keeps unit scale so that OMPL still samples it
        self.scale = np.where(weights > 0, weights, 1.0)
        self.dimension = len(self.active)
        self.resolution = world.space.resolution
        self.longest_segment = self.resolution / math.sqrt(self.dimension)
        self._template = problem.start.copy()
        self._reference = None          # the plain python-fcl checker, made on first use
        self.plain_checks = 0           # configurations it has checked

    # -- conversions between OMPL states (scaled active joints) and configurations
    def configuration(self, state) -> np.ndarray:
        q = self._template.copy()
        q[self.active] = [state[i] for i in range(self.dimension)]
        q[self.active] /= self.scale
        return q

    def _state(self, space, q: np.ndarray):
        state = space.allocState()
        for i, value in enumerate(q[self.active] * self.scale):
            state[i] = float(value)
        return state

    def _space(self):
        ob = self.ob
        space = ob.RealVectorStateSpace(self.dimension)
        bounds = ob.RealVectorBounds(self.dimension)
        lower = self.world.space.lower[self.active] * self.scale
        upper = self.world.space.upper[self.active] * self.scale
        for i in range(self.dimension):
            bounds.setLow(i, float(lower[i]))
            bounds.setHigh(i, float(upper[i]))
        space.setBounds(bounds)
        return space

    def _validity(self, check: Callable[[np.ndarray], bool] | None = None) -> Callable:
        """OMPL's state-validity callback: the state as a configuration, tested by ``check``
        (default: the workbench's checker)."""
        check = check or self.world.checker.is_valid
        template, active, scale, dimension = self._template, self.active, self.scale, self.dimension

        def is_valid(state) -> bool:
            q = template.copy()
            q[active] = [state[i] for i in range(dimension)]
            q[active] /= scale
            return check(q)

        return is_valid

    def _plain_check(self) -> Callable[[np.ndarray], bool]:
        """Plain python-fcl's test of a configuration, counting into ``plain_checks``."""
        if self._reference is None:
            from workbench.collision.reference import ReferenceChecker

            self._reference = ReferenceChecker(self.world.checker)
        reference = self._reference

        def check(q: np.ndarray) -> bool:
            self.plain_checks += 1
            return reference.is_valid(q)

        return check

    def _matched_validator(self, si, check: Callable[[np.ndarray], bool]):
        """Checks exactly our points of a motion (count and order), one ``check`` call each on
        the configuration itself (no OMPL state is made per point)."""
        resolution, configuration = self.resolution, self.configuration
        distance = self.world.space.distance

        class MatchedMotionValidator(self.ob.MotionValidator):
            def checkMotion(self, a, b) -> bool:
                qa, qb = configuration(a), configuration(b)
                n = max(1, math.ceil(distance(qa, qb) / resolution - 1e-9))
                step = qb - qa
                return all(check(qa + (index + 1) / n * step) for index in bisection_order(n))

        return MatchedMotionValidator(si)

    def simple_setup(self, check: Callable[[np.ndarray], bool] | None = None) -> tuple:
        """An OMPL ``SimpleSetup`` with space, validity callback, motion checking, start and
        goal, but no planner yet; ``check`` (a test of a configuration) replaces our checker,
        e.g. to count calls or to check with plain fcl. Returns ``(setup, space, validator)``;
        keep ``validator`` (the matched motion validator or ``None``) alive while the setup is
        in use."""
        ob, og = self.ob, self.og
        space = self._space()
        setup = og.SimpleSetup(space)
        check = check or self.world.checker.is_valid
        setup.setStateValidityChecker(self._validity(check))
        si = setup.getSpaceInformation()
        si.setStateValidityCheckingResolution(self.longest_segment / space.getMaximumExtent())
        validator = None
        if self.motion_check == "matched":
            validator = self._matched_validator(si, check)
            si.setMotionValidator(validator)
        start = self._state(space, self.problem.start)
        if len(self.problem.goals) == 1:
            setup.setStartAndGoalStates(start, self._state(space, self.problem.goals[0]))
        else:
            setup.setStartState(start)
            goal = ob.GoalStates(si)
            for q in self.problem.goals:
                goal.addState(self._state(space, q))
            setup.setGoal(goal)
        return setup, space, validator

    def solve(self, planner: str, time_limit: float, plain_fcl: bool = False, keep_path: bool = False) -> dict:
        """One OMPL run: a record with the same fields as a benchmark run. With ``plain_fcl``
        the states are checked by plain python-fcl instead of the workbench's checker; with
        ``keep_path`` the record holds the path too (``"path"``: (K, dof), empty without one)."""
        if planner not in OMPL_PLANNERS:
            raise ValueError(f"unknown OMPL planner {planner!r}; known: {OMPL_PLANNERS}")
        # the validator stays referenced until we return
        setup, _, _validator = self.simple_setup(self._plain_check() if plain_fcl else None)
        si = setup.getSpaceInformation()
        setup.setPlanner(getattr(self.og, planner)(si))
        setup.setup()
        counter = self.world.checker.counter
        checks_made = (lambda: self.plain_checks) if plain_fcl else (lambda: counter.configurations)
        checks_before = checks_made()
        status = setup.solve(float(time_limit))
        elapsed = setup.getLastPlanComputationTime()
        checks = checks_made() - checks_before
        solved = bool(setup.haveExactSolutionPath())
        length = 0.0
        path = np.empty((0, len(self._template)))
        if solved:
            solution = setup.getSolutionPath()
            path = np.array([self.configuration(solution.getState(i)) for i in range(solution.getStateCount())])
            length = path_length(self.world.space, path)
        record = {
            "planner": run_name(planner, plain_fcl), "status": "success" if solved else _STATUS.get(status.asString(), "no_path"),
            "ompl_status": status.asString(), "solved": solved, "time_s": float(elapsed),
            "path_length": float(length), "collision_checks": int(checks), "samples": 0,
            "iterations": 0, "graph_vertices": 0,
        }
        if keep_path:
            record["path"] = path
        return record


def motion_check_statement(motion_check: str, resolution: float, longest_segment: float | None = None) -> str:
    """How OMPL checks motions, in words, with the resolutions (for every printed comparison)."""
    if motion_check == "matched":
        return (f"OMPL checks each motion at exactly our points, every {resolution:g} metric units "
                "(weighted L1): the same resolution as ours")
    return (f"OMPL's discrete motion validator, every {longest_segment:g} metric units (weighted L2; ours: "
            f"{resolution:g} weighted L1): denser than ours")


def seed_ompl(seed: int) -> None:
    """Seed OMPL's random generator with ``seed + 1`` (OMPL rejects 0), once per process: OMPL
    allows one seed per process, so OMPL runs are reproducible as a sequence, not one by one."""
    global _seeded
    if not _seeded:
        _, _, util = require_ompl()
        util.RNG.setSeed(int(seed) + 1)
        _seeded = True


def _reference_run(world, problem: Problem, time_limit: float) -> dict:
    """Our RDT-connect, bidirectional, with the scene's RDT-connect options (step size, join
    rule) when it names that planner, without shortcutting (OMPL's side is not simplified either)."""
    from workbench.planning.planners import make_planner

    settings = getattr(getattr(world, "scene", None), "planner", None)
    options = dict(settings.options) if settings is not None and settings.planner == "rdt-connect" else {}
    planner = make_planner("rdt-connect", world.space, world.checker, options={**options, "bidirectional": True})
    result = planner.solve(problem, Termination.time(time_limit))
    return {
        "planner": REFERENCE, "status": result.status.value, "solved": result.solved,
        "time_s": float(result.planning_time_s), "path_length": float(result.path_length),
        "collision_checks": int(result.collision_checks), "samples": int(result.samples),
        "iterations": int(result.iterations), "graph_vertices": int(result.graph_size),
    }


def checker_call_costs(world, problem: Problem, count: int = 2000, seed: int = 0) -> tuple[float, float]:
    """Microseconds per ``is_valid`` call and per configuration of one batched call, on random
    configurations of the problem's active joints."""
    rng = np.random.default_rng(seed)
    active = problem.active_joints
    Q = np.repeat(problem.start[None, :], count, axis=0)
    Q[:, active] = rng.uniform(world.space.lower[active], world.space.upper[active], (count, len(active)))
    checker = world.checker
    before = checker.counter.configurations
    started = time.perf_counter()
    for q in Q:
        checker.is_valid(q)
    per_call = (time.perf_counter() - started) / count * 1e6
    started = time.perf_counter()
    checker.is_valid_batch(Q)
    per_batched = (time.perf_counter() - started) / count * 1e6
    checker.counter.configurations = before
    return per_call, per_batched


def _ratio(value: float | None, reference: float | None) -> float | None:
    return value / reference if value is not None and reference else None


def compare(world, problem: Problem, runs: int = 10, time_limit: float = 5.0, seed: int = 0,
            planners: tuple[str, ...] = OMPL_PLANNERS, motion_check: str = FAIR_MOTION_CHECK,
            plain_fcl: tuple[str, ...] = ()) -> dict:
    """Solve ``problem`` ``runs`` times with our RDT-connect (bidirectional) and each OMPL
    planner, and each planner of ``plain_fcl`` once more behind plain python-fcl; per planner
    the success rate, medians of time, collision checks and path length,
    ``time_ratio`` = its median time / ours (above 1: ours is faster) and ``check_ratio`` =
    its median collision checks / ours (the planners' work, free of the callback overhead).
    Our runs use seeds ``seed, seed + 1, ...``; OMPL's random generator is seeded once per
    process (with ``seed + 1``). ``runs`` holds every run's record."""
    unknown = sorted(set(plain_fcl) - set(OMPL_PLANNERS))
    if unknown:
        raise ValueError(f"unknown OMPL planner(s) {unknown} for plain fcl; known: {OMPL_PLANNERS}")
    setup = OmplSetup(world, problem, motion_check)
    seed_ompl(seed)
    # one unrecorded run each loads compiled code and OMPL's planners before timing starts
    warmup = min(WARMUP_TIME_LIMIT, time_limit)
    _reference_run(world, problem, warmup)
    sides = [(planner, False) for planner in planners] + [(planner, True) for planner in plain_fcl]
    for planner, plain in sides:
        setup.solve(planner, warmup, plain)
    records: list[dict] = []
    for run in range(runs):
        run_problem = Problem(problem.start, problem.goal, problem.goal_set, problem.active_joints, seed + run)
        records.append({**_reference_run(world, run_problem, time_limit), "seed": seed + run})
        for planner, plain in sides:
            records.append({**setup.solve(planner, time_limit, plain), "seed": seed + run})
    per_call, per_batched = checker_call_costs(world, problem)
    summary = {}
    for name in [REFERENCE] + [run_name(p, plain) for p, plain in sides]:
        mine = [r for r in records if r["planner"] == name]
        solved = [r for r in mine if r["solved"]]
        summary[name] = {
            "runs": len(mine),
            "success_rate": len(solved) / len(mine) if mine else 0.0,
            "median_time_s": statistics.median(r["time_s"] for r in mine) if mine else None,
            "median_collision_checks": statistics.median(r["collision_checks"] for r in mine) if mine else None,
            "median_path_length": statistics.median(r["path_length"] for r in solved) if solved else None,
        }
    reference = summary[REFERENCE]
    for entry in summary.values():
        entry["time_ratio"] = _ratio(entry["median_time_s"], reference["median_time_s"])
        entry["check_ratio"] = _ratio(entry["median_collision_checks"], reference["median_collision_checks"])
    return {
        "reference": REFERENCE,
        "runs_per_planner": runs,
        "time_limit_s": float(time_limit),
        "seed": int(seed),
        "motion_check": motion_check,
        "active_joints": len(problem.active_joints),
        "resolution": float(world.space.resolution),
        "ompl_longest_valid_segment": float(setup.longest_segment),
        "motion_check_statement": motion_check_statement(motion_check, world.space.resolution, setup.longest_segment),
        "checker_us_per_call": per_call,
        "checker_us_per_batched_config": per_batched,
        "planners": summary,
        "runs": records,
    }


def main(argv: list[str] | None = None) -> int:
    """``python -m workbench.bench.ompl SCENE [--runs N] [--time-limit S] [--motion-check M]``"""
    import argparse
    import json

    from workbench import load_scene, problem_from_scene
    from workbench.scenes.world import build_world

    parser = argparse.ArgumentParser(prog="python -m workbench.bench.ompl", description=main.__doc__)
    parser.add_argument("scene", help="scene name or file")
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--time-limit", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--motion-check", choices=MOTION_CHECKS, default=FAIR_MOTION_CHECK)
    parser.add_argument("--plain-fcl", action="store_true", help="also run RRTConnect behind plain python-fcl")
    parser.add_argument("--json", action="store_true", help="print the whole result as JSON")
    args = parser.parse_args(argv)
    world = build_world(load_scene(args.scene))
    result = compare(world, problem_from_scene(world, seed=args.seed), runs=args.runs,
                     time_limit=args.time_limit, seed=args.seed, motion_check=args.motion_check,
                     plain_fcl=("RRTConnect",) if args.plain_fcl else ())
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{world.scene.name}: {args.runs} runs, {result['active_joints']} active joints; "
          f"{result['motion_check_statement']}; is_valid "
          f"{result['checker_us_per_call']:.1f} us a call, {result['checker_us_per_batched_config']:.1f} us batched")
    for name, entry in result["planners"].items():
        print(f"  {name:16s} success {entry['success_rate']:4.0%}  median {entry['median_time_s'] * 1000:8.2f} ms"
              f"  checks {entry['median_collision_checks']:7.0f}  time / ours {entry['time_ratio']:6.2f}"
              f"  checks / ours {entry['check_ratio']:5.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
