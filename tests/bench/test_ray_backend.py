"""Benchmark sweeps on Ray: a sweep on a local Ray instance equals the process-pool sweep run by
run (everything but the times), with the same outputs; without Ray the error says how to get it."""

from __future__ import annotations

import csv
import json
import socket
import sys

import pytest

from workbench.bench.runs import RUN_FIELDS, run_benchmark
from workbench.cli import main

SCENES = ["kr16_cell_pillar", "lwr_boxes"]
PLANNERS = ["rdt-connect", "prm-visibility"]
RUNS, SEED = 3, 5
TIME_LIMIT = 20.0  # generous: each run takes milliseconds, so none times out on a busy machine
DETERMINISTIC = [f for f in RUN_FIELDS if f not in ("time_s", "planner_time_s")]


def sweep(**backend) -> object:
    return run_benchmark(SCENES, PLANNERS, runs=RUNS, seed=SEED, time_limit=TIME_LIMIT, workers=2, progress=False,
                         **backend)


@pytest.fixture(scope="module")
def pooled():
    return sweep()


@pytest.fixture(scope="module")
def on_ray(tmp_path_factory):
    import ray  # the test extra installs Ray: this test runs in CI, never skipped
    assert not ray.is_initialized()
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("RAY_USAGE_STATS_ENABLED", "0")
        report = sweep(backend="ray")
    assert not ray.is_initialized()  # the sweep started its local instance and shut it down
    return report


def _deterministic(report) -> list[tuple]:
    return [tuple(run[f] for f in DETERMINISTIC) for run in report.runs]


def test_a_ray_sweep_equals_the_pool_sweep_run_by_run(pooled, on_ray):
    assert len(on_ray.runs) == len(SCENES) * len(PLANNERS) * RUNS
    assert all(run["solved"] for run in pooled.runs), [r for r in pooled.runs if not r["solved"]]
    assert _deterministic(on_ray) == _deterministic(pooled)
    assert [r["seed"] for r in on_ray.runs_of(SCENES[1], PLANNERS[1])] == [SEED, SEED + 1, SEED + 2]
    assert all(run["time_s"] > 0 for run in on_ray.runs)
    assert on_ray.settings["backend"] == "ray" and on_ray.settings["workers"] == 2
    assert pooled.settings["backend"] == "pool"


def test_a_ray_sweep_writes_the_same_outputs(pooled, on_ray, tmp_path):
    for name, report in (("pool", pooled), ("ray", on_ray)):
        report.write_json(tmp_path / f"{name}.json")
        report.write_csv(tmp_path / f"{name}.csv")
        report.write_csv(tmp_path / f"{name}.summary.csv", summary=True)
    pool_json, ray_json = (json.loads((tmp_path / f"{name}.json").read_text()) for name in ("pool", "ray"))
    assert pool_json.keys() == ray_json.keys() and pool_json["settings"].keys() == ray_json["settings"].keys()
    for ours, theirs in zip(pool_json["summaries"], ray_json["summaries"]):
        assert (ours["scene"], ours["planner"], ours["successes"]) == (theirs["scene"], theirs["planner"],
                                                                      theirs["successes"])
        assert ours["path_length"] == theirs["path_length"] and ours["samples"] == theirs["samples"]
    pool_rows, ray_rows = (list(csv.DictReader((tmp_path / f"{name}.csv").open())) for name in ("pool", "ray"))
    assert [[row[f] for f in DETERMINISTIC] for row in pool_rows] == [[row[f] for f in DETERMINISTIC]
                                                                      for row in ray_rows]
    header = (tmp_path / "pool.summary.csv").read_text().splitlines()[0]
    assert (tmp_path / "ray.summary.csv").read_text().splitlines()[0] == header
    assert on_ray.format_table().splitlines()[0] == pooled.format_table().splitlines()[0]


def test_without_ray_the_error_names_the_extra(monkeypatch, capsys):
    from workbench.bench.ray_backend import RayMissingError

    monkeypatch.setitem(sys.modules, "ray", None)  # "import ray" now raises ImportError
    with pytest.raises(RayMissingError, match=r"pip install 'planning-workbench\[ray\]'"):
        run_benchmark(SCENES[:1], PLANNERS[:1], runs=1, backend="ray", progress=False)
    assert main(["bench", SCENES[0], "--runs", "1", "--backend", "ray"]) == 1
    assert "pip install 'planning-workbench[ray]'" in capsys.readouterr().err


class FakeRay:
    """Records how the sweep starts Ray."""

    def __init__(self):
        self.started, self.stopped = None, False

    def is_initialized(self) -> bool:
        return self.started is not None

    def init(self, **options) -> None:
        self.started = options

    def cluster_resources(self) -> dict:
        return {"CPU": 3.0}

    def shutdown(self) -> None:
        self.stopped = True


@pytest.mark.parametrize("environment, expected", [(None, "local"), ("ray://head:10001", "ray://head:10001")])
def test_without_an_address_a_new_local_instance_starts(monkeypatch, environment, expected):
    """Never a cluster Ray finds running on this machine (or one it remembers from a crash), unless
    RAY_ADDRESS names one."""
    from workbench.bench import ray_backend

    fake = FakeRay()
    monkeypatch.setattr(ray_backend, "require_ray", lambda: fake)
    monkeypatch.setattr(ray_backend, "_check_reachable", lambda address: None)
    if environment is None:
        monkeypatch.delenv("RAY_ADDRESS", raising=False)
    else:
        monkeypatch.setenv("RAY_ADDRESS", environment)
    with ray_backend.RayActors(workers=None, calls=10) as actors:
        assert fake.started["address"] == expected
        assert ("num_cpus" in fake.started) == (expected == "local")
        assert actors.workers == 3  # the cluster's CPUs
    assert fake.stopped


def test_backend_options_are_checked(capsys):
    with pytest.raises(ValueError, match="backend 'spark'"):
        run_benchmark(SCENES[:1], PLANNERS[:1], runs=1, backend="spark", progress=False)
    with pytest.raises(ValueError, match="only the Ray backend"):
        run_benchmark(SCENES[:1], PLANNERS[:1], runs=1, address="auto", progress=False)
    assert main(["bench", "checker", "--backend", "ray"]) == 1
    assert "bench checker does not use --backend" in capsys.readouterr().err


def test_an_unreachable_cluster_is_named_at_once(capsys):
    with socket.socket() as closed:  # a port nobody listens on
        closed.bind(("127.0.0.1", 0))
        port = closed.getsockname()[1]
    assert main(["bench", SCENES[0], "--runs", "1", "--backend", "ray", "--address", f"127.0.0.1:{port}"]) == 1
    assert f"cannot reach the Ray cluster at '127.0.0.1:{port}'" in capsys.readouterr().err
