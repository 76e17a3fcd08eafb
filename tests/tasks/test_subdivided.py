"""Subdivided tasks through intermediate configurations (tasks/subdivided.py, scenes/request.py)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

import workbench
from workbench.cli import main
from workbench.collision.reference import ReferenceChecker
from workbench.planning.problem import Status
from workbench.scenes.files import load_scene
from workbench.scenes.request import PlanSettings, resolve_plan_request
from workbench.scenes.schema import SceneError
from workbench.scenes.world import build_world
from workbench.tasks.subdivided import approach_configuration

START = {"A1": -0.6, "A2": -1.0, "A3": 0.9, "A5": 0.4}
VIA = {"A1": 0.0, "A2": -1.6, "A3": 0.3, "A5": 0.4}
GOAL = {"A1": 0.6, "A2": -1.1, "A3": 1.0, "A5": 0.4}


def scene_file(tmp_path, via_in_collision=None, segments=None):
    tasks = [{"name": "chain", "start": START, "goal": GOAL, "via": [VIA], "active_joints": "positioning"}]
    if via_in_collision is not None:
        tasks.append({"name": "blocked", "start": START, "goal": GOAL, "via": [via_in_collision]})
    data = {"version": 1, "name": "chain_test", "robot": {"urdf": "kr16"},
            "obstacles": [{"name": "pillar", "shape": "box", "size": [0.25, 0.25, 2.0], "position": [1.0, 0.0, 1.0]},
                          {"name": "block", "shape": "box", "size": [0.3, 0.3, 0.3], "position": [0.0, 1.1, 1.6]}],
            "planner": {"planner": "rdt-connect", "time_limit": 20.0},
            "tasks": tasks}
    if segments is not None:
        data["extensions"] = {"task_segments": {"chain": segments}}
    path = tmp_path / "chain.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def colliding_configuration(world) -> dict:
    """A configuration of the arm inside the pillar (found by scanning A1/A2)."""
    for a1 in np.linspace(-0.4, 0.4, 9):
        for a2 in np.linspace(-1.2, 0.2, 15):
            q = world.robot.configuration({"A1": float(a1), "A2": float(a2), "A3": 0.9, "A5": 0.4})
            if not world.checker.is_valid(q):
                return {"A1": float(a1), "A2": float(a2), "A3": 0.9, "A5": 0.4}
    raise AssertionError("no colliding configuration found")


SEGMENTS = [{"planner": "rdt-connect", "sampler": "halton", "active_joints": "positioning"},
            {"planner": "rdt-visibility", "active_joints": ["A1", "A2", "A3", "A5"]}]


def test_a_task_is_planned_through_its_via_with_per_segment_settings(tmp_path):
    scene = load_scene(scene_file(tmp_path, segments=SEGMENTS))
    world = build_world(scene)
    result = workbench.plan(scene, task="chain", seed=1, world=world)
    assert result.solved, result.message
    segments = result.details["segments"]
    assert [s["name"] for s in segments] == ["start → via 1", "via 1 → goal"]
    assert [s["planner"] for s in segments] == ["rdt-connect", "rdt-visibility"]
    assert [s["sampler"] for s in segments] == ["halton", "uniform"]
    assert segments[0]["dof"] == 3 and segments[1]["dof"] == 4
    assert all(s["status"] == "success" and s["collision_checks"] > 0 and s["planning_time_s"] > 0 for s in segments)
    assert result.collision_checks >= sum(s["collision_checks"] for s in segments)
    start, via, goal = (world.configuration(c) for c in (START, VIA, GOAL))
    path = result.path
    assert np.any(np.all(np.abs(path - via) <= 1e-12, axis=1)), "the path passes through the via configuration"
    reference = ReferenceChecker(world.checker)
    dense = world.local.densify(path)
    assert np.all(reference.is_valid_batch(dense))
    np.testing.assert_allclose(path[0], start)
    np.testing.assert_allclose(path[-1], goal)
    # inactive joints never change: A4 and A6 in both segments, A5 in the first
    assert np.all(dense[:, [3, 5]] == start[[3, 5]])
    cut = int(np.flatnonzero(np.all(np.abs(path - via) <= 1e-12, axis=1))[0])
    assert np.all(world.local.densify(path[:cut + 1])[:, 4] == start[4])


def test_no_via_plans_undivided(tmp_path):
    scene = load_scene(scene_file(tmp_path, segments=SEGMENTS))
    result = workbench.plan(scene, task="chain", seed=1, use_via=False)
    assert result.solved and "segments" not in result.details
    request = resolve_plan_request(scene, PlanSettings(task="chain", use_via=False))
    assert not request.divided and request.planner == "rdt-connect"


def test_a_via_in_collision_fails_naming_it(tmp_path):
    world = build_world(load_scene(scene_file(tmp_path)))
    scene = load_scene(scene_file(tmp_path, via_in_collision=colliding_configuration(world)))
    result = workbench.plan(scene, task="blocked")
    assert result.status is Status.INVALID_GOAL
    assert result.message == "task blocked: via 1 is in collision"
    assert len(result.path) == 0


def test_bad_segment_settings_are_rejected(tmp_path):
    with pytest.raises(SceneError, match=r"task_segments.chain.1: unknown setting\(s\) \['planer'\]"):
        workbench.plan(load_scene(scene_file(tmp_path, segments=[{}, {"planer": "rdt-connect"}])), task="chain")
    with pytest.raises(SceneError, match="give a list of 2 mappings"):
        workbench.plan(load_scene(scene_file(tmp_path, segments=[{}])), task="chain")
    with pytest.raises(SceneError, match=r"task_segments.chain.0.sampler: unknown sampler 'sobol'"):
        workbench.plan(load_scene(scene_file(tmp_path, segments=[{"sampler": "sobol"}, {}])), task="chain")


def test_approach_configuration(tmp_path):
    world = build_world(load_scene(scene_file(tmp_path)))
    goal = world.configuration(GOAL)
    raised = approach_configuration(world, goal, {"A2": -0.2})
    assert raised[1] == pytest.approx(goal[1] - 0.2) and np.all(np.delete(raised, 1) == np.delete(goal, 1))
    with pytest.raises(SceneError, match="A2 = .* is outside its limits"):
        approach_configuration(world, goal, {"A2": -10.0})
    inside = world.configuration(colliding_configuration(world))
    with pytest.raises(SceneError, match="approach: the configuration is in collision"):
        approach_configuration(world, inside, {"A6": 0.0})


def test_cli_plans_the_chain_and_undivided(tmp_path, capsys):
    path = str(scene_file(tmp_path, segments=SEGMENTS))
    assert main(["plan", path, "--task", "chain", "--seed", "2"]) == 0
    out = capsys.readouterr().out
    assert "start → via 1" in out and "via 1 → goal" in out
    assert main(["plan", path, "--task", "chain", "--no-via", "--seed", "2"]) == 0
    assert "via 1" not in capsys.readouterr().out


def test_scene_tasks_lists_segments_for_a_viewer(tmp_path):
    from workbench.tasks.subdivided import scene_tasks

    world = build_world(load_scene(scene_file(tmp_path, segments=SEGMENTS)))
    (task,) = scene_tasks(world)
    assert task["name"] == "chain" and len(task["via"]) == 1
    np.testing.assert_allclose(task["via"][0], world.configuration(VIA))
    assert [s["planner"] for s in task["segments"]] == ["rdt-connect", "rdt-visibility"]
    assert task["segments"][0]["active_joints"] == ["A1", "A2", "A3"]
