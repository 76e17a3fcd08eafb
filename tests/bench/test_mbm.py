"""``workbench bench mbm``: generated problems written and read in MotionBenchMaker's format,
every returned path re-checked by plain fcl, and the table."""

from __future__ import annotations

import importlib.util
import json
import re

import numpy as np
import pytest
import yaml

from workbench.bench import mbm
from workbench.cli import main
from workbench.collision.reference import ReferenceChecker
from workbench.scenes.moveit import matrix_quaternion, quaternion_matrix
from workbench.scenes.world import build_world


@pytest.fixture(scope="module")
def box_problem():
    return mbm.generate_problem("box", 1, seed=0)


def test_problems_are_seeded_with_a_free_start_and_a_grasp_goal(box_problem):
    assert mbm.generate_problem("box", 1, seed=0).scene.model_dump() == box_problem.scene.model_dump()
    assert mbm.generate_problem("box", 2, seed=0).scene.model_dump() != box_problem.scene.model_dump()
    scene = box_problem.scene
    world = build_world(scene)
    start, goal = world.configuration(scene.start), world.configuration(scene.goal)
    assert world.checker.is_valid(start) and world.checker.is_valid(goal)
    assert world.space.distance(start, goal) > world.space.resolution
    assert sorted(scene.goal) == [f"panda_joint{i}" for i in range(1, 8)]
    tool = world.robot.fk(goal[None, :], world.base_pose)[0, world.robot.link_index[mbm.TOOL_LINK]]
    assert tool[:3, 2] @ [0.0, 0.0, -1.0] > 0.99                      # the hand points down into the box
    objects = [o for o in scene.obstacles if o.name.startswith("object")]
    gaps = [tool[2, 3] - (o.position[2] + o.size[2] / 2) for o in objects
            if np.hypot(*(tool[:2, 3] - o.position[:2])) < 0.01]
    assert gaps and min(gaps) == pytest.approx(mbm.STANDOFF, abs=0.005)  # 5 cm above an object's top
    with pytest.raises(ValueError, match="unknown scenario 'kitchen'"):
        mbm.generate_problem("kitchen", 1)


def test_files_round_trip_in_motion_bench_makers_format(box_problem, tmp_path):
    files = mbm.write_problem(box_problem, tmp_path)
    assert files.scene == tmp_path / "box" / "scene0001.yaml" and files.request == tmp_path / "box" / "request0001.yaml"
    message = yaml.safe_load(files.scene.read_text())
    first = message["world"]["collision_objects"][0]
    assert first["header"]["frame_id"] == "panda_link0"                  # the robot's root link
    assert len(first["pose"]["position"]) == 3 and len(first["pose"]["orientation"]) == 4   # lists
    assert "panda_finger_joint2" in message["robot_state"]["joint_state"]["name"]  # the mimic joint, as MoveIt
    request = yaml.safe_load(files.request.read_text())
    assert request["group_name"] == "panda_arm"

    scene, warnings = mbm.read_problem(files)
    original = box_problem.scene
    assert [o.name for o in scene.obstacles] == [o.name for o in original.obstacles]
    for read, written in zip(scene.obstacles, original.obstacles):
        assert read.shape == written.shape and read.size == pytest.approx(written.size)
        assert read.pose() == pytest.approx(written.pose(), abs=1e-9)
    fingers = {"panda_finger_joint1": original.start["panda_finger_joint1"]}    # MoveIt: kept from the start
    assert scene.goal == pytest.approx({**original.goal, **fingers})
    assert scene.start == pytest.approx(original.start)
    assert scene.active_joints == "panda_arm"
    assert any("'panda_finger_joint2' left out" in w for w in warnings)


def test_quaternions_of_rotations_round_trip():
    rng = np.random.default_rng(4)
    rotations = [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])]
    for q in rng.normal(size=(50, 4)):
        rotations.append(quaternion_matrix(*(q / np.linalg.norm(q))))
    for R in rotations:                               # includes the half turns, where w = 0
        assert quaternion_matrix(*matrix_quaternion(R)) == pytest.approx(R, abs=1e-12)


def _colliding_configuration(world, reference, rng):
    """A configuration of the arm that plain fcl finds in collision, with free ends on a line through it."""
    start = world.configuration(world.scene.start)
    arm = world.active_indices()
    for _ in range(5000):
        q = start.copy()
        q[arm] = rng.uniform(world.space.lower[arm], world.space.upper[arm])
        if reference.is_valid(q):
            continue
        direction = np.zeros_like(q)
        direction[arm] = rng.normal(size=len(arm))
        for step in np.linspace(0.02, 0.5, 25):
            a, b = q - step * direction, q + step * direction
            if world.space.contains(a) and world.space.contains(b) and reference.is_valid(a) and reference.is_valid(b):
                return a, q, b
    raise AssertionError("no colliding configuration between free ones found")


def test_the_recheck_finds_collisions_between_free_points(box_problem):
    world = build_world(box_problem.scene)
    reference = ReferenceChecker(world.checker, padding=0.0)
    a, _, b = _colliding_configuration(world, reference, np.random.default_rng(0))
    resolution = world.space.resolution / mbm.RECHECK_DIVISOR
    assert mbm.colliding_points(reference, world.space, np.array([a, b]), resolution) > 0
    assert mbm.colliding_points(reference, world.space, np.array([a, a]), resolution) == 0


def test_every_path_is_rechecked_and_a_colliding_one_is_counted(monkeypatch):
    checked = []
    colliding_points = mbm.colliding_points
    plan_ours = mbm.plan_ours

    def counting(reference, space, path, resolution):
        checked.append((len(path), resolution))
        return colliding_points(reference, space, path, resolution)

    def injected(files, time_limit, seed, label=mbm.OURS):   # ours, its path replaced by one through an obstacle
        record, path, world = plan_ours(files, time_limit, seed, label)
        reference = ReferenceChecker(world.checker, padding=0.0)
        a, _, b = _colliding_configuration(world, reference, np.random.default_rng(seed))
        return record, np.array([path[0], a, b, path[-1]]), world

    monkeypatch.setattr(mbm, "colliding_points", counting)
    monkeypatch.setattr(mbm, "plan_ours", injected)
    ompl = importlib.util.find_spec("ompl") is not None
    report = mbm.run_mbm_benchmark(problems=1, time_limit=2.0, scenarios=("box",), ompl=ompl)
    runs = report["runs"]
    planners = [mbm.OURS, mbm.OURS_REPEATED] + ([mbm.OMPL, mbm.OMPL_PLAIN_FCL] if ompl else [])
    assert [r["planner"] for r in runs] == planners
    assert len(checked) == sum(r["solved"] for r in runs) == len(planners)         # every returned path
    assert {resolution for _, resolution in checked} == {report["settings"]["recheck_resolution"]}
    assert report["settings"]["recheck_resolution"] == report["settings"]["planner_resolution"] / 4
    ours = next(r for r in runs if r["planner"] == mbm.OURS)
    assert ours["colliding_points"] > 0 and not ours["path_valid"]
    invalid = {(s["scenario"], s["planner"]): s["invalid_paths"] for s in report["summaries"]}
    assert invalid[("box", mbm.OURS)] == invalid[("all", mbm.OURS)] == invalid[("box", mbm.OURS_REPEATED)] == 1
    if ompl:
        assert invalid[("box", mbm.OMPL)] == invalid[("box", mbm.OMPL_PLAIN_FCL)] == 0
        assert "the same resolution as ours" in report["settings"]["ompl_motion_check"]


def test_the_table_has_its_columns_and_states_both_resolutions(tmp_path, capsys):
    assert main(["bench", "mbm", "--problems", "1", "--no-ompl", "--time-limit", "2", "--output", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    header = next(line for line in text.splitlines() if line.startswith("scenario"))
    assert re.split(r"\s{2,}", header.strip()) == list(mbm.COLUMNS)
    rows = [tuple(line.split()[:2]) for line in text.splitlines()[text.splitlines().index(header) + 2:]]
    assert rows == [(scenario, planner) for scenario in [*mbm.SCENARIOS, "all"]
                    for planner in (mbm.OURS, mbm.OURS_REPEATED)]
    assert "re-checked by plain fcl at 0.25 metric units (planner: 1)" in text
    for scenario in mbm.SCENARIOS:
        assert (tmp_path / scenario / "scene0001.yaml").is_file() and (tmp_path / scenario / "request0001.yaml").is_file()
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["settings"]["ompl_motion_check"] is None
    assert [r["planner"] for r in results["runs"]] == [mbm.OURS, mbm.OURS_REPEATED] * len(mbm.SCENARIOS)
    repeated = [r for r in results["runs"] if r["planner"] == mbm.OURS_REPEATED]
    assert all(r["setup_s"] - r["import_s"] < 0.005 for r in repeated)     # the world was kept warm


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError, match="problems must be at least 1"):
        mbm.run_mbm_benchmark(problems=0, ompl=False)
    with pytest.raises(ValueError, match="time_limit must be positive"):
        mbm.run_mbm_benchmark(problems=1, time_limit=0.0, ompl=False)


def test_the_writer_refuses_what_a_planning_scene_cannot_hold(box_problem):
    from workbench.scenes.moveit import planning_scene_message
    from workbench.scenes.schema import SceneError, parse_scene

    data = box_problem.scene.model_dump(mode="json", exclude_none=True)
    capsule = {"name": "pill", "shape": "capsule", "radius": 0.05, "length": 0.2, "position": [0.5, 0.0, 0.5]}
    with pytest.raises(SceneError, match="obstacle 'pill': a capsule is not written"):
        planning_scene_message(parse_scene({**data, "obstacles": [capsule]}), dict(box_problem.scene.start))
    moved = {**data, "robot": {"urdf": "panda", "base_position": [0.0, 0.0, 0.1]}}
    with pytest.raises(SceneError, match="robot base is at the origin"):
        planning_scene_message(parse_scene(moved), dict(box_problem.scene.start))
