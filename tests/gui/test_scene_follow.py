"""The workspace follows the store: a write of the open scene by someone else (the REST API goes
through the same engine methods) is taken within a second, its own writes are no echo, and a
scene deleted elsewhere stays open without being stored again behind the user's back."""

from __future__ import annotations

import time

import numpy as np
import pytest

from workbench.gui.state import Workspace
from workbench.server.store import NotFoundError

SCENE = "kr16_cell_pillar"
COPY = "followed_cell"


@pytest.fixture
def engine(idle_engine):
    return idle_engine


@pytest.fixture
def workspace(engine):
    workspace = Workspace(engine, SCENE)
    workspace.save_as(COPY)
    yield workspace
    workspace.close()


def counting(workspace: Workspace, *topics: str) -> dict[str, int]:
    counts = dict.fromkeys(topics, 0)
    for topic in topics:
        workspace.on(topic, lambda topic=topic: counts.__setitem__(topic, counts[topic] + 1))
    return counts


def eventually(predicate, timeout: float = 2.0) -> float:
    started = time.monotonic()
    while not predicate():
        assert time.monotonic() - started < timeout, "not within the time"
        time.sleep(0.01)
    return time.monotonic() - started


def pillar(data) -> dict:
    return next(o for o in data["obstacles"] if o["name"] == "pillar")


def test_a_write_elsewhere_is_taken_within_a_second_and_keeps_the_pose(engine, workspace):
    workspace.set_pose(workspace.goal)
    shown = workspace.q.copy()
    counts = counting(workspace, "scene", "opened")
    data = engine.scene(COPY)["scene"]
    pillar(data)["position"] = [0.6, -0.5, 0.8]
    data["active_joints"] = ["A1", "A2"]
    engine.put_scene(COPY, data)
    took = eventually(lambda: counts["scene"] == 1)  # emitted once the whole change is in
    assert took < 1.0
    assert workspace.obstacle("pillar").position == [0.6, -0.5, 0.8]
    assert workspace.active == ["A1", "A2"]
    np.testing.assert_array_equal(workspace.q, shown)
    checker_pillar = next(o for o in workspace.world.checker.obstacles() if o.name == "pillar")
    np.testing.assert_allclose(checker_pillar.pose[:3, 3], [0.6, -0.5, 0.8])
    assert counts == {"scene": 1, "opened": 0}
    assert workspace.saved_data == engine.scene(COPY)["scene"]  # revert returns to that version


def test_its_own_writes_are_no_echo(engine, workspace):
    counts = counting(workspace, "scene", "saved")

    def move(data: dict) -> None:
        pillar(data)["position"] = [0.5, 0.5, 0.8]

    workspace.edit(move)
    assert counts == {"scene": 1, "saved": 0}
    assert not workspace.follow_store({COPY})
    time.sleep(0.3)
    assert counts == {"scene": 1, "saved": 0}


def test_another_robot_reopens_the_scene(engine, workspace):
    counts = counting(workspace, "opened")
    data = engine.scene("lwr_boxes")["scene"]
    data["name"] = COPY
    engine.put_scene(COPY, data)
    eventually(lambda: counts["opened"] == 1, timeout=10.0)
    assert workspace.world.robot.name != "kr16" and workspace.scene_id == COPY
    assert len(workspace.q) == workspace.world.robot.dof


def test_a_scene_deleted_elsewhere_stays_open_and_is_stored_again_only_by_save(engine, workspace):
    counts = counting(workspace, "catalogue")
    engine.delete_scene(COPY)
    eventually(lambda: workspace.detached)
    assert counts["catalogue"] >= 1

    def move(data: dict) -> None:
        pillar(data)["position"] = [0.4, 0.4, 0.8]

    workspace.edit(move)
    with pytest.raises(NotFoundError):
        engine.scene(COPY)
    workspace.save()
    assert pillar(engine.scene(COPY)["scene"])["position"] == [0.4, 0.4, 0.8]
    assert not workspace.detached


def test_other_scenes_only_refresh_the_list(engine, workspace):
    counts = counting(workspace, "catalogue", "scene")
    data = engine.scene(SCENE)["scene"]
    data["name"] = "another_cell"
    engine.create_scene(data)
    eventually(lambda: counts["catalogue"] >= 1)
    assert counts["scene"] == 0 and workspace.scene_id == COPY
