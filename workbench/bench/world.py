"""Collision-world benchmark: editing the layered world and checking with a voxel layer.

* Moving one obstacle in the 30-box KR16 cell of the checker benchmark
  (``CollisionChecker.move_obstacle``) against rebuilding the whole layer
  (``set_obstacles``, what a move cost before the world had layers), and adding plus
  removing one obstacle; medians over repeats.
* A voxel occupancy grid over a 2.5 m cell at 5 cm (50 x 50 x 50 = 125,000 voxels): the
  time of ``update_voxels`` after a simulated scan (a sphere of known voxels changes state),
  and the batched checks/s with the grid on (unknown blocking the arm only), with the share
  of configurations that reached fcl; answers are compared with plain python-fcl on a sample.
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

from workbench.bench.checker import CELL_LOW, OBSTACLES, SCENES, random_boxes
from workbench.collision.checker import CollisionChecker
from workbench.collision.layers import FREE_VOXEL, OCCUPIED, UNKNOWN
from workbench.collision.obstacles import Obstacle
from workbench.collision.reference import ReferenceChecker
from workbench.model.robot import Robot

VOXEL_SIZE = 0.05
CELL_SIDE = 2.5


def _median_seconds(run, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def edit_benchmark(repeats: int, seed: int) -> dict:
    robot_name, radius, height = SCENES["kr16"]
    rng = np.random.default_rng(seed)
    robot = Robot.load(robot_name)
    obstacles = random_boxes(rng, OBSTACLES, radius, height)
    checker = CollisionChecker(robot, obstacles)
    poses = [o.pose for o in obstacles]
    moved = obstacles[0].name
    targets = [poses[0].copy() for _ in range(repeats)]
    for pose in targets:
        pose[:3, 3] += rng.uniform(-0.2, 0.2, 3)
    step = iter(targets * 2)
    move = _median_seconds(lambda: checker.move_obstacle(moved, next(step)), repeats)
    rebuild = _median_seconds(lambda: checker.set_obstacles(obstacles), repeats)
    extra = Obstacle("extra", obstacles[1].shape, poses[1])

    def add_remove():
        checker.add_obstacle(extra)
        checker.remove_obstacle("extra")

    add_remove_s = _median_seconds(add_remove, repeats)
    return {"robot": robot_name, "obstacles": len(obstacles), "move_s": move, "rebuild_s": rebuild,
            "add_remove_s": add_remove_s, "rebuild_over_move": rebuild / move}


def exploration_grid(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(origin, states) of a 2.5 m cell around the robot: known free within 1.1 m of the
    shoulder, unknown beyond, occupied blobs (the walls and objects seen so far)."""
    count = round(CELL_SIDE / VOXEL_SIZE)
    origin = np.array([-0.5, -CELL_SIDE / 2, 0.0])
    centres = origin + VOXEL_SIZE * (np.indices((count,) * 3).reshape(3, -1).T + 0.5)
    states = np.full(len(centres), UNKNOWN, dtype=np.uint8)
    states[np.linalg.norm(centres - (0.0, 0.0, 0.9), axis=1) < 1.1] = FREE_VOXEL
    for blob in rng.uniform((0.6, -1.0, 0.2), (1.8, 1.0, 1.8), (6, 3)):
        states[np.linalg.norm(centres - blob, axis=1) < rng.uniform(0.08, 0.2)] = OCCUPIED
    states[np.linalg.norm(centres[:, :2], axis=1) < 0.45] = FREE_VOXEL   # the robot's own column
    return origin, states.reshape((count,) * 3)


def voxel_benchmark(configurations: int, repeats: int, seed: int, agreement_samples: int) -> dict:
    rng = np.random.default_rng(seed)
    robot = Robot.load("kr16")
    origin, states = exploration_grid(rng)
    checker = CollisionChecker(robot, [])
    checker.set_voxels(origin, VOXEL_SIZE, states, unknown_blocks={"arm"})
    # a scan: the voxels within 0.6 m of a point in front of the robot become known
    centres = origin + VOXEL_SIZE * (np.indices(states.shape).reshape(3, -1).T + 0.5)
    seen = (np.linalg.norm(centres - (1.4, 0.3, 1.0), axis=1) < 0.6).reshape(states.shape)
    scanned = states.copy()
    scanned[seen & (scanned == UNKNOWN)] = FREE_VOXEL
    grids = [scanned, states] * repeats
    step = iter(grids)
    update = _median_seconds(lambda: checker.update_voxels(next(step)), repeats)
    Q = rng.uniform(robot.lower, robot.upper, (configurations, robot.dof))
    checker.is_valid_batch(Q)
    checker.counter.reset()
    valid = checker.is_valid_batch(Q)
    exact = checker.counter.exact_configurations
    batched = configurations / _median_seconds(lambda: checker.is_valid_batch(Q), repeats)
    sample = Q[:agreement_samples]
    mismatches = int(np.count_nonzero(ReferenceChecker(checker).is_valid_batch(sample) != checker.is_valid_batch(sample)))
    assert mismatches == 0, f"voxel layer: {mismatches} answers differ from plain python-fcl"
    return {"voxels": int(states.size), "voxel_size": VOXEL_SIZE, "occupied": int((states == OCCUPIED).sum()),
            "unknown": int((states == UNKNOWN).sum()), "update_s": update, "batched_per_s": batched,
            "free_ratio": float(valid.mean()), "exact_configurations": exact, "configurations": configurations,
            "agreement": len(sample), "mismatches": mismatches}


def run_world_benchmark(configurations: int = 1000, repeats: int = 21, seed: int = 0,
                        agreement_samples: int = 300, progress=None) -> dict:
    """Obstacle edits, then voxels; ``progress(done, total, note)`` hears of each part."""
    report = progress or (lambda done, total=None, note=None: None)
    report(0, 2, "moving, adding and removing obstacles")
    edits = edit_benchmark(repeats, seed)
    report(1, 2, "checking against voxels")
    voxels = voxel_benchmark(configurations, repeats, seed, agreement_samples)
    report(2, 2)
    return {"repeats": repeats, "seed": seed, "numba_threads": os.environ.get("NUMBA_NUM_THREADS", "default"),
            "cell_low": CELL_LOW.tolist(), "edits": edits, "voxels": voxels}


def format_report(result: dict) -> str:
    e, v = result["edits"], result["voxels"]
    return "\n".join([
        (f"collision-world benchmark: median of {result['repeats']} repeats, seed {result['seed']}, "
         f"NUMBA_NUM_THREADS={result['numba_threads']}"),
        (f"{e['robot']}, {e['obstacles']} boxes: move one obstacle {e['move_s'] * 1e6:,.0f} µs, "
         f"rebuild the layer (set_obstacles) {e['rebuild_s'] * 1e6:,.0f} µs ({e['rebuild_over_move']:.0f}x), "
         f"add + remove one {e['add_remove_s'] * 1e6:,.0f} µs"),
        (f"voxels: {v['voxels']:,} at {v['voxel_size'] * 100:.0f} cm ({v['occupied']:,} occupied, "
         f"{v['unknown']:,} unknown): update after a scan {v['update_s'] * 1e3:.2f} ms; "
         f"{v['batched_per_s']:,.0f} checks/s batched, free {v['free_ratio']:.2f}, "
         f"to fcl {v['exact_configurations']}/{v['configurations']}, agree with fcl on {v['agreement']} ok"),
    ])


if __name__ == "__main__":
    print(format_report(run_world_benchmark()))
