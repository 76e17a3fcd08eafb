"""The scene files under scenes/ (docs/scenes.md): every one loads, builds and is usable; bad
scenes are rejected with the offending field named."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from workbench.paths import SCENES_DIR
from workbench.scenes.files import load_scene, save_scene
from workbench.scenes.schema import SceneError, parse_scene
from workbench.scenes.world import build_world

SCENES = sorted(p.stem for p in SCENES_DIR.glob("*.yaml"))


@pytest.fixture(scope="module")
def worlds():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = build_world(load_scene(name))
        return cache[name]

    return get


def configurations(world):
    """Every configuration a scene names: start, goal, goal set (but for grasps the scene
    declares blocked by its obstacles), task starts/goals/vias."""
    scene = world.scene
    blocked = set(scene.extensions.get("grasp_set", {}).get("blocked_goals", []))
    named = [("start", scene.start), ("goal", scene.goal)]
    named += [(f"goal_set[{i}]", spec) for i, spec in enumerate(scene.goal_set or []) if i not in blocked]
    for task in scene.tasks:
        named += [(f"{task.name}.start", task.start), (f"{task.name}.goal", task.goal)]
        named += [(f"{task.name}.via[{i}]", spec) for i, spec in enumerate(task.via)]
    return [(label, world.configuration(spec, label)) for label, spec in named if spec is not None]


def test_the_study_scenes_are_there():
    expected = {"kr16_cell_empty", "kr16_cell_pillar_scan", "kr16_cell_block", "kr16_explore_open",
                "kr16_explore_narrow", "justin_empty", "justin_wall_0.5", "justin_wall_1.0", "justin_plate",
                "justin_two_plates", "justin_workshop", "justin_grasp_cylinder", "justin_grasp_one_screwdriver",
                "justin_grasp_two_screwdrivers"}
    assert expected <= set(SCENES)


@pytest.mark.parametrize("name", SCENES)
def test_scene_loads_builds_and_its_configurations_are_free(name, worlds):
    world = worlds(name)
    assert world.scene.version == 1 and world.scene.name == name
    listed = configurations(world)
    assert listed, f"{name} names no configuration"
    in_collision = [label for label, q in listed if not world.checker.is_valid(q)]
    assert not in_collision, f"{name}: {in_collision} in collision"
    world.active_indices()  # the active joints resolve


@pytest.mark.parametrize("name", SCENES)
def test_scene_survives_a_save_load_round_trip(name, tmp_path):
    scene = load_scene(name)
    save_scene(scene, tmp_path / f"{name}.yaml")
    again = load_scene(tmp_path / f"{name}.yaml")
    assert again.model_dump() == scene.model_dump()


# ---------------------------------------------------------------------- specific scenes
@pytest.mark.parametrize("name", ["kr16_cell_empty", "kr16_cell_pillar_scan", "kr16_cell_block"])
def test_kr16_scan_trajectory_is_the_study_meander(name):
    from workbench.studies.scenes import scan_poses

    trajectory = load_scene(name).extensions["scan_trajectory"]
    lines = trajectory["lines"]
    assert len(lines) == 9 and trajectory["poses_per_line"] == 17 and trajectory["pose_count"] == 153
    heights = [line["from"][2] for line in lines]
    np.testing.assert_allclose(heights, np.linspace(1.8, 0.2, 9))
    for i, line in enumerate(lines):
        start, end = np.array(line["from"]), np.array(line["to"])
        assert np.linalg.norm(end - start) == pytest.approx(2.0)
        assert start[2] == end[2]
        if i:  # meander: each line starts where the previous one ended (side-wise)
            assert start[1] == pytest.approx(lines[i - 1]["to"][1])
    poses = scan_poses(trajectory)
    assert poses.shape == (153, 3)
    wall_x = trajectory["wall"]["point"][0]
    assert np.allclose(wall_x - poses[:, 0], trajectory["standoff"])


def test_kr16_obstacle_variants_block_scan_poses():
    """The pillar stands in the scan plane (a narrow part of each line), the block covers the
    right half of the wall (y < 0 seen from the robot) up to beyond the scan plane."""
    pillar = next(o for o in load_scene("kr16_cell_pillar_scan").obstacles if o.name == "pillar")
    trajectory = load_scene("kr16_cell_pillar_scan").extensions["scan_trajectory"]
    plane_x = trajectory["lines"][0]["from"][0]
    assert abs(pillar.position[0] - plane_x) < pillar.radius + 0.1 and pillar.length >= 1.6
    block = next(o for o in load_scene("kr16_cell_block").obstacles if o.name == "block")
    y_low, y_high = block.position[1] - block.size[1] / 2, block.position[1] + block.size[1] / 2
    assert (y_low, y_high) == pytest.approx((-1.0, 0.0))
    assert block.position[0] - block.size[0] / 2 < plane_x
    assert not any(o.name == "block" for o in load_scene("kr16_cell_empty").obstacles)


def _volume(box):
    return float(np.prod(np.subtract(box["max"], box["min"])))


def _inside(point, box):
    return all(lo <= p <= hi for p, lo, hi in zip(point, box["min"], box["max"]))


@pytest.mark.parametrize("name, size, centre_y", [("kr16_explore_open", (2, 2, 2), 0.0),
                                                   ("kr16_explore_narrow", (2, 1, 2), 0.1)])
def test_exploration_cells(name, size, centre_y):
    scene = load_scene(name)
    region = scene.extensions["exploration"]
    known, outer = region["known_free_box"], region["outer_box"]
    assert np.subtract(known["max"], known["min"]) == pytest.approx(size)
    assert (known["min"][1] + known["max"][1]) / 2 == pytest.approx(centre_y)
    # same outer extents for both variants; known region and unknown zones fill the outer box
    # (the front has no zone: the outer box starts at the known region's front face)
    assert outer == load_scene("kr16_explore_open").extensions["exploration"]["outer_box"]
    filled = _volume(known) + sum(_volume(b) for b in region["unknown_boxes"])
    assert filled == pytest.approx(_volume(outer))
    assert region["unknown_thickness"] == 0.5
    assert outer["max"][0] - known["max"][0] >= 0.5 and outer["max"][2] - known["max"][2] == pytest.approx(0.5)
    assert outer["min"][0] == pytest.approx(known["min"][0])  # nothing unknown in front
    # the hidden ground truth lies in unknown space, never in the known-free region
    assert scene.hidden_obstacles
    for obstacle in scene.hidden_obstacles:
        assert not _inside(obstacle.position, known), obstacle.name


JUSTIN_ABSTRACT = ["justin_empty", "justin_wall_0.5", "justin_wall_1.0", "justin_plate", "justin_two_plates"]


@pytest.mark.parametrize("name", JUSTIN_ABSTRACT)
def test_justin_abstract_scenes(name, worlds):
    world = worlds(name)
    robot = world.robot
    start, goal = world.configuration(world.scene.start), world.configuration(world.scene.goal)
    assert (start[robot.joint_index["base_x"]], start[robot.joint_index["base_y"]]) == (1.2, 1.0)
    moved = {robot.joint_names[i] for i in np.flatnonzero(start != goal)}
    assert moved and moved <= set(robot.groups["right_arm"])
    np.testing.assert_allclose(start[2:], robot.named_configurations["zero"][2:])


@pytest.mark.parametrize("name, distance", [("justin_wall_0.5", 0.5), ("justin_wall_1.0", 1.0)])
def test_justin_wall_distance(name, distance):
    wall = load_scene(name).obstacles[0]
    near_face = wall.position[0] + wall.size[0] / 2
    assert 1.2 - near_face == pytest.approx(distance)


def test_justin_two_plates_form_a_deep_shelf():
    plates = sorted(load_scene("justin_two_plates").obstacles, key=lambda o: o.position[2])
    assert len(plates) == 2
    assert plates[1].position[2] - plates[0].position[2] == pytest.approx(0.5)
    single = load_scene("justin_plate").obstacles[0]
    assert single.position == plates[1].position
    assert 1.4 < single.position[2] < 1.7  # shoulder height (1.48 m), above the stretched arm


def test_workshop_has_the_five_tasks(worlds):
    world = worlds("justin_workshop")
    robot = world.robot
    tasks = world.scene.tasks
    assert [t.name[0] for t in tasks] == ["1", "2", "3", "4", "5"]
    names = {o.name for o in world.scene.obstacles}
    assert {"table_a_top", "table_b_top", "shelf_145", "shelf_190", "deep_box_floor", "waste_bin",
            "tool_handle", "shelf_box", "sorting_box_divider_1"} <= names
    floor = next(o for o in world.scene.obstacles if o.name == "floor")
    assert floor.size[:2] == [3.4, 3.6]
    rest = robot.named_configurations["rest"]
    for task in tasks:
        start, goal = world.configuration(task.start), world.configuration(task.goal)
        arms = robot.indices(["right_arm_1", "right_arm_2", "left_arm_1", "left_arm_2"])
        np.testing.assert_allclose(start[arms], rest[arms])  # every task starts at rest
        assert not np.allclose(start, goal)
    # task 4 approaches via the goal with the right shoulder joint turned by 17 degrees
    task4 = tasks[3]
    goal, via = world.configuration(task4.goal), world.configuration(task4.via[0])
    difference = via - goal
    shoulder = robot.joint_index["right_arm_2"]
    assert np.degrees(abs(difference[shoulder])) == pytest.approx(17.0)
    assert np.count_nonzero(difference) == 1
    hand = robot.link_index["right_hand"]
    assert robot.fk(via[None])[0, hand, 2, 3] > robot.fk(goal[None])[0, hand, 2, 3]  # the hand is lifted


@pytest.mark.parametrize("name, blocked", [("justin_grasp_cylinder", 0), ("justin_grasp_one_screwdriver", 4),
                                           ("justin_grasp_two_screwdrivers", 9)])
def test_grasp_sets(name, blocked, worlds):
    world = worlds(name)
    goals = [world.configuration(spec) for spec in world.scene.goal_set]
    assert len(goals) == 15
    declared = world.scene.extensions["grasp_set"]["blocked_goals"]
    in_collision = [i for i, q in enumerate(goals) if not world.checker.is_valid(q)]
    assert in_collision == declared and len(declared) == blocked
    start = world.configuration(world.scene.start)
    active = set(world.active_indices().tolist())
    for q in goals:  # goals differ from the start only in the active joints
        assert set(np.flatnonzero(q != start).tolist()) <= active
    if name == "justin_grasp_two_screwdrivers":
        one = load_scene("justin_grasp_one_screwdriver").extensions["grasp_set"]["blocked_goals"]
        assert set(one) <= set(declared)


def test_generator_reproduces_the_justin_abstract_scenes():
    from workbench.studies.scenes import _round, justin_abstract_scenes

    for data, _ in justin_abstract_scenes():
        on_disk = yaml.safe_load((SCENES_DIR / f"{data['name']}.yaml").read_text())
        assert on_disk == _round({"version": 1, **data}), data["name"]


# ---------------------------------------------------------------------- bad scenes
def base_scene():
    return yaml.safe_load((SCENES_DIR / "justin_plate.yaml").read_text())


def test_unknown_joint_is_named():
    data = base_scene()
    data["goal"] = {"base_x": 1.2, "right_elbow": 0.3}
    world = build_world(parse_scene(data))
    with pytest.raises(SceneError, match=r"goal: unknown joint\(s\) \['right_elbow'\]"):
        world.configuration(world.scene.goal, "goal")


def test_unknown_robot_is_named():
    data = base_scene()
    data["robot"] = {"urdf": "asimo"}
    with pytest.raises(SceneError, match=r"robot\.urdf: unknown robot 'asimo'"):
        build_world(parse_scene(data))


def test_missing_box_size_is_named():
    data = base_scene()
    del data["obstacles"][0]["size"]
    with pytest.raises(SceneError, match=r"obstacles\.0.*'plate' \(box\) needs size"):
        parse_scene(data)


def test_version_2_is_rejected():
    data = base_scene()
    data["version"] = 2
    with pytest.raises(SceneError, match="unsupported version 2"):
        parse_scene(data)


def test_unknown_field_is_named():
    data = copy.deepcopy(base_scene())
    data["obstacle"] = []
    with pytest.raises(SceneError, match="obstacle"):
        parse_scene(data)


@pytest.mark.parametrize("file, content, message", [
    ("part.stl", None, "mesh file 'part.stl' not found"),
    ("part.obj", b"v 0 0 0\nv 1 0 0\nf 1 2 7\n", "cannot read mesh file 'part.obj'"),
    ("part.stl", b"\x00\x01 not a mesh \xff" * 10, "mesh file 'part.stl' holds no triangles"),
    ("part.stl", b"solid empty\nendsolid empty\n", "mesh file 'part.stl' holds no triangles"),
])
def test_a_mesh_that_cannot_be_used_is_named(tmp_path, file, content, message):
    """A clear error naming the obstacle and the file as the scene gives it (not a server path)."""
    if content is not None:
        (tmp_path / file).write_bytes(content)
    data = base_scene()
    data["obstacles"].append({"name": "part", "shape": "mesh", "mesh": file, "position": [3.0, 3.0, 0.5]})
    with pytest.raises(SceneError, match=rf"obstacle 'part': ({message})"):
        build_world(parse_scene(data, folder=tmp_path))
