"""The live graph drawing: chunked segments and point clouds, only the newest chunk re-sent."""

from __future__ import annotations

import numpy as np

from workbench.gui.growth import TREE_COLOURS, GrowthDrawing


class RecordingScene:
    """Stands in for viser's scene API: remembers what was sent."""

    def __init__(self):
        self.sent: list[tuple[str, np.ndarray, np.ndarray]] = []

    def _node(self, name, points, colours):
        self.sent.append((name, np.asarray(points), np.asarray(colours)))
        return RecordedNode(self, name)

    def add_line_segments(self, name, points, colours, **_):
        return self._node(name, points, colours)

    def add_point_cloud(self, name, points, colours, **_):
        return self._node(name, points, colours)


class RecordedNode:
    def __init__(self, scene, name):
        self.scene, self.name = scene, name

    def remove(self):
        self.scene.sent.append((f"removed {self.name}", None, None))


def batch(first: int, count: int, tree: int, edges: list[tuple[int, int]], dof: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    return {"first": first, "vertices": rng.uniform(-1, 1, (count, dof)).tolist(), "component": [tree] * count,
            "parents": [-1] * count, "edges": [list(e) for e in edges]}


def test_vertices_are_drawn_at_the_link_and_only_the_newest_chunk_is_sent_again(kr16):
    scene = RecordingScene()
    drawing = GrowthDrawing(scene, kr16, np.eye(4), "tool0", chunk_edges=4, chunk_vertices=5)
    drawing.add(batch(0, 3, 0, [(0, 1), (1, 2)], kr16.dof, 0))
    drawing.flush()
    assert [name for name, _, _ in scene.sent] == ["/plan/graph/edges_0", "/plan/graph/vertices_0"]
    drawing.add(batch(3, 4, 1, [(2, 3), (3, 4), (4, 5), (5, 6)], kr16.dof, 1))
    scene.sent.clear()
    drawing.flush()
    names = [name for name, _, _ in scene.sent]
    assert names == ["/plan/graph/edges_0", "/plan/graph/edges_1", "/plan/graph/vertices_0", "/plan/graph/vertices_1"]
    drawing.add(batch(7, 1, 1, [(6, 7)], kr16.dof, 2))
    scene.sent.clear()
    drawing.flush()
    assert [name for name, _, _ in scene.sent] == ["/plan/graph/edges_1", "/plan/graph/vertices_1"]
    _, points, colours = scene.sent[0]
    assert points.shape == (3, 2, 3)  # edges 4..6 of the second chunk
    vertices = np.concatenate([np.asarray(batch(3, 4, 1, [], kr16.dof, 1)["vertices"]),
                               np.asarray(batch(7, 1, 1, [], kr16.dof, 2)["vertices"])])
    tool = kr16.fk(vertices, np.eye(4))[:, kr16.link_index["tool0"], :3, 3]
    assert np.allclose(points[-1, 1], tool[-1], atol=1e-5)  # edge (6, 7) ends at vertex 7's tool position
    assert (colours == TREE_COLOURS[1]).all()  # the goal tree's colour
    assert drawing.vertex_count == 8 and drawing.edge_count == 7


def test_a_batch_that_skips_vertices_is_refused(kr16):
    drawing = GrowthDrawing(RecordingScene(), kr16, np.eye(4), "tool0")
    drawing.add(batch(0, 2, 0, [(0, 1)], kr16.dof, 0))
    try:
        drawing.add(batch(5, 1, 0, [], kr16.dof, 1))
    except ValueError as error:
        assert "starts at vertex 5, 2 drawn" in str(error)
    else:
        raise AssertionError("a gap in the vertex ids must be an error")


def test_clear_removes_every_chunk(kr16):
    scene = RecordingScene()
    drawing = GrowthDrawing(scene, kr16, np.eye(4), "tool0", chunk_edges=1, chunk_vertices=1)
    drawing.add(batch(0, 2, 0, [(0, 1)], kr16.dof, 0))
    drawing.flush()
    drawing.clear()
    removed = sorted(name for name, _, _ in scene.sent if name.startswith("removed"))
    assert removed == ["removed /plan/graph/edges_0", "removed /plan/graph/vertices_0", "removed /plan/graph/vertices_1"]
