"""The trees' edges can be hidden while the vertices stay (the Plan tab's "Draw edges"): a
software renderer's frame time grows with every line segment drawn."""

from __future__ import annotations

import numpy as np

from workbench.gui.growth import GrowthDrawing
from workbench.model.robot import Robot


class Node:
    def __init__(self, scene, name, visible):
        self.scene, self.name, self.visible = scene, name, visible

    def remove(self):
        del self.scene.nodes[self.name]


class Scene:
    """viser's scene API as far as the growth drawing uses it."""

    def __init__(self):
        self.nodes = {}

    def _add(self, name, visible):
        self.nodes[name] = Node(self, name, visible)
        return self.nodes[name]

    def add_line_segments(self, name, points, colors, visible=True, **_):
        return self._add(name, visible)

    def add_point_cloud(self, name, points, colors, visible=True, **_):
        return self._add(name, visible)


def batch(first: int, count: int, dof: int) -> dict:
    rng = np.random.default_rng(first)
    ids = np.arange(first, first + count)
    return {"first": first, "vertices": rng.uniform(-1, 1, (count, dof)).tolist(), "component": [0] * count,
            "edges": np.stack([np.maximum(ids - 1, 0), ids], axis=1)[ids > 0].tolist()}


def test_hidden_edges_stay_hidden_in_new_chunks_and_vertices_stay_shown():
    robot = Robot.load("kr16")
    scene = Scene()
    drawing = GrowthDrawing(scene, robot, np.eye(4), robot.links[-1], root="/t", chunk_edges=10, chunk_vertices=10)
    drawing.add(batch(0, 15, robot.dof))
    drawing.flush()
    assert {n.name: n.visible for n in scene.nodes.values()} == {
        "/t/edges_0": True, "/t/edges_1": True, "/t/vertices_0": True, "/t/vertices_1": True}
    drawing.show_edges(False)
    drawing.add(batch(15, 10, robot.dof))
    drawing.flush()
    edges = {n.name: n.visible for n in scene.nodes.values() if "edges" in n.name}
    vertices = {n.name: n.visible for n in scene.nodes.values() if "vertices" in n.name}
    assert edges == {"/t/edges_0": False, "/t/edges_1": False, "/t/edges_2": False}
    assert set(vertices.values()) == {True} and len(vertices) == 3
    drawing.show_edges(True)
    assert all(n.visible for n in scene.nodes.values())
