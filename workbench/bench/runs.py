"""Benchmarks: every (scene, planner) pair planned N times with distinct seeds, and statistics.

Example::

    report = run_benchmark(["kr16_cell_pillar"], ["rdt-connect", "rdt-classic:uni"], runs=20)
    print(report.format_table())
    report.write_json("bench.json"); report.write_csv("bench.csv")
    report.write_ompl_log("bench.log")   # then: ompl_benchmark_statistics bench.log -d bench.db

Planners are named as in the catalogue (:mod:`workbench.planning.catalog`); a suffix ``:bi`` or ``:uni``
selects the bidirectional or unidirectional form of a tree planner (without a suffix the
scene's setting applies). Run ``i`` of every pair uses seed ``seed + i``, so two planners see
the same seeds. Each run goes through :func:`workbench.plan` (planning, shortcutting and
re-validation, all inside the reported time).

Statistics per pair (min, max, mean, standard deviation with ddof=1, median): planning time
(``time_s``: the whole request; ``planner_time_s``: the planner alone, before shortcutting),
collision checks and samples over all runs (a failed run costs its time, as in OMPL's
benchmarks), path length in metric units over the successful runs only.

Runs are spread over a process pool (one worker per core by default), or with
``backend="ray"`` over Ray actors on a cluster (:mod:`workbench.bench.ray_backend`); each worker
loads each scene's world once and warms it up with one short run that is not recorded
(:mod:`workbench.bench.run_worker`). With ``workers=1`` the pool's runs happen in this process.
Which worker plans a run does not change it: a run that ends within its time limit gives the
same status, path, checks and samples for the same seed on every backend; only times differ.
Concurrent workers share the machine's memory bandwidth, so compare times measured with the
same number of workers.
"""

from __future__ import annotations

import csv
import io
import json
import os
import platform
import socket
import statistics
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from datetime import datetime
from importlib import metadata
from pathlib import Path
from typing import Self

from tqdm import tqdm

from workbench.bench import run_worker
from workbench.paths import atomic_write
from workbench.scenes.files import load_scene
from workbench.scenes.schema import Scene

RUN_FIELDS = ("scene", "planner", "seed", "status", "solved", "time_s", "planner_time_s", "path_length",
              "collision_checks", "samples", "iterations", "graph_vertices")
# OMPL's PlannerStatus enum, in its order (what the OMPL log's "status ENUM" column means)
OMPL_STATUS_NAMES = ("Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type", "Timeout",
                     "Approximate solution", "Exact solution", "Crash", "Abort", "Infeasible")
_OMPL_STATUS = {
    "success": 6, "timeout": 4, "iteration_limit": 4, "cancelled": 8, "invalid_start": 1,
    "invalid_goal": 2, "no_path": 9, "no_path_in_roadmap": 9, "invalid_path": 7,
}
# one unit of work for a worker: (kind "run" or "ompl", its key in the report, a function of
# :mod:`workbench.bench.run_worker`, its arguments)
Call = tuple[str, object, Callable[..., dict], tuple]


# ---------------------------------------------------------------------- planner names
@dataclass(frozen=True)
class PlannerChoice:
    """A planner name and, for tree planners, the direction (``None``: the scene's setting)."""

    name: str
    bidirectional: bool | None = None

    @classmethod
    def parse(cls, text: str) -> PlannerChoice:
        """``"rdt-connect"``, ``"rdt-connect:bi"`` or ``"rdt-connect:uni"``."""
        name, _, suffix = text.strip().partition(":")
        directions = {"": None, "bi": True, "uni": False}
        if suffix not in directions:
            raise ValueError(f"planner {text!r}: the suffix must be ':bi' or ':uni'")
        from workbench.planning import catalog

        entry = catalog.planner(name)
        if suffix and not entry.bidirectional:
            raise ValueError(f"planner {name!r} has no unidirectional/bidirectional forms")
        return cls(name, directions[suffix])

    @property
    def label(self) -> str:
        return self.name + {None: "", True: ":bi", False: ":uni"}[self.bidirectional]


# ---------------------------------------------------------------------- statistics
@dataclass
class Statistics:
    """Summary of one quantity over runs; all ``None`` when there are no values."""

    count: int
    min: float | None = None
    max: float | None = None
    mean: float | None = None
    std: float | None = None
    median: float | None = None

    @classmethod
    def of(cls, values) -> Statistics:
        values = [float(v) for v in values]
        if not values:
            return cls(0)
        return cls(len(values), min(values), max(values), statistics.fmean(values),
                   statistics.stdev(values) if len(values) > 1 else 0.0, statistics.median(values))


@dataclass
class Summary:
    """Statistics of one (scene, planner) pair."""

    scene: str
    planner: str
    runs: int
    successes: int
    time_s: Statistics
    planner_time_s: Statistics
    path_length: Statistics
    collision_checks: Statistics
    samples: Statistics

    @property
    def success_rate(self) -> float:
        return self.successes / self.runs if self.runs else 0.0

    @classmethod
    def of(cls, scene: str, planner: str, runs: list[dict]) -> Summary:
        solved = [r for r in runs if r["solved"]]
        return cls(scene, planner, len(runs), len(solved),
                   Statistics.of(r["time_s"] for r in runs),
                   Statistics.of(r["planner_time_s"] for r in runs),
                   Statistics.of(r["path_length"] for r in solved),
                   Statistics.of(r["collision_checks"] for r in runs),
                   Statistics.of(r["samples"] for r in runs))

    def to_dict(self) -> dict:
        return {"scene": self.scene, "planner": self.planner, "runs": self.runs, "successes": self.successes,
                "success_rate": self.success_rate, "time_s": asdict(self.time_s),
                "planner_time_s": asdict(self.planner_time_s),
                "path_length": asdict(self.path_length), "collision_checks": asdict(self.collision_checks),
                "samples": asdict(self.samples)}


# ---------------------------------------------------------------------- the report
@dataclass
class BenchmarkReport:
    """Every run (dicts with :data:`RUN_FIELDS`), the settings, and per scene the OMPL
    comparison of :func:`workbench.bench.ompl.compare` when it was requested."""

    runs: list[dict]
    settings: dict
    ompl: dict[str, dict] = field(default_factory=dict)

    @property
    def scenes(self) -> list[str]:
        return list(dict.fromkeys(r["scene"] for r in self.runs))

    @property
    def planners(self) -> list[str]:
        return list(dict.fromkeys(r["planner"] for r in self.runs))

    def runs_of(self, scene: str, planner: str) -> list[dict]:
        return [r for r in self.runs if r["scene"] == scene and r["planner"] == planner]

    def summary(self, scene: str, planner: str) -> Summary:
        return Summary.of(scene, planner, self.runs_of(scene, planner))

    def summaries(self) -> list[Summary]:
        return [self.summary(s, p) for s in self.scenes for p in self.planners if self.runs_of(s, p)]

    # -- human table
    def format_table(self) -> str:
        """Times in ms: median, mean ± std, min–max of the whole request, median of the planner
        alone (before shortcutting); medians of path length (metric units), checks and samples. With an
        OMPL comparison, a second table of median times and ratios."""
        header = ("scene", "planner", "success", "median ms", "mean ± std ms", "min–max ms",
                  "planner ms", "length", "checks", "samples")
        rows = []
        for s in self.summaries():
            t = s.time_s
            rows.append((s.scene, s.planner, f"{s.successes}/{s.runs}", _ms(t.median),
                         f"{_ms(t.mean)} ± {_ms(t.std)}", f"{_ms(t.min)}–{_ms(t.max)}",
                         _ms(s.planner_time_s.median), _number(s.path_length.median),
                         _number(s.collision_checks.median), _number(s.samples.median)))
        text = _table(header, rows) + self._unsolved_lines()
        if self.ompl:
            header = ("scene", "planner", "success", "median ms", "median checks", "time / ours", "checks / ours")
            rows = []
            for scene, comparison in self.ompl.items():
                for name, entry in comparison["planners"].items():
                    rows.append((scene, name, f"{entry['success_rate']:.0%}", _ms(entry["median_time_s"]),
                                 _number(entry["median_collision_checks"]), _ratio(entry["time_ratio"]),
                                 _ratio(entry["check_ratio"])))
            first = next(iter(self.ompl.values()))
            text += (f"\n\nOMPL comparison ({first['runs_per_planner']} runs each; {first['motion_check_statement']}; "
                     f"ours without shortcutting; time / ours > 1: ours is faster; "
                     f"OMPL calls is_valid per configuration: {first['checker_us_per_call']:.1f} us a call, "
                     f"{first['checker_us_per_batched_config']:.1f} us a configuration in our batches)\n"
                     + _table(header, rows))
        return text

    def _unsolved_lines(self) -> str:
        """How the unsolved runs ended, per scene and planner: the statuses the JSON gives."""
        lines = []
        for scene in self.scenes:
            for planner in self.planners:
                ended = Counter(r["status"] for r in self.runs_of(scene, planner) if not r["solved"])
                if ended:
                    how = ", ".join(f"{count} {status}" for status, count in ended.most_common())
                    lines.append(f"\n  {scene} {planner}: unsolved runs ended {how}")
        return "".join(lines)

    # -- writers
    def to_dict(self) -> dict:
        return {"settings": self.settings, "summaries": [s.to_dict() for s in self.summaries()],
                "runs": self.runs, "ompl": self.ompl}

    def write_json(self, path: str | Path) -> None:
        atomic_write(Path(path), json.dumps(self.to_dict(), indent=2, allow_nan=False))

    def write_csv(self, path: str | Path, summary: bool = False) -> None:
        """One row per run, or with ``summary`` one row per (scene, planner) with
        ``<quantity>_<statistic>`` columns."""
        buffer = io.StringIO()
        if summary:
            rows = []
            for s in self.summaries():
                row = {"scene": s.scene, "planner": s.planner, "runs": s.runs, "successes": s.successes,
                       "success_rate": s.success_rate}
                for quantity in ("time_s", "planner_time_s", "path_length", "collision_checks", "samples"):
                    for key, value in asdict(getattr(s, quantity)).items():
                        row[f"{quantity}_{key}"] = "" if value is None else value
                rows.append(row)
            fields = list(rows[0]) if rows else ["scene", "planner"]
        else:
            rows, fields = self.runs, list(RUN_FIELDS)
        writer = csv.DictWriter(buffer, fieldnames=fields, extrasaction="ignore", lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        atomic_write(Path(path), buffer.getvalue())

    def write_ompl_log(self, path: str | Path) -> list[Path]:
        """OMPL's benchmark log format (one experiment per scene; read by
        ``ompl_benchmark_statistics`` and Planner Arena). With several scenes the files are
        ``<stem>.<scene><suffix>``. OMPL runs of a comparison appear as planners
        ``ompl_<name>``. "solution length" is in metric units. Returns the written paths."""
        path = Path(path)
        scenes = self.scenes
        written = []
        for scene in scenes:
            target = path if len(scenes) == 1 else path.with_name(f"{path.stem}.{scene}{path.suffix}")
            atomic_write(target, self._ompl_log(scene))
            written.append(target)
        return written

    def _ompl_log(self, scene: str) -> str:
        planners = [(f"workbench_{p}", self.runs_of(scene, p)) for p in self.planners if self.runs_of(scene, p)]
        comparison = self.ompl.get(scene)
        if comparison:
            for name in comparison["planners"]:
                if name.startswith("ompl:"):
                    runs = [r for r in comparison["runs"] if r["planner"] == name]
                    planners.append((name.replace(":", "_"), runs))
        settings = self.settings
        time_limit = settings["time_limits"].get(scene, 0.0)
        lines = [
            f"Workbench version {_version()}",
            f"Experiment {scene}",
            f"Running on {settings['host']}",
            f"Starting at {settings['started']}",
            "<<<|", f"scene {scene}, {settings['runs']} runs per planner, seeds from {settings['seed']}",
            *([comparison["motion_check_statement"]] if comparison else []), "|>>>",
            "<<<|", settings["cpu"], "|>>>",
            f"{settings['seed']} is the random seed",
            f"{time_limit} seconds per run",
            "0 MB per run",
            f"{settings['runs']} runs per planner",
            f"{settings['duration_s']} seconds spent to collect the data",
            "1 enum type",
            "status|" + "|".join(OMPL_STATUS_NAMES),
            f"{len(planners)} planners",
        ]
        properties = [("time", "REAL"), ("planner time", "REAL"), ("solved", "BOOLEAN"), ("status", "ENUM"),
                      ("solution length", "REAL"), ("collision checks", "INTEGER"), ("samples", "INTEGER"),
                      ("iterations", "INTEGER"), ("graph states", "INTEGER"), ("seed", "INTEGER")]
        for name, runs in planners:
            lines += [name, "0 common properties", f"{len(properties)} properties for each run"]
            lines += [f"{key} {kind}" for key, kind in properties]
            lines.append(f"{len(runs)} runs")
            for r in runs:
                values = [repr(float(r["time_s"])), repr(float(r.get("planner_time_s", r["time_s"]))),
                          str(int(r["solved"])), str(_OMPL_STATUS.get(r["status"], 0)),
                          repr(float(r["path_length"])) if r["solved"] else "nan", str(int(r["collision_checks"])),
                          str(int(r["samples"])), str(int(r["iterations"])), str(int(r["graph_vertices"])),
                          str(int(r["seed"]))]
                lines.append("; ".join(values) + "; ")
            lines.append(".")
        return "\n".join(lines) + "\n"


def _version() -> str:
    try:
        return metadata.version("planning-workbench")
    except metadata.PackageNotFoundError:
        return "0.0.0"


def _ms(seconds: float | None) -> str:
    return "–" if seconds is None else f"{seconds * 1000:,.1f}"


def _number(value: float | None) -> str:
    return "–" if value is None else f"{value:,.0f}"


def _ratio(value: float | None) -> str:
    return "–" if value is None else f"{value:.2f}×"


def _table(header: tuple, rows: list[tuple]) -> str:
    widths = [max(len(str(row[i])) for row in [header, *rows]) for i in range(len(header))]

    def line(row) -> str:  # the two name columns left-aligned, numbers right-aligned
        return "  ".join(str(v).ljust(w) if i < 2 else str(v).rjust(w) for i, (v, w) in enumerate(zip(row, widths)))

    return "\n".join([line(header), "  ".join("-" * w for w in widths), *map(line, rows)])


# ---------------------------------------------------------------------- running
BACKENDS = ("pool", "ray")


class InProcess:
    """Runs every call in this process, in order (``workers=1``)."""

    workers = 1

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        return None

    def run(self, calls: list[Call], load: tuple) -> Iterator[tuple[str, object, dict]]:
        run_worker.load_worlds(*load)
        try:
            for kind, ref, function, arguments in calls:
                yield kind, ref, function(*arguments)
        finally:
            run_worker.clear_worlds()  # do not keep the worlds alive in this process


class ProcessPool:
    """Spreads the calls over local worker processes, each loaded by
    :func:`~workbench.bench.run_worker.load_worlds`; yields results as they finish."""

    def __init__(self, workers: int):
        self.workers = workers

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        return None

    def run(self, calls: list[Call], load: tuple) -> Iterator[tuple[str, object, dict]]:
        with ProcessPoolExecutor(self.workers, initializer=_start_worker, initargs=(os.getpid(), *load)) as pool:
            futures = {pool.submit(function, *arguments): (kind, ref) for kind, ref, function, arguments in calls}
            for future in as_completed(futures):
                yield *futures[future], future.result()


PARENT_CHECK_S = 0.5


def _start_worker(parent_pid: int, *load) -> None:
    """A pool worker's start: it exits once its parent is gone (even after ``kill -9``, which
    leaves a running plan no pipe to notice), then loads the worlds."""
    threading.Thread(target=_exit_without_parent, args=(parent_pid,), name="parent-watch", daemon=True).start()
    run_worker.load_worlds(*load)
    run_worker.settle()


def _exit_without_parent(parent_pid: int) -> None:
    while True:
        time.sleep(PARENT_CHECK_S)
        if os.getppid() != parent_pid:
            os._exit(1)


def _scene_keys(scenes: list) -> dict[str, Scene]:
    keyed: dict[str, Scene] = {}
    for item in scenes:
        scene = item if isinstance(item, Scene) else load_scene(item)
        key, n = scene.name, 2
        while key in keyed:
            key, n = f"{scene.name}_{n}", n + 1
        keyed[key] = scene
    return keyed


def _executor(backend: str, workers: int | None, calls: int, address: str | None):
    if backend == "ray":
        from workbench.bench.ray_backend import RayActors

        return RayActors(workers, calls, address)
    workers = min(workers or os.cpu_count() or 1, calls)
    return InProcess() if workers == 1 else ProcessPool(workers)


def run_benchmark(scenes: list, planners: list[str], runs: int = 20, seed: int = 0,
                  time_limit: float | None = None, workers: int | None = None, progress: bool = True,
                  compare_ompl: bool = False, backend: str = "pool", address: str | None = None,
                  ompl_plain_fcl: bool = False) -> BenchmarkReport:
    """Plan every (scene, planner) pair ``runs`` times with seeds ``seed, seed + 1, ...``.

    Parameters
    ----------
    scenes : :class:`~workbench.scenes.schema.Scene` objects, scene names or paths.
    planners : planner names, optionally with ``:bi`` / ``:uni`` (see the module docstring).
    time_limit : seconds per run; default: each scene's ``planner.time_limit``.
    workers : processes (default: all cores; with Ray, the cluster's CPUs); 1 runs everything
        in this process (with Ray, in one actor).
    progress : show a progress bar (it appears only on runs longer than two seconds).
    compare_ompl : also run :func:`workbench.bench.ompl.compare` on each scene with the same
        ``runs``, time limit and seed (needs OMPL; one task per scene, runs interleaved inside it).
    ompl_plain_fcl : in that comparison, also run OMPL's RRTConnect behind plain python-fcl
        (implies ``compare_ompl``).
    backend : ``"pool"`` (local processes) or ``"ray"`` (Ray actors, see
        :mod:`workbench.bench.ray_backend`); both plan the same runs with the same seeds.
    address : the Ray cluster to connect to (``ray.init(address=...)``); ``None`` starts a
        local Ray instance with ``workers`` CPUs for the sweep.
    """
    if runs < 1:
        raise ValueError("runs must be at least 1")
    if backend not in BACKENDS:
        raise ValueError(f"backend {backend!r}: choose one of {list(BACKENDS)}")
    if address is not None and backend != "ray":
        raise ValueError("address: only the Ray backend connects to a cluster (backend='ray')")
    choices = [PlannerChoice.parse(p) for p in planners]
    if not choices:
        raise ValueError("no planners given")
    compare_ompl = compare_ompl or ompl_plain_fcl
    if compare_ompl:
        from workbench.bench.ompl import require_ompl

        require_ompl()
    keyed = _scene_keys(scenes)
    time_limits = {k: float(time_limit if time_limit is not None else s.planner.time_limit) for k, s in keyed.items()}
    import workbench

    workbench.prepare()      # here, once: the workers (local or Ray actors on this machine) load it
    tasks = [(k, c, seed + i, time_limits[k]) for k in keyed for c in choices for i in range(runs)]
    comparisons = list(keyed) if compare_ompl else []
    # comparisons first: each is one long task, so the short runs fill in around them
    calls: list[Call] = [("ompl", key, run_worker.compare_with_ompl,
                          (key, runs, time_limits[key], seed, ompl_plain_fcl)) for key in comparisons]
    calls += [("run", index, run_worker.plan_run, task) for index, task in enumerate(tasks)]
    started_at, started = datetime.now(), time.perf_counter()
    results: dict[int, dict] = {}
    ompl: dict[str, dict] = {}
    with _executor(backend, workers, len(calls), address) as executor:
        bar = tqdm(total=len(calls), desc="benchmark", unit="run", disable=not progress, delay=2.0)
        try:
            for kind, ref, result in executor.run(calls, (keyed, choices[0], time_limits)):
                (results if kind == "run" else ompl)[ref] = result
                bar.update()
        finally:
            bar.close()
    settings = {
        "runs": runs, "seed": seed, "time_limits": time_limits, "workers": executor.workers, "backend": backend,
        "planners": [c.label for c in choices], "scenes": list(keyed),
        "started": started_at.isoformat(timespec="seconds"),
        "duration_s": round(time.perf_counter() - started, 3),
        "host": socket.gethostname(), "cpu": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
    }
    return BenchmarkReport([results[i] for i in range(len(tasks))], settings, {k: ompl[k] for k in comparisons})
