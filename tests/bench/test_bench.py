"""Benchmark runner, statistics and writers; the OMPL log round trip and comparison."""

from __future__ import annotations

import csv
import json
import sqlite3
import statistics
import subprocess
import sys

import numpy as np
import pytest

from workbench import problem_from_scene
from workbench.bench.runs import BenchmarkReport, PlannerChoice, Statistics, run_benchmark
from workbench.scenes.files import load_scene
from workbench.scenes.world import build_world

SCENE = "kr16_cell_pillar"
LIMIT_S = 120.0
PLANNERS = ["rdt-connect", "rdt-classic:uni"]
RUNS = 2


@pytest.fixture(scope="module")
def report() -> BenchmarkReport:
    # a limit no run reaches, even while a cold worker compiles the kernels: the shortcut then
    # never stops on time, and a seed decides the whole result
    return run_benchmark([SCENE], PLANNERS, runs=RUNS, seed=3, time_limit=LIMIT_S, workers=2, progress=False)


def test_planner_names_parse():
    assert PlannerChoice.parse("rdt-connect") == PlannerChoice("rdt-connect", None)
    assert PlannerChoice.parse("rdt-connect:bi").bidirectional is True
    assert PlannerChoice.parse("rdt-classic:uni").label == "rdt-classic:uni"
    with pytest.raises(ValueError, match="suffix"):
        PlannerChoice.parse("rdt-connect:both")
    with pytest.raises(ValueError, match="unknown planner"):
        PlannerChoice.parse("rrt-magic")
    with pytest.raises(ValueError, match="no unidirectional"):
        PlannerChoice.parse("prm-classic:uni")


def test_statistics():
    s = Statistics.of([1.0, 2.0, 6.0])
    assert (s.count, s.min, s.max, s.mean, s.median) == (3, 1.0, 6.0, 3.0, 2.0)
    assert s.std == pytest.approx(statistics.stdev([1.0, 2.0, 6.0]))
    assert Statistics.of([4.0]).std == 0.0
    assert Statistics.of([]).mean is None


def test_runs_have_distinct_seeds_and_consistent_statistics(report):
    assert len(report.runs) == RUNS * len(PLANNERS)
    assert report.planners == PLANNERS
    for planner in PLANNERS:
        runs = report.runs_of(SCENE, planner)
        assert [r["seed"] for r in runs] == [3, 4]
        assert all(r["solved"] for r in runs), runs
        summary = report.summary(SCENE, planner)
        times = [r["time_s"] for r in runs]
        assert summary.success_rate == 1.0
        assert summary.time_s.min == min(times) and summary.time_s.max == max(times)
        assert summary.time_s.mean == pytest.approx(np.mean(times))
        assert summary.time_s.std == pytest.approx(np.std(times, ddof=1))
        assert summary.path_length.median == pytest.approx(np.median([r["path_length"] for r in runs]))
        assert summary.collision_checks.mean == pytest.approx(np.mean([r["collision_checks"] for r in runs]))
        assert all(r["collision_checks"] > 0 and r["path_length"] > 0 for r in runs)
    table = report.format_table()
    assert "rdt-classic:uni" in table and "median ms" in table


def test_same_seed_gives_the_same_plan_in_process(report):
    again = run_benchmark([load_scene(SCENE)], ["rdt-connect"], runs=1, seed=3, time_limit=LIMIT_S, workers=1,
                          progress=False)
    pooled = report.runs_of(SCENE, "rdt-connect")[0]
    assert again.runs[0]["path_length"] == pytest.approx(pooled["path_length"])
    assert again.runs[0]["samples"] == pooled["samples"]


def test_json_and_csv(report, tmp_path):
    report.write_json(tmp_path / "bench.json")
    data = json.loads((tmp_path / "bench.json").read_text())
    assert len(data["runs"]) == len(report.runs)
    by_planner = {s["planner"]: s for s in data["summaries"]}
    assert by_planner["rdt-connect"]["time_s"]["median"] == report.summary(SCENE, "rdt-connect").time_s.median

    report.write_csv(tmp_path / "runs.csv")
    rows = list(csv.DictReader((tmp_path / "runs.csv").open()))
    assert len(rows) == len(report.runs)
    assert [float(r["time_s"]) for r in rows] == [r["time_s"] for r in report.runs]

    report.write_csv(tmp_path / "summary.csv", summary=True)
    rows = list(csv.DictReader((tmp_path / "summary.csv").open()))
    assert [r["planner"] for r in rows] == PLANNERS
    assert float(rows[0]["path_length_mean"]) == pytest.approx(report.summary(SCENE, PLANNERS[0]).path_length.mean)


def test_ompl_log_parses_with_ompl_benchmark_statistics(report, tmp_path):
    pytest.importorskip("ompl")
    log, database = tmp_path / "bench.log", tmp_path / "bench.db"
    assert report.write_ompl_log(log) == [log]
    subprocess.run([sys.executable, "-m", "ompl.ompl_benchmark_statistics", str(log), "-d", str(database)],
                   check=True, capture_output=True, cwd=tmp_path)
    connection = sqlite3.connect(database)
    (name, runcount, timelimit), = connection.execute("SELECT name, runcount, timelimit FROM experiments")
    assert (name, runcount, timelimit) == (SCENE, RUNS, LIMIT_S)
    rows = connection.execute(
        "SELECT plannerConfigs.name, time, solved, status, solution_length, collision_checks, samples, seed, "
        "planner_time "
        "FROM runs JOIN plannerConfigs ON runs.plannerid = plannerConfigs.id ORDER BY runs.id").fetchall()
    expected = [(f"workbench_{r['planner']}", r["time_s"], 1, 6, r["path_length"], r["collision_checks"],
                 r["samples"], r["seed"], r["planner_time_s"]) for r in report.runs]
    assert [row[0] for row in rows] == [e[0] for e in expected]
    for row, wanted in zip(rows, expected):
        assert row[1] == pytest.approx(wanted[1], rel=1e-12)
        assert row[4] == pytest.approx(wanted[4], rel=1e-12)
        assert row[8] == pytest.approx(wanted[8], rel=1e-12) and row[8] <= row[1]
        assert row[2:4] + row[5:8] == wanted[2:4] + wanted[5:8]
    assert connection.execute("SELECT description FROM enums WHERE name = 'status' AND value = 6").fetchone() \
        == ("Exact solution",)


@pytest.mark.parametrize("motion_check", ["discrete", "matched"])
def test_ompl_checks_motions_at_least_as_densely_as_we_do(motion_check):
    pytest.importorskip("ompl")
    from workbench.bench.ompl import OmplSetup

    world = build_world(load_scene(SCENE))
    problem = problem_from_scene(world)
    calls = [0]

    def counting(q) -> bool:
        calls[0] += 1
        return True

    ompl = OmplSetup(world, problem, motion_check)
    setup, space, _validator = ompl.simple_setup(counting)
    si = setup.getSpaceInformation()
    si.setup()  # computes the longest valid segment from the resolution, as solve's setup() does
    rng = np.random.default_rng(0)
    active = problem.active_joints
    denser = 0
    for _ in range(30):
        a, b = problem.start.copy(), problem.start.copy()
        a[active], b[active] = rng.uniform(world.space.lower[active], world.space.upper[active], (2, len(active)))
        calls[0] = 0
        assert si.checkMotion(ompl._state(space, a), ompl._state(space, b))
        ours = len(world.space.line(a, b))
        if motion_check == "matched":
            assert calls[0] == ours
        else:
            assert calls[0] >= ours
            denser += calls[0] > ours
        assert np.allclose(ompl.configuration(ompl._state(space, a)), a)
    assert motion_check == "matched" or denser > 0


def test_every_ompl_comparison_checks_at_our_resolution_and_says_so():
    pytest.importorskip("ompl")
    from workbench.bench.ompl import FAIR_MOTION_CHECK, OmplSetup, compare

    world = build_world(load_scene(SCENE))
    problem = problem_from_scene(world)
    assert FAIR_MOTION_CHECK == "matched" and OmplSetup(world, problem).motion_check == "matched"
    comparison = compare(world, problem, runs=1, time_limit=5.0, planners=("RRTConnect",))
    assert comparison["motion_check"] == "matched"
    resolution = f"every {world.space.resolution:g} metric units"
    assert resolution in comparison["motion_check_statement"] and "same resolution as ours" in \
        comparison["motion_check_statement"]
    report = BenchmarkReport([], {}, {SCENE: comparison})
    assert comparison["motion_check_statement"] in report.format_table()


def test_compare_ompl_returns_ratios():
    pytest.importorskip("ompl")
    from workbench.bench.ompl import REFERENCE, compare

    world = build_world(load_scene(SCENE))
    comparison = compare(world, problem_from_scene(world), runs=2, time_limit=5.0, seed=0)
    planners = comparison["planners"]
    assert set(planners) == {REFERENCE, "ompl:RRTConnect", "ompl:PRM"}
    assert planners[REFERENCE]["time_ratio"] == 1.0
    for name in ("ompl:RRTConnect", "ompl:PRM"):
        entry = planners[name]
        assert entry["success_rate"] == 1.0
        assert entry["time_ratio"] == pytest.approx(entry["median_time_s"] / planners[REFERENCE]["median_time_s"])
        assert entry["median_collision_checks"] > 0  # OMPL's checks went through our checker
    assert len(comparison["runs"]) == 2 * 3


def test_ompl_behind_plain_fcl_checks_with_fcl_alone():
    pytest.importorskip("ompl")
    from workbench.bench.ompl import PLAIN_FCL, OmplSetup, compare

    world = build_world(load_scene(SCENE))
    problem = problem_from_scene(world)
    setup = OmplSetup(world, problem)
    ours_before = world.checker.counter.configurations
    record = setup.solve("RRTConnect", 5.0, plain_fcl=True)
    assert record["planner"] == f"ompl:RRTConnect{PLAIN_FCL}" and record["solved"]
    assert world.checker.counter.configurations == ours_before     # not one check went through ours
    assert record["collision_checks"] == setup.plain_checks > 0
    comparison = compare(world, problem, runs=1, time_limit=5.0, seed=0, planners=(), plain_fcl=("RRTConnect",))
    entry = comparison["planners"][f"ompl:RRTConnect{PLAIN_FCL}"]
    assert entry["success_rate"] == 1.0 and entry["median_collision_checks"] > 0
    with pytest.raises(ValueError, match="unknown OMPL planner"):
        compare(world, problem, runs=1, time_limit=1.0, planners=(), plain_fcl=("RRT*",))


def test_benchmark_with_ompl_comparison_prints_ratios(tmp_path):
    pytest.importorskip("ompl")
    report = run_benchmark([SCENE], ["rdt-connect:bi"], runs=1, time_limit=5.0, workers=1, progress=False,
                           compare_ompl=True)
    assert "ompl:RRTConnect" in report.format_table() and "×" in report.format_table()
    log = tmp_path / "with_ompl.log"
    report.write_ompl_log(log)
    database = tmp_path / "with_ompl.db"
    subprocess.run([sys.executable, "-m", "ompl.ompl_benchmark_statistics", str(log), "-d", str(database)],
                   check=True, capture_output=True, cwd=tmp_path)
    names = {n for (n,) in sqlite3.connect(database).execute("SELECT name FROM plannerConfigs")}
    assert names == {"workbench_rdt-connect:bi", "ompl_RRTConnect", "ompl_PRM"}
    (info,) = sqlite3.connect(database).execute("SELECT setup FROM experiments").fetchone()
    assert "the same resolution as ours" in info               # the log states OMPL's motion checks
    report.write_json(tmp_path / "with_ompl.json")
    assert json.loads((tmp_path / "with_ompl.json").read_text())["ompl"][SCENE]["planners"]
