"""Planner speed on the KR16 among random boxes: ``python -m workbench.bench.planners``.

A seeded cell of boxes (2 x 2 x 2 m around the robot, none touching the base) and seeded
start/goal pairs that are known to be connected (a long rdt-connect run with another seed
solved them) are planned once per pair; the table reports the success rate within the time
limit and statistics of the planner's own time (all problems, and those whose straight line
is blocked), of the whole ``solve`` (shortcut and re-validation included), of path length and
of collision checks. Times are planner times unless marked "solve".

``--observer`` plans every problem :data:`OBSERVER_REPEATS` times without and as often with a
growth observer subscribed (one that keeps every batch, as a viewer would), alternating, keeps
each problem's fastest run of either kind (the least disturbed by the shared machine) and
reports the median planner time with and without it and the median of the per-problem
ratios: the plans are identical, so the difference is the observer's cost.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.model.robot import Robot
from workbench.planning import catalog
from workbench.planning.local_planner import LocalPlanner
from workbench.planning.problem import Problem
from workbench.planning.solve import solve
from workbench.planning.space import ConfigurationSpace


def random_boxes(count: int, rng: np.random.Generator, keep_clear_radius: float = 0.6) -> list[Obstacle]:
    """Boxes of 10-35 cm in the 2.4 x 2.4 x 2 m around the robot, away from its base."""
    boxes = []
    while len(boxes) < count:
        position = rng.uniform([-1.2, -1.2, 0.0], [1.2, 1.2, 2.0])
        if np.hypot(position[0], position[1]) < keep_clear_radius:
            continue
        boxes.append(Obstacle.box(f"box{len(boxes)}", rng.uniform(0.1, 0.35, 3), position))
    return boxes


def connected_problems(space: ConfigurationSpace, checker: CollisionChecker, count: int, rng: np.random.Generator,
                       verify_time: float = 5.0) -> list[Problem]:
    """Random valid start/goal pairs that a long rdt-connect run (other seed) connects."""
    problems = []
    while len(problems) < count:
        candidates = rng.uniform(space.lower, space.upper, (64, space.dof))
        candidates = candidates[checker.is_valid_batch(candidates)]
        for start, goal in zip(candidates[0::2], candidates[1::2]):
            problem = Problem(start, goal, seed=len(problems))
            check = solve(space, checker, problem, "rdt-connect", time_limit=verify_time, seed=10_000 + len(problems),
                          shortcut=False)
            if check.solved:
                problems.append(problem)
            if len(problems) == count:
                break
    return problems


def _stats(values: list[float]) -> dict:
    if not values:
        return {"min": 0.0, "max": 0.0, "mean": 0.0, "median": 0.0, "std": 0.0}
    array = np.asarray(values, dtype=float)
    return {"min": float(array.min()), "max": float(array.max()), "mean": float(array.mean()),
            "median": float(np.median(array)), "std": float(array.std())}


OBSERVER_REPEATS = 5


class _KeepBatches:
    """A subscriber that keeps what it is sent, like a viewer's queue."""

    def __init__(self):
        self.batches = []

    def __call__(self, batch) -> None:
        self.batches.append(batch)


def run_planner_benchmark(planners=("rdt-connect",), bidirectional=(True,), problems: int = 100,
                          obstacles: int = 10, time_limit: float = 1.0, seed: int = 0, shortcut: bool = True,
                          verbose: bool = True, observer: bool = False) -> dict:
    """Run every planner variant on the same seeded KR16 problems; returns
    ``{"setup": ..., "results": {variant: statistics}}`` and prints a table when ``verbose``."""
    rng = np.random.default_rng(seed)
    robot = Robot.load("kr16")
    space = ConfigurationSpace(robot)
    checker = CollisionChecker(robot, random_boxes(obstacles, rng), padding=space.padding)
    local_planner = LocalPlanner(space, checker)
    made = time.perf_counter()
    problem_set = connected_problems(space, checker, problems, rng)
    straight_free = [local_planner.check_motion(p.start, p.goal) for p in problem_set]
    straight = sum(straight_free)
    setup = {"robot": "kr16", "obstacles": obstacles, "problems": len(problem_set), "seed": seed,
             "time_limit_s": time_limit, "straight_line_free": int(straight),
             "problem_generation_s": time.perf_counter() - made}
    results = {}
    for name in planners:
        two_ways = catalog.planner(name).bidirectional
        for both_ways in (bidirectional if two_ways else (True,)):
            label = f"{name} {'bi' if both_ways else 'uni'}" if two_ways else name
            runs, watched = [], []
            for problem in problem_set:
                def run(subscriber=None, problem=problem, name=name, both_ways=both_ways):
                    return solve(space, checker, problem, name, bidirectional=both_ways, time_limit=time_limit,
                                 shortcut=shortcut, observer=subscriber)

                if not observer:
                    runs.append(run())
                    continue
                plain, seen = [], []
                for _ in range(OBSERVER_REPEATS):
                    plain.append(run())
                    seen.append(run(_KeepBatches()))
                runs.append(min(plain, key=lambda r: r.details["planner_time_s"]))
                watched.append(min(seen, key=lambda r: r.details["planner_time_s"]))
            solved = [run for run in runs if run.solved]
            blocked = [run for run, free in zip(runs, straight_free) if not free]
            results[label] = {
                "success_rate": len(solved) / max(1, len(runs)),
                "planner_time_s": _stats([run.details["planner_time_s"] for run in runs]),
                "planner_time_blocked_s": _stats([run.details["planner_time_s"] for run in blocked]),
                "total_time_s": _stats([run.planning_time_s for run in runs]),
                "path_length": _stats([run.path_length for run in solved]),
                "collision_checks": _stats([run.collision_checks for run in runs]),
                "samples": _stats([run.samples for run in runs]),
            }
            if observer:
                plain = np.array([run.details["planner_time_s"] for run in runs])
                seen = np.array([run.details["planner_time_s"] for run in watched])
                results[label]["observer"] = {
                    "planner_time_s": _stats(seen.tolist()),
                    "median_ratio": float(np.median(seen / plain)),
                    "ratio_of_medians": float(np.median(seen) / np.median(plain)),
                }
    report = {"setup": setup, "results": results}
    if verbose:
        print(format_table(report))
    return report


def format_table(report: dict) -> str:
    setup = report["setup"]
    lines = [(f"KR16, {setup['obstacles']} boxes, {setup['problems']} connected problems "
              f"({setup['straight_line_free']} with a free straight line), limit {setup['time_limit_s']:g} s, "
              f"seed {setup['seed']}"),
             (f"{'planner':<20} {'success':>8} {'median ms':>10} {'mean ms':>9} {'max ms':>9} "
              f"{'blocked med':>11} {'solve med ms':>12} {'length':>8} {'checks':>8}")]
    for label, r in report["results"].items():
        lines.append(
            f"{label:<20} {100 * r['success_rate']:>7.1f}% {1e3 * r['planner_time_s']['median']:>10.2f} "
            f"{1e3 * r['planner_time_s']['mean']:>9.2f} {1e3 * r['planner_time_s']['max']:>9.1f} "
            f"{1e3 * r['planner_time_blocked_s']['median']:>11.2f} {1e3 * r['total_time_s']['median']:>12.2f} "
            f"{r['path_length']['median']:>8.0f} "
            f"{r['collision_checks']['median']:>8.0f}")
    watched = {label: r["observer"] for label, r in report["results"].items() if "observer" in r}
    if watched:
        lines.append(f"{'with observer':<20} {'median ms':>10} {'without':>9} {'ratio of medians':>17} "
                     f"{'median ratio':>13}")
        for label, o in watched.items():
            plain = report["results"][label]["planner_time_s"]["median"]
            lines.append(f"{label:<20} {1e3 * o['planner_time_s']['median']:>10.2f} {1e3 * plain:>9.2f} "
                         f"{o['ratio_of_medians']:>17.3f} {o['median_ratio']:>13.3f}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--planners", nargs="+", default=["rdt-connect"], choices=catalog.planner_names())
    parser.add_argument("--unidirectional", action="store_true", help="also run the RDTs unidirectionally")
    parser.add_argument("--problems", type=int, default=100)
    parser.add_argument("--obstacles", type=int, default=10)
    parser.add_argument("--time-limit", type=float, default=1.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--observer", action="store_true", help="also plan with a growth observer subscribed")
    args = parser.parse_args()
    run_planner_benchmark(args.planners, (True, False) if args.unidirectional else (True,), args.problems,
                          args.obstacles, args.time_limit, args.seed, observer=args.observer)


if __name__ == "__main__":
    main()
