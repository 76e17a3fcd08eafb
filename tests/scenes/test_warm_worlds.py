"""Worlds kept warm (workbench/scenes/world.py warm_world): a second request on a scene reuses its
world (robot, meshes, collision models) by fingerprint, also with another start or planner; a
different obstacle, padding or resolution gets a world of its own; a thread never shares one;
and plans on a kept world equal plans on a fresh one."""

from __future__ import annotations

import threading

import workbench
from workbench.scenes.world import build_world, warm_world, world_fingerprint


def test_a_scene_reuses_its_world_and_a_changed_one_does_not():
    scene = workbench.load_scene("kr16_cell_pillar")
    first = warm_world(scene)
    assert warm_world(scene).checker is first.checker
    other_problem = scene.model_copy(update={"start": {"A1": 0.3}, "planner": scene.planner.model_copy(
        update={"planner": "rdt-classic", "seed": 5})})
    shared = warm_world(other_problem)
    assert shared.checker is first.checker and shared.scene is other_problem
    moved = scene.model_copy(update={"obstacles": [scene.obstacles[0].model_copy(update={"position": [0.9, 0.0, 1.0]}),
                                                   *scene.obstacles[1:]]})
    padded = scene.model_copy(update={"planner": scene.planner.model_copy(update={"padding": 0.05})})
    for changed in (moved, padded):
        assert world_fingerprint(changed) != world_fingerprint(scene)
        assert warm_world(changed).checker is not first.checker


def test_threads_do_not_share_a_world():
    scene = workbench.load_scene("kr16_cell_pillar")
    mine = warm_world(scene)
    theirs = []
    thread = threading.Thread(target=lambda: theirs.append(warm_world(scene)))
    thread.start()
    thread.join()
    assert theirs[0].checker is not mine.checker


def test_a_plan_on_a_kept_world_equals_one_on_a_fresh_world():
    scene = workbench.load_scene("kr16_cell_pillar")
    for seed in range(3):
        kept = workbench.plan(scene, seed=seed)
        fresh = workbench.plan(scene, seed=seed, world=build_world(scene))
        assert (kept.status, kept.collision_checks, kept.path.tolist()) == \
            (fresh.status, fresh.collision_checks, fresh.path.tolist())


def test_scenes_of_one_robot_share_its_model_and_a_changed_robot_file_is_loaded_again(tmp_path):
    """Two scenes of one robot (a built-in one, from scene folders anywhere) share its model and
    its fcl geometries, each world with checkers of its own; a robot file that changes (a new
    time stamp beside the URDF) is loaded again."""
    import os
    import shutil

    from workbench.collision.checker import robot_geometries
    from workbench.paths import REPO_ROOT
    from workbench.scenes.schema import parse_scene

    pillar, block = workbench.load_scene("kr16_cell_pillar"), workbench.load_scene("kr16_cell_block")
    elsewhere = parse_scene(pillar.model_dump(mode="json", exclude_none=True), folder=tmp_path)
    a, b, c = build_world(pillar), build_world(block), build_world(elsewhere)
    assert a.robot is b.robot is c.robot and a.checker is not b.checker
    assert robot_geometries(a.robot) is robot_geometries(b.robot)

    shutil.copytree(REPO_ROOT / "robots" / "lwr", tmp_path / "lwr")
    urdf = next((tmp_path / "lwr").glob("*.urdf"))
    data = workbench.load_scene("lwr_boxes").model_dump(mode="json", exclude_none=True)
    own = parse_scene({**data, "robot": {**data["robot"], "urdf": f"lwr/{urdf.name}"}}, folder=tmp_path)
    first = build_world(own)
    assert build_world(own).robot is first.robot
    stamp = urdf.stat().st_mtime_ns + 10**9
    os.utime(urdf, ns=(stamp, stamp))
    assert build_world(own).robot is not first.robot
