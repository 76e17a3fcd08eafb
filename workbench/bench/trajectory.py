"""Trajectory benchmark (``workbench bench trajectory``): what time parameterisation costs and
how good its answer is (docs/trajectories.md).

* **time**: :func:`~workbench.trajectory.parameterize.parameterize` (limits, corner blends and
  their collision checks, TOPP-RA or Ruckig; not the sampling, timed apart) of a 20-waypoint
  KR16 path (the first 20 waypoints of RDT-classic's unshortened path in ``kr16_cell_block``:
  a validated path with many corners) and of a 43-joint Justin task path (``justin_workshop``,
  task ``1_deep_box``), medians of ``runs`` after one warm-up (which imports toppra);
* **duration**: the trajectory's against TOPP-RA's time-optimal one for the same geometric path
  (blends included) and limits, on a grid ten times finer and without the check between grid
  points (:func:`toppra_reference`);
* **violations**: every built-in scene's planned path, timed with the defaults and jerk-limited,
  sampled at 1 kHz: samples beyond a velocity, acceleration (or jerk) limit, and samples in
  collision under plain python-fcl with the obstacles unpadded (what the robot must not touch).
"""

from __future__ import annotations

import math
import os
import statistics
import time

import numpy as np

from workbench.paths import SCENES_DIR

KR16_SCENE, KR16_PLANNER, KR16_WAYPOINTS = "kr16_cell_block", "rdt-classic", 20
JUSTIN_SCENE, JUSTIN_TASK = "justin_workshop", "1_deep_box"
RATE_HZ = 1000.0
FINER = 10


def _plan(scene_name: str, seed: int, task: str | None = None, planner: str | None = None, shortcut: bool = True):
    from workbench.scenes.files import load_scene
    from workbench.scenes.request import PlanSettings, resolve_plan_request, run_plan_request

    request = resolve_plan_request(load_scene(scene_name), PlanSettings(seed=seed, task=task, planner=planner))
    return request.world, run_plan_request(request, shortcut=shortcut)


def toppra_reference(trajectory) -> float:
    """TOPP-RA's time-optimal duration of the trajectory's geometric path under its limits: every
    rest-to-rest piece (lines and blends, a lone line as a path of its own) on a grid
    :data:`FINER` times finer, as TOPP-RA reports it (no check between grid points)."""
    from workbench.trajectory.blended_path import BlendedPath
    from workbench.trajectory.toppra_timing import BLEND_INTERVALS, LINE_INTERVALS, gridpoints, toppra_timing

    velocity, acceleration = (trajectory.limits.velocity[trajectory.moving],
                              trajectory.limits.acceleration[trajectory.moving])
    total = 0.0
    for piece in trajectory.pieces:
        path = piece.path if hasattr(piece, "path") else BlendedPath(np.array([piece.start, piece.end]), np.zeros(2))
        grid = gridpoints(path, FINER * LINE_INTERVALS, FINER * BLEND_INTERVALS)
        total += toppra_timing(path, velocity, acceleration, grid, check=False).duration
    return total


def violations(trajectory, rate: float = RATE_HZ) -> dict:
    """Samples at ``rate`` beyond a limit of the trajectory (velocity, acceleration; jerk by the
    change of acceleration between samples, when it is jerk-limited), and their count."""
    times = np.append(np.arange(0.0, trajectory.duration, 1.0 / rate), trajectory.duration)
    positions, velocities, accelerations = trajectory.state(times)
    limits = trajectory.limits
    moving = trajectory.moving
    over_v = np.any(np.abs(velocities[:, moving]) > limits.velocity[moving] * (1 + 1e-9), axis=1)
    over_a = np.any(np.abs(accelerations[:, moving]) > limits.acceleration[moving] * (1 + 1e-9), axis=1)
    counts = {"samples": len(times), "velocity": int(over_v.sum()), "acceleration": int(over_a.sum())}
    if limits.jerk is not None:
        jerk = np.abs(np.diff(accelerations[:, moving], axis=0)) / np.diff(times)[:, None]
        counts["jerk"] = int(np.any(jerk > limits.jerk[moving] * (1 + 1e-6), axis=1).sum())
    return {**counts, "positions": positions}


def _timed(path, world, settings, runs: int) -> tuple[list[float], list[float], object]:
    """Wall and CPU seconds of ``runs`` parameterisations (CPU time: what a shared machine's
    other work does not inflate as much), and the last trajectory."""
    from workbench.trajectory.parameterize import parameterize

    parameterize(path, world.space, world.checker, settings)          # warm-up: imports toppra
    wall, cpu = [], []
    for _ in range(runs):
        started, started_cpu = time.perf_counter(), time.process_time()
        trajectory = parameterize(path, world.space, world.checker, settings)
        wall.append(time.perf_counter() - started)
        cpu.append(time.process_time() - started_cpu)
    return wall, cpu, trajectory


def _case(name: str, world, path: np.ndarray, runs: int) -> dict:
    from workbench.trajectory.settings import TrajectorySettings

    times, cpu, trajectory = _timed(path, world, TrajectorySettings(), runs)
    started = time.perf_counter()
    samples = trajectory.sample()
    sample_s = time.perf_counter() - started
    reference = toppra_reference(trajectory)
    summary = trajectory.summary()
    return {"case": name, "dof": int(path.shape[1]), "moving": len(trajectory.moving), "waypoints": len(path),
            "corners": len(trajectory.waypoints) - 2, "blends": summary.get("blends", 0),
            "blend_checks": summary.get("blend_checks", 0),
            "median_ms": 1e3 * statistics.median(times), "min_ms": 1e3 * min(times), "max_ms": 1e3 * max(times),
            "median_cpu_ms": 1e3 * statistics.median(cpu),
            "sample_100hz_ms": 1e3 * sample_s, "samples": len(samples), "duration_s": trajectory.duration,
            "toppra_optimal_s": reference, "over_optimal": trajectory.duration / reference - 1.0}


def _scene_rows(seed: int, fcl: bool, scenes: list[str] | None = None, progress=None) -> list[dict]:
    from workbench.trajectory.limits import TrajectoryError
    from workbench.trajectory.parameterize import parameterize_plan
    from workbench.trajectory.settings import TrajectorySettings

    rows = []
    names = scenes or sorted(file.stem for file in SCENES_DIR.glob("*.yaml"))
    for done, scene in enumerate(names):
        if progress is not None:
            progress(2 + done, 2 + len(names), f"scene {scene}")
        world, result = _plan(scene, seed)
        for mode, settings in (("toppra", TrajectorySettings()), ("ruckig", TrajectorySettings(jerk_limited=True))):
            row = {"scene": scene, "mode": mode, "status": result.status.value, "waypoints": len(result.path)}
            try:
                trajectory = parameterize_plan(result, world, settings)
            except TrajectoryError as error:
                rows.append({**row, "error": str(error)})
                continue
            counted = violations(trajectory)
            positions = counted.pop("positions")
            row.update(counted, duration_s=trajectory.duration, stops=len(trajectory.stops))
            if mode == "toppra" and trajectory.pieces:
                reference = toppra_reference(trajectory)
                row.update(toppra_optimal_s=reference, over_optimal=trajectory.duration / reference - 1.0)
            if fcl:
                row["in_collision"] = _in_collision(world, positions)
            rows.append(row)
    return rows


def _in_collision(world, positions: np.ndarray) -> int:
    """Samples in collision under plain python-fcl, the obstacles without their padding."""
    from workbench.collision.reference import ReferenceChecker

    return int(np.count_nonzero(~ReferenceChecker(world.checker, padding=0.0).is_valid_batch(positions)))


def run_trajectory_benchmark(runs: int = 20, seed: int = 0, fcl: bool = True, scenes: list[str] | None = None,
                             progress=None) -> dict:
    """The two timed cases, then the path of every built-in scene (or of ``scenes``) timed at
    1 kHz with its violations and collisions counted; ``progress(done, total, note)`` hears of
    each."""
    import workbench

    report = progress or (lambda done, total=None, note=None: None)

    workbench.prepare()
    load = os.getloadavg()[0]           # the shared machine's, when the timed runs start
    world, raw = _plan(KR16_SCENE, seed, planner=KR16_PLANNER, shortcut=False)
    if len(raw.path) < KR16_WAYPOINTS:
        raise RuntimeError(f"{KR16_PLANNER}'s path in {KR16_SCENE} (seed {seed}) has {len(raw.path)} waypoints, "
                           f"fewer than {KR16_WAYPOINTS}: choose another seed")
    report(0, None, f"KR16, {runs} runs")
    cases = [_case(f"KR16, {KR16_WAYPOINTS} waypoints ({KR16_SCENE}, {KR16_PLANNER} unshortened)", world,
                   raw.path[:KR16_WAYPOINTS], runs)]
    report(1, None, f"Justin, {runs} runs")
    world, planned = _plan(JUSTIN_SCENE, seed, task=JUSTIN_TASK)
    cases.append(_case(f"Justin, task {JUSTIN_TASK} ({JUSTIN_SCENE})", world, planned.path, runs))
    return {"runs": runs, "seed": seed, "numba_threads": os.environ.get("NUMBA_NUM_THREADS", "default"),
            "load_average": load,
            "cases": cases, "scenes": _scene_rows(seed, fcl, scenes, report)}


def format_report(report: dict) -> str:
    lines = [(f"trajectory benchmark: medians of {report['runs']} runs after a warm-up, seed {report['seed']}, "
              f"NUMBA_NUM_THREADS={report['numba_threads']}, load average {report['load_average']:.2f}")]
    for case in report["cases"]:
        lines.append(f"{case['case']}: {case['dof']} joints ({case['moving']} moving), {case['waypoints']} waypoints "
                     f"({case['corners']} corners, {case['blends']} blended, {case['blend_checks']} blend checks)")
        lines.append(f"  parameterisation {case['median_ms']:.1f} ms median (min {case['min_ms']:.1f}, max "
                     f"{case['max_ms']:.1f}; CPU {case['median_cpu_ms']:.1f} ms); sampling at 100 Hz "
                     f"{case['sample_100hz_ms']:.1f} ms ({case['samples']} samples)")
        lines.append(f"  duration {case['duration_s']:.3f} s, TOPP-RA's time-optimal {case['toppra_optimal_s']:.3f} s: "
                     f"{100 * case['over_optimal']:+.2f} %")
    lines.append(f"every scene's path at {RATE_HZ:g} Hz (violations: samples beyond a velocity / acceleration / jerk "
                 "limit; collisions: plain python-fcl, obstacles unpadded)")
    lines.append(f"  {'scene':<30} {'mode':<7} {'wp':>3} {'stops':>5} {'duration':>9} {'vs opt.':>8} {'samples':>8} "
                 f"{'v':>3} {'a':>3} {'j':>3} {'coll.':>5}")
    for row in report["scenes"]:
        if "error" in row:
            lines.append(f"  {row['scene']:<30} {row['mode']:<7} {row['error']}")
            continue
        optimal = f"{100 * row['over_optimal']:+.2f}%" if "over_optimal" in row else "-"
        lines.append(f"  {row['scene']:<30} {row['mode']:<7} {row['waypoints']:>3} {row['stops']:>5} "
                     f"{row['duration_s']:>8.3f}s {optimal:>8} {row['samples']:>8} {row['velocity']:>3} "
                     f"{row['acceleration']:>3} {row.get('jerk', '-'):>3} {row.get('in_collision', '-'):>5}")
    worst = max((abs(r["over_optimal"]) for r in report["scenes"] if "over_optimal" in r), default=math.nan)
    bad = sum(r.get("velocity", 0) + r.get("acceleration", 0) + r.get("jerk", 0) for r in report["scenes"])
    lines.append(f"  total limit violations {bad}; largest distance from TOPP-RA's optimum {100 * worst:.2f} %")
    return "\n".join(lines)


if __name__ == "__main__":
    print(format_report(run_trajectory_benchmark()))
