"""Stored roadmaps of the invariant scene (tasks/roadmaps.py)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from workbench.cli import main
from workbench.collision.obstacles import Obstacle
from workbench.collision.reference import ReferenceChecker
from workbench.planning.problem import Status
from workbench.scenes.files import load_scene
from workbench.scenes.world import build_world
from workbench.tasks.roadmaps import RoadmapError, build_roadmap, load_roadmap, read_roadmap, save_roadmap

START = {"A1": -0.6, "A2": -1.0, "A3": 0.9}
GOAL = {"A1": 0.6, "A2": -1.0, "A3": 0.9, "A5": 0.5}


def scene_file(tmp_path, block_position=(0.0, 1.1, 1.6), extra=None, resolution=None):
    obstacles = [{"name": "pillar", "shape": "box", "size": [0.25, 0.25, 2.0], "position": [1.0, 0.0, 1.0]},
                 {"name": "block", "shape": "box", "size": [0.3, 0.3, 0.3], "position": list(block_position)},
                 {"name": "part", "shape": "box", "size": [0.1, 0.1, 0.1], "position": [0.0, -1.0, 0.5],
                  "static": False}]
    obstacles += extra or []
    planner = {"planner": "prm-visibility"}
    if resolution is not None:
        planner["resolution"] = resolution
    data = {"version": 1, "name": "roadmap_test", "robot": {"urdf": "kr16"}, "obstacles": obstacles,
            "start": START, "goal": GOAL, "planner": planner}
    path = tmp_path / f"scene_{len(list(tmp_path.glob('scene_*')))}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


KEEP_OUT = [Obstacle.box("around_part", (0.4, 0.4, 0.4), (0.0, -1.0, 0.5))]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    folder = tmp_path_factory.mktemp("roadmap")
    world = build_world(load_scene(scene_file(folder)))
    stored = build_roadmap(world, samples=600, seed=3, keep_out=KEEP_OUT)
    path = save_roadmap(stored, folder / "cell.npz")
    return folder, world, stored, path


def test_saved_and_loaded_roadmap_answers_the_same_query_with_the_same_path(built):
    _, world, stored, path = built
    start, goal = world.configuration(START), world.configuration(GOAL)
    direct = stored.query(world, start, goal, seed=1)
    assert direct.solved, direct.message
    loaded = load_roadmap(path, world)
    assert loaded.vertices == stored.vertices and loaded.edges == stored.edges
    again = loaded.query(world, start, goal, seed=1)
    assert again.solved and np.array_equal(again.path, direct.path)
    assert again.samples == 0, "a loaded roadmap is not grown by a query"
    dense = world.local.densify(again.path)
    assert np.all(ReferenceChecker(world.checker).is_valid_batch(dense))


def test_the_roadmap_keeps_clear_of_keep_out_volumes(built):
    _, world, stored, _ = built
    from workbench.collision.checker import CollisionChecker
    from workbench.planning.local_planner import LocalPlanner

    keep_out = CollisionChecker(world.robot, KEEP_OUT, padding=world.checker.padding, self_collision=False)
    vertices = stored.roadmap.vertices[:stored.vertices]
    assert np.all(keep_out.is_valid_batch(vertices))
    local = LocalPlanner(world.space, keep_out)
    assert all(local.check_motion(vertices[a], vertices[b]) for a, b in stored.roadmap.edges())


def test_a_stale_roadmap_is_detected(built, tmp_path):
    _, _, _, path = built
    moved = build_world(load_scene(scene_file(tmp_path, block_position=(0.2, 1.1, 1.5))))
    with pytest.raises(RoadmapError, match=r"stale: static obstacles \['block'\] were added or moved"):
        load_roadmap(path, moved)
    finer = build_world(load_scene(scene_file(tmp_path, resolution=0.5)))
    with pytest.raises(RoadmapError, match="stale: resolution"):
        load_roadmap(path, finer)


def test_a_stale_roadmap_is_revalidated_against_only_what_changed(built, tmp_path):
    _, _, stored, path = built
    wall = [{"name": "new_wall", "shape": "box", "size": [0.05, 2.0, 2.0], "position": [-0.8, 0.0, 1.0]}]
    changed = build_world(load_scene(scene_file(tmp_path, extra=wall)))
    loaded = load_roadmap(path, changed, revalidate=True)
    note = loaded.notes[-1]
    assert note.startswith("re-validated against changed static obstacles ['new_wall']: dropped")
    dropped_vertices = int(note.split("dropped ")[1].split(" of")[0])
    assert loaded.vertices == stored.vertices - dropped_vertices
    from workbench.collision.checker import CollisionChecker

    wall_only = CollisionChecker(changed.robot, [o for o in changed.checker.obstacles() if o.name == "new_wall"],
                                 padding=changed.checker.padding, self_collision=False)
    assert np.all(wall_only.is_valid_batch(loaded.roadmap.vertices[:loaded.vertices]))
    result = loaded.query(changed, changed.configuration(START), changed.configuration(GOAL), seed=1)
    if result.solved:
        assert np.all(ReferenceChecker(changed.checker).is_valid_batch(changed.local.densify(result.path)))
    else:
        assert result.status is Status.NO_PATH_IN_ROADMAP


def test_a_file_cut_off_mid_write_is_never_loaded(built, tmp_path):
    _, world, _, path = built
    data = path.read_bytes()
    for cut in (len(data) // 3, len(data) - 10, 100):
        damaged = tmp_path / f"cut_{cut}.npz"
        damaged.write_bytes(data[:cut])
        with pytest.raises(RoadmapError, match="damaged or incomplete"):
            load_roadmap(damaged, world)
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0xFF
    bad = tmp_path / "flipped.npz"
    bad.write_bytes(bytes(flipped))
    with pytest.raises(RoadmapError, match="damaged"):
        read_roadmap(bad)


def test_roadmap_cli_build_info_query(tmp_path, capsys):
    scene = str(scene_file(tmp_path))
    target = str(tmp_path / "cli.npz")
    assert main(["roadmap", "build", scene, "--output", target, "--samples", "300", "--seed", "2"]) == 0
    assert "vertices" in capsys.readouterr().out
    assert main(["roadmap", "info", target]) == 0
    assert "prm-visibility" in capsys.readouterr().out
    code = main(["roadmap", "query", scene, target])
    out = capsys.readouterr().out
    assert code in (0, 2) and ("success" in out or "no_path_in_roadmap" in out)


def test_the_roadmaps_own_path_is_rechecked_against_obstacles_it_was_not_built_with(built, tmp_path):
    _, world, _, path = built
    start, goal = world.configuration(START), world.configuration(GOAL)
    plain = load_roadmap(path, world).query(world, start, goal, seed=1, shortcut=False)
    assert plain.solved and plain.details["rechecked_against"] == ["part"]
    assert np.all(ReferenceChecker(world.checker).is_valid_batch(world.local.densify(plain.path)))
    # a movable obstacle dropped onto the roadmap's path is found
    middle = plain.path[len(plain.path) // 2]
    tool = world.robot.fk(middle[None, :], world.base_pose)[0][-1][:3, 3]
    blocked = build_world(load_scene(scene_file(tmp_path)))
    blocked.checker.add_obstacle(Obstacle.sphere("dropped", 0.15, tool), layer="movable")
    result = load_roadmap(path, blocked).query(blocked, start, goal, seed=1, shortcut=False)
    assert result.status is Status.INVALID_PATH and "dropped" in result.details["rechecked_against"]
