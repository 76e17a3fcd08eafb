"""A planner's tree(s) or roadmap drawn live in the workspace.

Each vertex is drawn at the position of one link of the robot in that configuration (the
study's way of showing a C-space graph in the workspace); each tree (or roadmap component at
insertion) gets its own colour. Edges go into line-segment chunks and vertices into point
clouds of at most ``chunk_edges`` / ``chunk_vertices`` elements: only the newest, still
growing chunk is sent again on an update, the full ones stay as they are in the browser.

A drawing has a budget (``max_edges``, ``max_vertices``): what the browsers get is at most
that, whatever the size of the tree, because every page that opens is sent the whole drawing
and a software renderer pays per line segment (docs/gui.md). Beyond the budget a tree is drawn
as it grew up to it (its first edges: the skeleton that spans the space) and its later
vertices as points only. A browser that cannot keep up (software rendering, a slow link) is not flooded: while it lags
behind, new vertices wait (see :func:`client_backlog`), so a click's answer never queues
behind seconds of growth.
"""

from __future__ import annotations

import threading
import time
import weakref

import numpy as np

from workbench.model.robot import Robot

UPDATE_S = 0.1  # growth updates are sent at most ten times a second
EDGE_BUDGET = 5_000      # line segments of one drawing (20,000 took 3-5 s a frame in a software renderer)
VERTEX_BUDGET = 50_000   # points of one drawing (20,000 cost no measurable frame time)


class BrowserLag:
    """How far behind the slowest browser is, measured by asking every connected browser a
    question and timing its answer (viser's public ``client.local_storage.get_item`` round
    trip: a browser answers only after it has read what was sent to it before). One
    question per browser at a time, on a thread that runs while somebody asks for the lag
    (:meth:`seconds` called within the last ``idle_s``)."""

    def __init__(self, server, pause_s: float = 0.02, idle_s: float = 2.0, timeout_s: float = 30.0):
        self._server = weakref.ref(server)  # the registry below must not keep a stopped server alive
        self.pause_s, self.idle_s, self.timeout_s = pause_s, idle_s, timeout_s
        self._lock = threading.Lock()
        self._asked_at: float | None = None  # when the question still unanswered was sent
        self._wanted_at = 0.0
        self._thread: threading.Thread | None = None
        self.answers = 0  # questions answered (or given up: a browser gone) so far

    def seconds(self) -> float:
        """Age of the oldest unanswered question (0 when every browser has answered)."""
        now = time.monotonic()
        with self._lock:
            self._wanted_at = now
            if self._thread is None:
                self._thread = threading.Thread(target=self._ask, name="gui-browser-lag", daemon=True)
                self._thread.start()
            return 0.0 if self._asked_at is None else now - self._asked_at

    def _ask(self) -> None:
        while True:
            server = self._server()
            with self._lock:
                if server is None or time.monotonic() - self._wanted_at > self.idle_s:
                    self._thread = None
                    return
            clients = list(server.get_clients().values())
            del server
            for client in clients:
                with self._lock:
                    self._asked_at = time.monotonic()
                try:
                    client.local_storage.get_item("workbench-ack", timeout=self.timeout_s)
                except (RuntimeError, TimeoutError):
                    pass  # gone, storage blocked (still an answer) or stuck: ask the next one
                finally:
                    with self._lock:
                        self._asked_at = None
                        self.answers += 1
            time.sleep(self.pause_s)


_lags: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_lags_lock = threading.Lock()


def client_backlog(server) -> int:
    """Growth updates (at ten a second) the slowest browser of ``server`` is behind: the age of
    its unanswered question (:class:`BrowserLag`) in update periods; 0 without browsers."""
    with _lags_lock:
        lag = _lags.get(server)
        if lag is None:
            lag = _lags[server] = BrowserLag(server)
    return int(lag.seconds() / UPDATE_S)


TREE_COLOURS = np.array([(40, 110, 230), (235, 120, 20), (30, 160, 80), (170, 60, 200),
                         (200, 40, 90), (0, 160, 170), (130, 110, 40), (90, 90, 90)], dtype=np.uint8)


class _Growing:
    """A numpy array that grows by appending rows."""

    def __init__(self, width: int, dtype):
        self.data = np.empty((1024, width) if width else 1024, dtype=dtype)
        self.size = 0

    def extend(self, rows: np.ndarray) -> None:
        needed = self.size + len(rows)
        if needed > len(self.data):
            grown = np.empty((max(needed, 2 * len(self.data)),) + self.data.shape[1:], dtype=self.data.dtype)
            grown[:self.size] = self.data[:self.size]
            self.data = grown
        self.data[self.size:needed] = rows
        self.size = needed

    @property
    def view(self) -> np.ndarray:
        return self.data[:self.size]


class GrowthDrawing:
    """Vertices and edges of growth events, as chunked viser line segments and point clouds."""

    def __init__(self, scene, robot: Robot, base_pose: np.ndarray, link: str, root: str = "/plan/graph",
                 chunk_edges: int = 2000, chunk_vertices: int = 2000, point_size: float = 0.008,
                 line_pixels: float = 1.5, max_edges: int = EDGE_BUDGET, max_vertices: int = VERTEX_BUDGET):
        self.scene, self.robot, self.base_pose, self.root = scene, robot, base_pose, root
        self.link = robot.link_index[link]
        self.chunk_edges, self.chunk_vertices = chunk_edges, chunk_vertices
        self.max_edges, self.max_vertices = max_edges, max_vertices
        self.point_size, self.line_pixels = point_size, line_pixels
        self.positions = _Growing(3, np.float32)
        self.components = _Growing(0, np.int64)
        self.edges = _Growing(2, np.int64)
        self._edge_chunk_start = 0     # first edge of the growing chunk
        self._vertex_chunk_start = 0
        self._edges_sent = self._vertices_sent = 0   # what the browsers have (or is on its way)
        self._edge_chunks: list = []    # nodes of the full chunks and of the growing one
        self._vertex_chunks: list = []
        self.updates_sent = 0
        self.edges_visible = True

    @property
    def vertex_count(self) -> int:
        return self.positions.size

    @property
    def edge_count(self) -> int:
        return self.edges.size

    @property
    def edges_drawn(self) -> int:
        """Edges sent (or to be sent) to the browsers: at most the budget."""
        return min(self.edges.size, self.max_edges)

    @property
    def vertices_drawn(self) -> int:
        return min(self.positions.size, self.max_vertices)

    @property
    def over_budget(self) -> bool:
        return self.edges.size > self.max_edges or self.positions.size > self.max_vertices

    def describe(self) -> str:
        """``drawn 812 vertices, 1,203 edges`` (and what the budget left out)."""
        vertices, edges = self.vertex_count, self.edge_count
        drawn_v, drawn_e = self.vertices_drawn, self.edges_drawn
        text = (f"drawn {drawn_v:,} vertices" if drawn_v == vertices else f"drawn {drawn_v:,} of {vertices:,} vertices")
        text += f", {drawn_e:,} edges" if drawn_e == edges else f", {drawn_e:,} of {edges:,} edges"
        if self.over_budget:
            text += (f" (the drawing's budget is {self.max_edges:,} edges and {self.max_vertices:,} vertices: "
                     "the first edges, the later vertices as points)")
        return text

    def add(self, batch: dict) -> None:
        """Take one ``growth`` event's data (see the engine's growth events)."""
        vertices = np.asarray(batch.get("vertices") or [], dtype=float)
        if len(vertices):
            if batch["first"] != self.positions.size:
                raise ValueError(f"growth batch starts at vertex {batch['first']}, {self.positions.size} drawn")
            links = self.robot.fk(vertices, self.base_pose)[:, self.link, :3, 3]
            self.positions.extend(links.astype(np.float32))
            self.components.extend(np.asarray(batch["component"], dtype=np.int64))
        edges = np.asarray(batch.get("edges") or [], dtype=np.int64).reshape(-1, 2)
        if len(edges):
            self.edges.extend(edges)

    def flush(self) -> None:
        """Send what is new of the growing chunks, within the budget (and start new chunks
        where they are full)."""
        sent = False
        edges, vertices = self.edges_drawn, self.vertices_drawn
        while self._edges_sent < edges:
            end = min(edges, self._edge_chunk_start + self.chunk_edges)
            self._send_edges(self._edge_chunk_start, end)
            self._edges_sent, sent = end, True
            if end - self._edge_chunk_start == self.chunk_edges:
                self._edge_chunk_start = end
        while self._vertices_sent < vertices:
            end = min(vertices, self._vertex_chunk_start + self.chunk_vertices)
            self._send_vertices(self._vertex_chunk_start, end)
            self._vertices_sent, sent = end, True
            if end - self._vertex_chunk_start == self.chunk_vertices:
                self._vertex_chunk_start = end
        self.updates_sent += sent

    def _colours(self, vertex_ids: np.ndarray) -> np.ndarray:
        return TREE_COLOURS[self.components.view[vertex_ids] % len(TREE_COLOURS)]

    def _send_edges(self, start: int, end: int) -> None:
        index = start // self.chunk_edges
        edges = self.edges.view[start:end]
        points = self.positions.view[edges]                       # (n, 2, 3)
        colours = np.repeat(self._colours(edges[:, 1])[:, None, :], 2, axis=1)
        node = self.scene.add_line_segments(f"{self.root}/edges_{index}", points, colours,
                                            thickness=self.line_pixels, thickness_units="screen",
                                            visible=self.edges_visible)
        self._keep(self._edge_chunks, index, node)

    def _send_vertices(self, start: int, end: int) -> None:
        index = start // self.chunk_vertices
        ids = np.arange(start, end)
        node = self.scene.add_point_cloud(f"{self.root}/vertices_{index}", self.positions.view[start:end],
                                          self._colours(ids), point_size=self.point_size, point_shape="circle")
        self._keep(self._vertex_chunks, index, node)

    @staticmethod
    def _keep(chunks: list, index: int, node) -> None:
        if index < len(chunks):
            chunks[index] = node
        else:
            chunks.append(node)

    def show_edges(self, visible: bool) -> None:
        """Show or hide the edges (the vertices stay): a software renderer's frame time grows
        with every line segment drawn (docs/gui.md, click latency)."""
        self.edges_visible = visible
        for node in self._edge_chunks:
            node.visible = visible

    def clear(self) -> None:
        for node in self._edge_chunks + self._vertex_chunks:
            node.remove()
        self._edge_chunks, self._vertex_chunks = [], []
