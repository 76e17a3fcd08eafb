"""First contact on a new machine (docs/architecture.md, "Compiled kernels"): with an empty
compile cache the first command prepares the compiled kernels under a progress line and then
succeeds, its planning time without the compile; one preparation compiles each kernel for one
signature, and it serves every robot, world and feature (nothing compiles after it). Each test
runs the product in a new process with compile caches of its own (a cold start compiles for
about half a CPU-minute)."""

from __future__ import annotations

import collections
import json
import os
import subprocess
import sys
from pathlib import Path

COLD_TIMEOUT_S = 1800   # a cold compile on a very busy machine


def fresh_caches(folder: Path) -> dict:
    return dict(os.environ, NUMBA_CACHE_DIR=str(folder / "numba"), WORKBENCH_CACHE=str(folder / "workbench"))


def test_a_new_machine_plans_at_once_and_one_preparation_serves_everything(tmp_path):
    """1. ``workbench plan`` with empty caches: prepares under a progress line, then succeeds.
    2. In a second process on those caches, ``workbench.prepare()`` loads that and compiles
    what a plan did not need (voxel checks, ray casting); after it, plans on five robots and
    features, a roadmap, a free ratio, a scan and an exploration compile nothing. 3. numba's
    cache then holds one compiled signature per kernel (one file each), two for the batch
    loop (with and without a voxel grid, docs/architecture.md)."""
    env = fresh_caches(tmp_path)
    done = subprocess.run([sys.executable, "-m", "workbench.cli", "plan", "kr16_cell_pillar", "--json"],
                          env=env, capture_output=True, text=True, timeout=COLD_TIMEOUT_S, check=False)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["status"] == "success"
    # warm this plan takes milliseconds and the compile before it tens of seconds: the clock
    # started after the compile
    assert result["planning_time_s"] < 1.0
    assert "preparing the planner (first run only)" in done.stderr
    assert "prepared the planner in" in done.stderr and "5 of 5 steps compiled" in done.stderr

    again = subprocess.run([sys.executable, "-m", "workbench.cli", "plan", "kr16_cell_pillar"],
                           env=env, capture_output=True, text=True, timeout=600, check=False)
    assert again.returncode == 0 and again.stdout.startswith("rdt-connect: success")
    assert again.stderr == ""     # a warm start loads the kernels silently

    after = subprocess.run([sys.executable, "-c", AFTER_PREPARATION], env=env, capture_output=True, text=True,
                           timeout=COLD_TIMEOUT_S, check=False)
    assert after.returncode == 0, after.stderr
    report = json.loads(after.stdout.splitlines()[-1])
    assert report["compiled"] == [0, 0, 0, 0, 0, report["compiled"][5], report["compiled"][6]]
    assert all(report["compiled"][5:]), "voxel checks and ray casting were not needed by the plan"
    assert report["statuses"] == ["success"] * 5
    assert report["compiles"] == [], "planning after the preparation compiled again"

    # numba's cache: <module>.<kernel>-<line>.py311.<n>.nbc, one file per compiled signature
    cached = collections.Counter(path.name.split("-")[0] for path in (tmp_path / "numba").rglob("*.nbc"))
    assert len(cached) >= 50, f"numba's cache files are not where they were: {sorted(cached)[:5]}"
    assert {name: count for name, count in cached.items() if count != 1} == {"kernels._classify_rows": 2}


AFTER_PREPARATION = """
import json, sys
from numba.core import event

import workbench
reports = workbench.prepare()
compiles = []


class Listener(event.Listener):
    def on_start(self, data):
        compiles.append(data.data["dispatcher"].py_func.__qualname__)

    def on_end(self, data):
        pass


event.register("numba:compile", Listener())

from workbench.analysis.cspace import free_ratio
from workbench.bench.panda import generate_scene
from workbench.exploration.loop import ExploreOptions, explore
from workbench.exploration.scan import run_scan
from workbench.scenes.world import build_world
from workbench.tasks.roadmaps import build_roadmap

statuses = [workbench.plan("kr16_cell_pillar").status.value,
            workbench.plan("lwr_boxes", planner="prm-visibility", time_limit=5).status.value,
            workbench.plan("justin_grasp_cylinder", planner="rdtprm", time_limit=10).status.value,
            workbench.plan("justin_workshop", task="4_shelf_box", time_limit=10).status.value,
            workbench.plan(generate_scene("table", 0)).status.value]
world = build_world(workbench.load_scene("justin_wall_0.5"))
free_ratio(world, "no_hands", samples=500)
build_roadmap(world, samples=50, time_limit=5)
run_scan(build_world(workbench.load_scene("kr16_cell_pillar_scan")))
explore(build_world(workbench.load_scene("kr16_explore_narrow")),
        ExploreOptions(iterations=1, candidates=10, visits=1))
print(json.dumps({"compiled": [r.compiled for r in reports], "compiles": compiles, "statuses": statuses}))
"""
