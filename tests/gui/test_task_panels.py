"""The pure parts of the Grasps, Tasks and Roadmaps tabs: the undivided task's scene data, the
segment table, a roadmap's edges from its adjacency arrays, and the ghosts' tool chain."""

from __future__ import annotations

import numpy as np

from workbench.gui.ghosts import tool_chain
from workbench.gui.panels.roadmaps import roadmap_segments
from workbench.gui.panels.tasks import segment_table, undivided
from workbench.model.robot import Robot


def test_undivided_drops_only_that_tasks_vias_and_segment_settings():
    data = {"tasks": [{"name": "a", "via": [{"j": 1.0}]}, {"name": "b", "via": [{"j": 2.0}]}],
            "extensions": {"task_segments": {"a": [{}, {}], "b": [{}, {}]}}}
    plain = undivided(data, "a")
    assert "via" not in plain["tasks"][0] and plain["tasks"][1]["via"] == [{"j": 2.0}]
    assert list(plain["extensions"]["task_segments"]) == ["b"]
    assert data["tasks"][0]["via"] == [{"j": 1.0}], "the caller's data must not change"


def test_segment_table_has_a_row_per_segment_or_one_for_an_undivided_plan():
    segment = {"name": "start → via 1", "planner": "rdt-connect", "dof": 7, "status": "success",
               "planning_time_s": 0.0123, "planner_time_s": 0.004, "collision_checks": 99, "path_length": 1.5}
    table = segment_table({"details": {"segments": [segment, dict(segment, name="via 1 → goal")]}})
    assert table.count("\n") == 3 and "| start → via 1 | rdt-connect | 7 | success | 12.3 | 4.0 | 99 | 1.50 |" in table
    whole = segment_table({"details": {}, "planner": "rdt-connect", "status": "timeout", "planning_time_s": 2.0,
                           "collision_checks": 5, "path_length": 0.0, "path": []})
    assert "start → goal (undivided)" in whole and "timeout" in whole and whole.count("\n") == 2


def test_roadmap_segments_lists_each_undirected_edge_once():
    vertices = np.zeros((3, 2))
    offsets = np.array([0, 2, 3, 4])        # 0-1, 0-2, 1-0, 2-0
    targets = np.array([1, 2, 0, 0])
    assert roadmap_segments(vertices, offsets, targets).tolist() == [[0, 1], [0, 2]]


def test_the_tool_chain_runs_from_the_root_to_the_tool():
    robot = Robot.load("kr16")
    tool = robot.links[-1]
    chain = tool_chain(robot, tool)
    names = [(robot.links[a], robot.links[b]) for a, b in chain]
    assert names[0][0] == robot.links[0] and names[-1][1] == tool
    assert all(names[i][1] == names[i + 1][0] for i in range(len(names) - 1))
