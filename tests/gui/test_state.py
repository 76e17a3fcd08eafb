"""The workspace behind the 3D workbench: edits validated by the engine and persisted, built-in
scenes read-only, revert, the subset of the next plan, the collision indicator."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.gui.state import EditError, Workspace
from workbench.server.engine import Engine
from workbench.server.store import Store

SCENE = "kr16_cell_pillar"


@pytest.fixture
def engine(tmp_path):
    return Engine(Store(tmp_path / "data"), max_concurrent_jobs=1, warmup_scene=None)  # not started: no jobs here


def move(name: str, position: list[float]):
    def change(data: dict) -> None:
        next(o for o in data["obstacles"] if o["name"] == name)["position"] = position
    return change


def test_an_invalid_edit_changes_nothing(engine):
    workspace = Workspace(engine, SCENE)
    before = workspace.scene.model_dump()
    obstacles = [(o.name, o.pose.tolist()) for o in workspace.world.checker.obstacles()]

    def shrink(data: dict) -> None:
        next(o for o in data["obstacles"] if o["name"] == "wall_front")["size"] = [-0.3, 2.0, 2.0]

    with pytest.raises(EditError, match=r"obstacles\.1\.size\.0: .*greater than 0"):
        workspace.edit(shrink)
    assert workspace.scene.model_dump() == before
    assert [(o.name, o.pose.tolist()) for o in workspace.world.checker.obstacles()] == obstacles


def test_built_in_scenes_are_read_only_and_save_as_makes_an_editable_copy(engine):
    workspace = Workspace(engine, SCENE)
    workspace.edit(move("pillar", [0.7, -0.45, 0.8]))  # a working copy only
    assert engine.scene(SCENE)["scene"]["obstacles"][2]["position"] == [0.95, 0.35, 0.8]
    with pytest.raises(EditError, match="built-in and read-only"):
        workspace.save()
    workspace.save_as("my_cell")
    assert workspace.scene_id == "my_cell" and not workspace.builtin
    stored = engine.scene("my_cell")["scene"]
    assert next(o for o in stored["obstacles"] if o["name"] == "pillar")["position"] == [0.7, -0.45, 0.8]
    with pytest.raises(EditError, match="exists"):
        workspace.save_as("my_cell")


def test_user_scene_edits_are_stored_at_once_and_revert_restores_the_last_save(engine):
    workspace = Workspace(engine, SCENE)
    workspace.save_as("my_cell")
    workspace.edit(move("pillar", [0.5, 0.5, 0.8]))
    assert next(o for o in engine.scene("my_cell")["scene"]["obstacles"] if o["name"] == "pillar")["position"] \
        == [0.5, 0.5, 0.8]
    workspace.revert()
    assert next(o for o in engine.scene("my_cell")["scene"]["obstacles"] if o["name"] == "pillar")["position"] \
        == [0.95, 0.35, 0.8]
    assert workspace.obstacle("pillar").position == [0.95, 0.35, 0.8]


def test_moving_an_obstacle_into_the_robot_names_the_pair(engine):
    workspace = Workspace(engine, SCENE)
    assert workspace.contacts().valid
    tool = workspace.world.robot.fk(workspace.q[None, :], workspace.world.base_pose)[0]
    position = tool[workspace.world.robot.link_index["link_3"], :3, 3].tolist()
    workspace.edit(move("pillar", position))
    contacts = workspace.contacts()
    assert not contacts.valid and "pillar" in contacts.obstacles
    assert ("link_3", "pillar") in contacts.world_pairs
    assert not workspace.world.checker.is_valid(workspace.q)


def test_the_goal_keeps_the_start_on_locked_joints(engine):
    workspace = Workspace(engine, SCENE)
    goal = workspace.goal.copy()
    goal[3] = 1.0  # A4, about to be locked
    workspace.set_goal(goal)
    workspace.set_active(["A1", "A2", "A3"])
    data = workspace.problem_data()
    assert data["active_joints"] == ["A1", "A2", "A3"]
    assert data["goal"]["A4"] == data["start"]["A4"] and data["goal"]["A1"] == pytest.approx(0.01)
    with pytest.raises(EditError, match="at least one joint"):
        workspace.set_active([])
    assert workspace.active == ["A1", "A2", "A3"]
    assert np.isclose(workspace.goal[3], 1.0)  # the shown goal itself is kept
