"""Collision-checker benchmark: the compiled filters plus python-fcl against plain python-fcl.

Four scenes, each 30 randomly sized and oriented boxes in a 2 x 2 x 2 m cell (deterministic
from the seed, kept clear of the robot's base column): the KR16 and the 7-DoF LWR-like arm
(primitives), the Panda with its triangle-mesh links (mesh covers, see
workbench.collision.mesh_cover), and the 43-DoF Justin-like humanoid (about 850 self pairs).
For each it measures, as medians over repeats,

* single checks/s: ``CollisionChecker.is_valid`` in a Python loop,
* batched checks/s: ``CollisionChecker.is_valid_batch`` on ``configurations`` at once,
* the baseline: ``ReferenceChecker.is_valid`` (numpy FK, one fcl manager collide per
  configuration), and the ratio of the batched rate to it,

and it asserts that the checker and the baseline agree on every sample: uniform random
configurations and near-contact ones, bisected onto the free/colliding boundary along random
lines (these exercise the undecided band of the filters, where fcl decides).
"""

from __future__ import annotations

import os
import platform
import statistics
import time

import numpy as np
from scipy.spatial.transform import Rotation

from workbench.collision.checker import CollisionChecker, Obstacle
from workbench.collision.reference import ReferenceChecker
from workbench.model.robot import Robot

CELL_LOW, CELL_HIGH = np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 2.0])
# (robot, radius and height of the base column kept free of obstacles, metres)
SCENES = {"kr16": ("kr16", 0.45, 1.0), "lwr": ("lwr", 0.25, 0.8), "panda": ("panda", 0.3, 0.7),
          "justin": ("justin", 0.5, 1.0)}
OBSTACLES = 30
BISECTION_STEPS = 30
BOUNDARY_OFFSET = 1e-5  # joint units: near-contact samples sit ~10 µm off the boundary


def random_boxes(rng: np.random.Generator, count: int, column_radius: float, column_height: float) -> list[Obstacle]:
    """``count`` boxes (sides 0.05-0.35 m, uniformly random orientation) inside the cell whose
    bounding spheres stay clear of the vertical base column around the z axis."""
    boxes: list[Obstacle] = []
    while len(boxes) < count:
        size = rng.uniform(0.05, 0.35, 3)
        centre = rng.uniform(CELL_LOW, CELL_HIGH)
        reach = 0.5 * float(np.linalg.norm(size))
        if np.hypot(centre[0], centre[1]) < column_radius + reach and centre[2] - reach < column_height:
            continue
        rotation = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
        boxes.append(Obstacle.box(f"box_{len(boxes)}", size, centre, rotation))
    return boxes


def near_contact(checker: CollisionChecker, rng: np.random.Generator, Q: np.ndarray, valid: np.ndarray,
                 lines: int) -> np.ndarray:
    """Configurations on both sides of the free/colliding boundary: bisect ``lines`` random
    lines from a free to a colliding sample of ``Q`` (all lines advanced in one batch), then
    step ``BOUNDARY_OFFSET`` off the boundary to either side. Closer than about a micrometre
    python-fcl's GJK tolerance lets fcl contradict itself, so no answer is defined there;
    these samples are still well inside the filters' 0.1 mm margin, so they exercise fcl."""
    free, hit = Q[valid], Q[~valid]
    if len(free) == 0 or len(hit) == 0:
        return np.empty((0, Q.shape[1]))
    low = free[rng.integers(len(free), size=lines)]
    high = hit[rng.integers(len(hit), size=lines)]
    for _ in range(BISECTION_STEPS):
        middle = 0.5 * (low + high)
        ok = checker.is_valid_batch(middle)
        low = np.where(ok[:, None], middle, low)
        high = np.where(ok[:, None], high, middle)
    direction = high - low
    direction /= np.maximum(np.abs(direction).max(axis=1, keepdims=True), 1e-300)
    low, high = low - BOUNDARY_OFFSET * direction, high + BOUNDARY_OFFSET * direction
    keep = checker.is_valid_batch(low) & ~checker.is_valid_batch(high)
    return np.concatenate([low[keep], high[keep]])


def _rate(run, count: int, repeats: int) -> float:
    """Calls per second of ``run`` (which performs ``count`` checks), median over repeats."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return count / statistics.median(times)


def benchmark_scene(robot_name: str, column_radius: float, column_height: float, configurations: int,
                    repeats: int, seed: int, agreement_samples: int, near_lines: int) -> dict:
    rng = np.random.default_rng(seed)
    robot = Robot.load(robot_name)
    obstacles = random_boxes(rng, OBSTACLES, column_radius, column_height)
    checker = CollisionChecker(robot, obstacles)
    reference = ReferenceChecker(checker)

    def uniform(n: int) -> np.ndarray:
        return rng.uniform(robot.lower, robot.upper, (n, robot.dof))

    # agreement on random and near-contact samples, batched and one by one
    Q_random = uniform(agreement_samples)
    Q_near = near_contact(checker, rng, Q_random, checker.is_valid_batch(Q_random), near_lines)
    Q_check = np.concatenate([Q_random, Q_near])
    expected = reference.is_valid_batch(Q_check)
    batched = checker.is_valid_batch(Q_check)
    single = np.array([checker.is_valid(q) for q in Q_check])
    mismatches = int(np.count_nonzero(batched != expected) + np.count_nonzero(single != expected))
    assert mismatches == 0, f"{robot_name}: {mismatches} answers differ from plain python-fcl"
    near_valid = expected[len(Q_random):]

    # speed
    Q = uniform(configurations)
    checker.is_valid_batch(Q)  # compiled and warm
    checker.counter.reset()
    checker.is_valid_batch(Q)
    exact = checker.counter.exact_configurations
    batched_rate = _rate(lambda: checker.is_valid_batch(Q), configurations, repeats)
    single_Q = Q[: max(1, configurations // 4)]
    single_rate = _rate(lambda: [checker.is_valid(q) for q in single_Q], len(single_Q), repeats)
    reference_Q = Q[: max(1, configurations // 10)]
    reference_rate = _rate(lambda: [reference.is_valid(q) for q in reference_Q], len(reference_Q), max(3, repeats // 2))
    return {
        "robot": robot_name,
        "dof": robot.dof,
        "primitives": checker.primitive_count,
        "obstacles": len(obstacles),
        "self_pairs": checker.self_pair_count,
        "free_ratio": float(checker.is_valid_batch(Q).mean()),
        "single_per_s": single_rate,
        "batched_per_s": batched_rate,
        "reference_per_s": reference_rate,
        "ratio_batched": batched_rate / reference_rate,
        "ratio_single": single_rate / reference_rate,
        "exact_configurations": exact,
        "configurations": configurations,
        "agreement_random": len(Q_random),
        "agreement_near": len(Q_near),
        "near_free": int(near_valid.sum()),
        "mismatches": mismatches,
    }


def run_checker_benchmark(configurations: int = 1000, repeats: int = 7, seed: int = 0,
                          agreement_samples: int = 2000, near_lines: int = 250, progress=None) -> dict:
    """Run the scenes; see the module docstring. Raises AssertionError on any disagreement.
    ``progress(done, total, note)`` hears of every scene."""
    scenes = []
    for name, (robot, radius, height) in SCENES.items():
        if progress is not None:
            progress(len(scenes), len(SCENES), name)
        scenes.append(benchmark_scene(robot, radius, height, configurations, repeats, seed, agreement_samples,
                                      near_lines))
    return {
        "configurations": configurations,
        "repeats": repeats,
        "seed": seed,
        "numba_threads": os.environ.get("NUMBA_NUM_THREADS", "default"),
        "machine": f"{platform.machine()} {platform.processor() or platform.system()}",
        "scenes": scenes,
    }


def format_report(result: dict) -> str:
    """The benchmark as a plain-text table."""
    lines = [
        (f"checker benchmark: {result['configurations']} configurations, median of {result['repeats']} repeats, "
         f"seed {result['seed']}, NUMBA_NUM_THREADS={result['numba_threads']}"),
        (f"{'robot':<6} {'dof':>3} {'prims':>5} {'obst':>4} {'free':>5} {'single/s':>10} {'batched/s':>11} "
         f"{'fcl/s':>8} {'batch/fcl':>9} {'to fcl':>7} {'agree (random+near)':>20}"),
    ]
    for s in result["scenes"]:
        lines.append(
            f"{s['robot']:<6} {s['dof']:>3} {s['primitives']:>5} {s['obstacles']:>4} {s['free_ratio']:>5.2f} "
            f"{s['single_per_s']:>10,.0f} {s['batched_per_s']:>11,.0f} {s['reference_per_s']:>8,.0f} "
            f"{s['ratio_batched']:>8.0f}x {s['exact_configurations']:>4}/{s['configurations']:<4} "
            f"{s['agreement_random']:>7}+{s['agreement_near']:<5} ok"
        )
    lines.append("to fcl: configurations of the batch that needed python-fcl; fcl/s: plain python-fcl baseline")
    return "\n".join(lines)


if __name__ == "__main__":
    print(format_report(run_checker_benchmark()))
