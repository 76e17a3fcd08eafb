"""The pure parts of the Grasps, Tasks and Roadmaps tabs: the segment table, a roadmap's edges
from its adjacency arrays, a roadmap query's summary, the ghosts (tool chain, two scene nodes
for any number of configurations) and the path playback's spacing."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.gui.fields import Invalid
from workbench.gui.ghosts import Ghosts, tool_chain
from workbench.gui.panels.grasps import Qualities, fate_table
from workbench.gui.panels.roadmaps import roadmap_answer, roadmap_segments
from workbench.gui.panels.tasks import segment_table
from workbench.gui.playback import path_positions
from workbench.gui.robot_view import tool_link
from workbench.model.robot import Robot
from workbench.scenes.schema import parse_scene
from workbench.scenes.world import build_world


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


def test_a_roadmap_answer_says_the_query_time_and_what_re_validation_dropped():
    result = {"status": "success", "planning_time_s": 0.0042, "path_length": 12.0, "path": [[0.0], [1.0]],
              "details": {"planner_time_s": 0.0009, "roadmap": {"vertices": 12, "edges": 11, "notes": [
                  "2 intermediate configurations were in collision",
                  "re-validated against changed static obstacles ['block']: dropped 1 of 13 vertices and 1 edges"]}}}
    text = roadmap_answer(result)
    assert "in 4.2 ms (graph search 0.9 ms)" in text and "roadmap 12 vertices, 11 edges" in text
    assert text.endswith("dropped 1 of 13 vertices and 1 edges") and "intermediate" not in text
    result["details"]["roadmap"]["notes"] = []
    assert roadmap_answer(result).endswith("no re-validation: the roadmap matched the scene")


class RecordingScene:
    """viser's scene API as far as the ghosts use it: the nodes added, by name."""

    def __init__(self):
        self.nodes = {}

    def _add(self, name, **data):
        scene = self

        class Node:
            def remove(self):
                del scene.nodes[name]

        self.nodes[name] = data
        return Node()

    def add_line_segments(self, name, points, colors, **_):
        return self._add(name, points=points, colors=colors)

    def add_point_cloud(self, name, points, colors, **_):
        return self._add(name, points=points, colors=colors)


def test_ghosts_draw_only_the_moving_chain_in_two_nodes():
    world = build_world(parse_scene({"version": 1, "name": "ghosts", "robot": {"urdf": "kr16"}, "obstacles": []}))
    robot = world.robot
    reference = np.zeros(robot.dof)
    configurations = np.zeros((5, robot.dof))
    configurations[:, robot.joint_names.index("A3")] = np.linspace(0.1, 0.5, 5)  # A1, A2 and their links stay
    scene = RecordingScene()
    ghosts = Ghosts(scene, "/test/ghosts")
    tools = ghosts.show(world, configurations, reference)
    assert sorted(scene.nodes) == ["/test/ghosts/skeletons", "/test/ghosts/tools"]
    expected = robot.fk(configurations, world.base_pose)[:, robot.link_index[tool_link(robot)], :3, 3]
    np.testing.assert_allclose(tools, expected)
    bones = scene.nodes["/test/ghosts/skeletons"]["points"]
    chain = len(tool_chain(robot, tool_link(robot)))
    assert 0 < len(bones) < 5 * chain and len(bones) % 5 == 0, "the links that do not move are left out"
    ghosts.clear()
    assert not scene.nodes


def test_path_positions_are_evenly_spaced_in_c_space():
    path = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0]])
    dense, fractions = path_positions(path, 5)
    np.testing.assert_allclose(fractions, [0, 0.25, 0.5, 0.75, 1])
    np.testing.assert_allclose(dense, [[0, 0], [1, 0], [2, 0], [3, 0], [3, 1]])


@pytest.mark.parametrize(("text", "reason"), [
    ("[1, 2]", "2 qualities for 3 goals: give one per goal, in the goals' order"),
    ('[1, "high", 0]', "every quality must be a finite number"),
    ("[1, true, 0]", "every quality must be a finite number"),
    ('{"a": 1}', "expected a JSON list such as [1.0, 0.4, 0.7]"),
])
def test_goal_qualities_are_one_finite_number_per_goal(text, reason):
    rule = Qualities(lambda: 3)
    with pytest.raises(Invalid) as refused:
        rule.parse(text)
    assert str(refused.value) == reason
    assert rule.parse(" ") is None and rule.parse("[1, 0.5, 2]") == [1.0, 0.5, 2.0]


def test_the_fate_table_shows_qualities_only_where_they_tell_goals_apart():
    def goal(index, quality):
        return {"index": index, "fate": "reached", "quality": quality, "reached_after_s": 0.5, "reason": ""}

    alike = fate_table({0: goal(0, 0.0), 1: goal(1, 0.0)})
    scored = fate_table({0: goal(0, 1.0), 1: goal(1, 0.4)})
    assert "quality" not in alike
    assert "| goal | fate | quality |" in scored and "| 1 | reached | 0.4 |" in scored
