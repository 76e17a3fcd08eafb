"""Explore tab: scan trajectories and the exploration loop of the open scene as engine jobs
(``scan``, ``explore``), drawn live: the voxel map as two point clouds (free, occupied —
never one node per voxel; free ones at the border of unknown space unless all are asked
for), the trajectory's poses coloured by their IK outcome, the sensor
frustum at the latest pose, the view-point candidates coloured by score, and the known-C
fraction per iteration. A job's place in the queue is shown while it waits. Another scene opens
with nothing of the last one drawn, and a job still running for it is no longer drawn."""

from __future__ import annotations

import json
import math
import threading

import numpy as np
import plotly.graph_objects as go

from workbench.exploration.budgets import MIN_SPACING
from workbench.exploration.scan import scan_pose_count, scan_poses
from workbench.exploration.sensors import Sensor, sensor_pose
from workbench.exploration.voxels import FREE, OCCUPIED, UNKNOWN
from workbench.gui.fields import Field, Invalid, Json, Number, checked
from workbench.gui.jobs import JobFollower
from workbench.gui.panels.base import Panel
from workbench.gui.plan_runs import seed_rule
from workbench.gui.wording import job_news, path_length, stopped
from workbench.planning import catalog
from workbench.server.jobs import JobError

POSE_COLOURS = {"pending": (150, 150, 150), "reachable": (40, 170, 60), "in collision": (220, 40, 40),
                "out of reach": (230, 150, 20), "no path": (140, 40, 200)}
FREE_COLOUR, OCCUPIED_COLOUR, FRUSTUM_COLOUR = (120, 190, 255), (230, 80, 30), (40, 40, 40)
SCENE_TRAJECTORY = "the scene's scan trajectory"
EXAMPLE_POLYLINE = "[[1.2, 0.8, 1.6], [1.2, -0.8, 1.6]]"
DEFAULTS = {"spacing": 0.125, "iterations": 5, "candidates": 200, "visits": 10, "seed": 0}


def score_colours(scores: np.ndarray) -> np.ndarray:
    """Blue (lowest) to red (highest), one RGB row per score."""
    span = float(scores.max() - scores.min()) if len(scores) else 0.0
    t = (scores - scores.min()) / span if span > 0 else np.ones(len(scores))
    return np.stack([255 * t, 60 + 0 * t, 255 * (1 - t)], axis=1).astype(np.uint8)


def frontier(states: np.ndarray) -> np.ndarray:
    """Free voxels with an unknown face neighbour: the border of known-free space."""
    unknown = np.pad(states == UNKNOWN, 1)
    touching = np.zeros(states.shape, dtype=bool)
    for axis in range(3):
        for step in (-1, 1):
            touching |= np.roll(unknown, step, axis=axis)[1:-1, 1:-1, 1:-1]
    return (states == FREE) & touching


class Polyline:
    """The Polyline field's rule: a JSON list of ``[x, y, z]`` corners, or the scene's own
    trajectory (``SCENE_TRAJECTORY``, or nothing typed: ``None``); ``check(points)`` counts the
    poses against the server's limit."""

    unit = ""

    def __init__(self, check):
        self.json, self.check = Json(list, EXAMPLE_POLYLINE), check

    def parse(self, text: str):
        if text.strip() in ("", SCENE_TRAJECTORY):
            return None
        points = self.json.parse(text)
        self.check(points)
        return points

    def show(self, value) -> str:
        return SCENE_TRAJECTORY if value is None else json.dumps(value)


def frustum_segments(pose: np.ndarray, sensor: Sensor, length: float = 0.4) -> np.ndarray:
    """Line segments (8, 2, 3) of the sensor's field of view, ``length`` deep, at ``pose``."""
    u, v = (math.tan(math.radians(angle) / 2) for angle in sensor.fov)
    corners = np.array([[1.0, su * u, sv * v] for su, sv in ((1, 1), (-1, 1), (-1, -1), (1, -1))]) * length
    world = corners @ pose[:3, :3].T + pose[:3, 3]
    rays = [(pose[:3, 3], c) for c in world]
    rim = [(world[i], world[(i + 1) % 4]) for i in range(4)]
    return np.array(rays + rim)


class ExplorePanel(Panel):
    title = "Explore"
    icon = "radar"

    def build(self) -> None:
        gui = self.server.gui
        self._lock = threading.Lock()
        self.follower: JobFollower | None = None
        self.job_id: str | None = None
        self.grid = None            # (origin, voxel size, shape, states) mirrored from the job's events
        self.pose_status: list[str] = []
        self.poses = np.zeros((0, 3))
        self.known = []
        self._nodes: dict[str, object] = {}   # what is drawn, by node name
        self._opening = self.workspace.openings   # the scene the running job (if any) belongs to
        with gui.add_folder("Scan trajectory"):
            self.trajectory = Field(gui, "Polyline (JSON, m)", None, Polyline(self._count_poses),
                                    hint="[[x, y, z], ...] drawn through the cell, or the scene's meander")
            self.spacing = Field(gui, "Pose spacing (m)", DEFAULTS["spacing"],
                                 Number(minimum=MIN_SPACING, maximum=1000.0, unit="m"), on_change=self._spaced)
            self.scan_planner = gui.add_dropdown("Join planner", list(catalog.planner_names("tree")),
                                                 initial_value="rdt-connect")
            gui.add_button("Show poses").on_click(self._on_show_poses)
            self.scan_button = gui.add_button("Run scan", icon="player-play", color="green")
            self.scan_button.on_click(self._on_scan)
        with gui.add_folder("Exploration"):
            self.method = gui.add_dropdown("View points", ["M0", "M1", "M2", "M3"], initial_value="M0")
            self.score = gui.add_dropdown("Next-best view", ["mer", "mpv"], initial_value="mer")
            # the bounds of the explore job's parameters
            self.iterations = Field(gui, "Iterations", DEFAULTS["iterations"], Number(integer=True, minimum=1, maximum=100))
            self.candidates = Field(gui, "Candidates", DEFAULTS["candidates"],
                                    Number(integer=True, minimum=1, maximum=10_000))
            self.visits = Field(gui, "Visits per iteration", DEFAULTS["visits"], Number(integer=True, minimum=1, maximum=1000))
            self.seed = Field(gui, "Seed", DEFAULTS["seed"], seed_rule())
            self.explore_button = gui.add_button("Run exploration", icon="player-play", color="green")
            self.explore_button.on_click(self._on_explore)
        self.all_free = gui.add_checkbox("Show all free voxels", False,
                                         hint="off: only the free voxels at the border of unknown space")
        self.all_free.on_update(lambda _: self._draw_voxels() if self.grid is not None else None)
        self.cancel_button = gui.add_button("Cancel", icon="player-stop", color="red", disabled=True)
        self.cancel_button.on_click(self._on_cancel)
        self.progress = gui.add_progress_bar(0.0, animated=False)
        self.counters = gui.add_markdown("")
        self.plot = gui.add_plotly(self._known_figure(), aspect=1.3, visible=False)
        self.add_status()
        gui.add_button("Clear exploration drawing", icon="eraser").on_click(self._on_clear)
        self.workspace.on("opened", self._on_opened)

    def close(self) -> None:
        if self.follower is not None:
            self.follower.stop()

    # ------------------------------------------------------------------ starting clean
    def _on_opened(self) -> None:
        """Another scene: nothing of the last one stays drawn, the inputs start anew, and a job
        still running belongs to the previous scene (its events are not drawn any more)."""
        self._clear_drawing()
        self.trajectory.set(None)
        for name, value in DEFAULTS.items():
            getattr(self, name).set(value)
        if self.job_id is not None:
            self.report(f"the {self._kind} job {self.job_id[:8]} still runs on the previous scene: it is not drawn "
                        "(Cancel stops it)")

    def _clear_drawing(self) -> None:
        with self._lock:
            nodes, self._nodes = self._nodes, {}
            self.grid, self.known, self.pose_status, self.poses = None, [], [], np.zeros((0, 3))
        for node in nodes.values():
            node.remove()
        self.plot.visible = False
        self.counters.content = ""
        self.progress.value = 0.0

    def _on_clear(self, event) -> None:
        if self.job_id is not None and self._opening == self.workspace.openings:
            self.report("a job is drawing: its drawing goes with Cancel, or when it ends", error=True, event=event)
            return
        self._clear_drawing()

    def _draw(self, kind: str, name: str, *args, **kwargs) -> None:
        """Add (or replace) the scene node ``name`` through ``self.server.scene.add_<kind>``."""
        self._nodes[name] = getattr(self.server.scene, f"add_{kind}")(name, *args, **kwargs)

    def _count_poses(self, points: list) -> None:
        """The polyline's poses at the current spacing within the server's limit (or a refusal)."""
        scan_pose_count({"polyline": points, "spacing": self.spacing.value}, self.engine.limits.max_scan_poses)

    def _spaced(self, spacing: float) -> None:
        points = self.trajectory.value
        if points is not None:
            scan_pose_count({"polyline": points, "spacing": spacing}, self.engine.limits.max_scan_poses)

    # ------------------------------------------------------------------ trajectories
    def _trajectory(self) -> dict | None:
        """The polyline typed in, or None for the scene's own trajectory; :class:`Invalid` while
        a field shows a refused value."""
        points, spacing = checked(self.trajectory, self.spacing)
        if points is None:
            if "scan_trajectory" not in self.workspace.scene.extensions:
                raise Invalid(f"scene {self.workspace.scene.name} has no scan trajectory: type a polyline")
            return None
        return {"polyline": points, "spacing": float(spacing)}

    def _on_show_poses(self, event) -> None:
        try:
            trajectory = self._trajectory() or self.workspace.scene.extensions["scan_trajectory"]
            self._set_poses(scan_poses(trajectory))
        except ValueError as error:
            self.report(str(error), error=True, event=event)
            return
        self.report(f"{len(self.poses)} scan poses")

    def _set_poses(self, poses: np.ndarray) -> None:
        self.poses = np.asarray(poses, dtype=float)
        self.pose_status = ["pending"] * len(self.poses)
        self._draw_poses()

    def _draw_poses(self) -> None:
        colours = np.array([POSE_COLOURS.get(s, POSE_COLOURS["pending"]) for s in self.pose_status], dtype=np.uint8)
        self._draw("point_cloud", "/explore/poses", self.poses.reshape(-1, 3).astype(np.float32),
                   colours.reshape(-1, 3), point_size=0.04, point_shape="circle")

    # ------------------------------------------------------------------ jobs
    def _start(self, kind: str, params: dict, event) -> None:
        with self._lock:
            if self.job_id is not None:
                self.report("a job is running: cancel it first", error=True, event=event)
                return
            try:
                job = self.engine.submit(kind, params, scene=self.workspace.problem_data())
            except (JobError, ValueError) as error:
                self.report(str(error), error=True, event=event)
                return
            self.job_id, self.grid, self.known = job["id"], None, []
            self._kind, self._opening = kind, self.workspace.openings
            self.scan_button.disabled = self.explore_button.disabled = True
            self.cancel_button.disabled = False
            self.progress.value = 0.0
            self.report(f"{kind} job {job['id'][:8]} {job['state']}")
            self.follower = JobFollower(self.engine, job["id"], self._on_events, self._on_end)

    def _on_scan(self, event) -> None:
        try:
            trajectory = self._trajectory()
            self._set_poses(scan_poses(trajectory or self.workspace.scene.extensions["scan_trajectory"]))
        except ValueError as error:
            self.report(str(error), error=True, event=event)
            return
        params = {"planner": self.scan_planner.value}
        if trajectory is not None:
            params["trajectory"] = trajectory
        self._start("scan", params, event)

    def _on_explore(self, event) -> None:
        try:
            iterations, candidates, visits, seed = checked(self.iterations, self.candidates, self.visits, self.seed)
        except Invalid as error:
            self.report(f"not run: {error}", error=True, event=event)
            return
        self.plot.visible = False
        self._start("explore", {"method": self.method.value, "score": self.score.value, "iterations": iterations,
                                "candidates": candidates, "visits": visits, "seed": seed}, event)

    def _on_cancel(self, event) -> None:
        if self.job_id is not None:
            try:
                self.engine.cancel(self.job_id)
            except JobError as error:
                self.report(str(error), error=True, event=event)

    # ------------------------------------------------------------------ following
    _kind = "scan"

    def _on_events(self, events: list[dict]) -> None:
        with self._lock:  # a scene opening meanwhile clears the drawing after this batch, not amid it
            if self._opening == self.workspace.openings:  # else another scene's job: not drawn
                self._take_events(events)

    def _take_events(self, events: list[dict]) -> None:
        news = job_news(events)
        if news is not None:
            self.report(f"{self._kind} job {(self.job_id or '')[:8]} {news}")
        voxels_changed, last_q = False, None
        for event in events:
            kind, data = event["type"], event.get("data")
            if kind == "map":
                self.grid = (np.asarray(data["origin"]), data["voxel_size"], tuple(data["shape"]),
                             np.zeros(int(np.prod(data["shape"])), dtype=np.uint8))
                states = self.grid[3]
                states[:] = UNKNOWN
                states[data["free"]] = FREE
                states[data["occupied"]] = OCCUPIED
                voxels_changed = True
            elif kind in ("scan_pose", "visit") and self.grid is not None:
                if data.get("changed"):
                    self.grid[3][data["changed"]] = data["states"]
                    voxels_changed = True
                if kind == "scan_pose":
                    if data["index"] < len(self.pose_status):
                        self.pose_status[data["index"]] = data["reason"]
                    last_q = data.get("configuration") or last_q
                else:
                    last_q = data["path"][-1] if data.get("path") else last_q
            elif kind == "candidates":
                self._draw_candidates(np.asarray(data["configurations"]), np.asarray(data["scores"]))
            elif kind == "iteration":
                self.known.append((data["iteration"], data["known_fraction"]))
                self.counters.content = (f"iteration {data['iteration']}: known C **{100 * data['known_fraction']:.1f} %**,"
                                         f" known volume {data['known_volume_m3']:.2f} m³")
            elif kind == "progress" and data and data.get("fraction") is not None:
                self.progress.value = 100.0 * data["fraction"]
        with self.server.atomic():
            if voxels_changed:
                self._draw_voxels()
            if self.pose_status:
                self._draw_poses()
            if last_q is not None:
                self._show_sensor(np.asarray(last_q, dtype=float))
        if self.known:
            self._plot_known()

    def _draw_voxels(self) -> None:
        origin, size, shape, states = self.grid
        grid = states.reshape(shape)
        free = grid == FREE if self.all_free.value else frontier(grid)
        for mask, name, colour, point in ((free, "free", FREE_COLOUR, 0.35),
                                          (grid == OCCUPIED, "occupied", OCCUPIED_COLOUR, 0.9)):
            centres = origin + (np.argwhere(mask) + 0.5) * size
            self._draw("point_cloud", f"/explore/voxels/{name}", centres.astype(np.float32), colour,
                       point_size=point * size, point_shape="square")

    def _show_sensor(self, q: np.ndarray) -> None:
        world = self.workspace.world
        self.workspace.set_pose(q)
        pose = sensor_pose(world.robot, world.base_pose, q, Sensor().link)
        self._draw("line_segments", "/explore/frustum", frustum_segments(pose, Sensor()), FRUSTUM_COLOUR,
                   thickness=2.0, thickness_units="screen")

    def _draw_candidates(self, Q: np.ndarray, scores: np.ndarray) -> None:
        if len(Q) == 0:
            return
        world = self.workspace.world
        link = world.robot.link_index[Sensor().link]
        positions = world.robot.fk(Q, world.base_pose)[:, link, :3, 3]
        self._draw("point_cloud", "/explore/candidates", positions.astype(np.float32), score_colours(scores),
                   point_size=0.03, point_shape="diamond")

    @staticmethod
    def _known_figure() -> go.Figure:
        figure = go.Figure()
        figure.update_layout(title="known C per iteration", margin={"l": 40, "r": 10, "t": 40, "b": 40}, height=300,
                             showlegend=False)
        return figure

    def _plot_known(self) -> None:
        figure = self._known_figure()
        figure.add_scatter(x=[i for i, _ in self.known], y=[100 * f for _, f in self.known], mode="lines+markers")
        figure.update_yaxes(title="known (%)", range=[0, 100])
        figure.update_xaxes(title="iteration")
        self.plot.figure = figure
        self.plot.visible = True

    def _on_end(self, job: dict) -> None:
        with self._lock:
            self.job_id, self.follower = None, None
            self.scan_button.disabled = self.explore_button.disabled = False
            self.cancel_button.disabled = True
            of_open_scene = self._opening == self.workspace.openings
        if not of_open_scene:
            self.report(f"the {job['kind']} job {job['id'][:8]} of the previous scene {job['state']}; not shown")
            return
        if job["state"] != "succeeded":
            self.progress.value = 0.0  # a full bar would say it was done
            self.report(stopped(job["kind"], job), error=job["state"] == "failed")
            return
        result = self.engine.result(job["id"])
        self.progress.value = 100.0
        if job["kind"] == "scan":
            length = path_length(result["path_length"], self.workspace.world.robot.metric_unit)
            self.counters.content = (f"{result['reached']} of {result['poses']} poses reached, "
                                     f"{len(result['skipped'])} skipped · joins {1000 * result['planning_time_s']:.0f} ms · "
                                     f"path length {length}")
        self.report(f"{job['kind']} done")
