"""Explore tab: scan trajectories and the exploration loop of the open scene as engine jobs
(``scan``, ``explore``), drawn live: the voxel map as two point clouds (free, occupied —
never one node per voxel; free ones at the border of unknown space unless all are asked
for), the trajectory's poses coloured by their IK outcome, the sensor
frustum at the latest pose, the view-point candidates coloured by score, and the known-C
fraction per iteration."""

from __future__ import annotations

import json
import math
import threading

import numpy as np
import plotly.graph_objects as go

from workbench.exploration.scan import scan_poses
from workbench.exploration.sensors import Sensor, sensor_pose
from workbench.exploration.voxels import FREE, OCCUPIED, UNKNOWN
from workbench.gui.jobs import JobFollower
from workbench.gui.panels.base import Panel
from workbench.planning import catalog
from workbench.server.jobs import JobError

POSE_COLOURS = {"pending": (150, 150, 150), "reachable": (40, 170, 60), "in collision": (220, 40, 40),
                "out of reach": (230, 150, 20), "no path": (140, 40, 200)}
FREE_COLOUR, OCCUPIED_COLOUR, FRUSTUM_COLOUR = (120, 190, 255), (230, 80, 30), (40, 40, 40)
SCENE_TRAJECTORY = "the scene's scan trajectory"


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
        with gui.add_folder("Scan trajectory"):
            self.trajectory = gui.add_text("Polyline (JSON, m)", SCENE_TRAJECTORY,
                                           hint="[[x, y, z], ...] drawn through the cell, or the scene's meander")
            self.spacing = gui.add_number("Pose spacing (m)", 0.125, min=0.01, step=0.025)
            self.scan_planner = gui.add_dropdown("Join planner", list(catalog.planner_names("tree")),
                                                 initial_value="rdt-connect")
            gui.add_button("Show poses").on_click(self._on_show_poses)
            self.scan_button = gui.add_button("Run scan", icon="player-play", color="green")
            self.scan_button.on_click(self._on_scan)
        with gui.add_folder("Exploration"):
            self.method = gui.add_dropdown("View points", ["M0", "M1", "M2", "M3"], initial_value="M0")
            self.score = gui.add_dropdown("Next-best view", ["mer", "mpv"], initial_value="mer")
            self.iterations = gui.add_number("Iterations", 5, min=1, step=1)
            self.candidates = gui.add_number("Candidates", 200, min=1, step=10)
            self.visits = gui.add_number("Visits per iteration", 10, min=1, step=1)
            self.seed = gui.add_number("Seed", 0, min=0, step=1)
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

    def close(self) -> None:
        if self.follower is not None:
            self.follower.stop()

    # ------------------------------------------------------------------ trajectories
    def _trajectory(self) -> dict | None:
        """The polyline typed in, or None for the scene's own trajectory."""
        text = self.trajectory.value.strip()
        if text in ("", SCENE_TRAJECTORY):
            if "scan_trajectory" not in self.workspace.scene.extensions:
                raise ValueError(f"scene {self.workspace.scene.name} has no scan trajectory: type a polyline")
            return None
        try:
            points = json.loads(text)
        except json.JSONDecodeError as error:
            raise ValueError(f"polyline: not JSON ({error.msg} at character {error.pos})") from None
        return {"polyline": points, "spacing": float(self.spacing.value)}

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
        self.server.scene.add_point_cloud("/explore/poses", self.poses.reshape(-1, 3).astype(np.float32),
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
        self.plot.visible = False
        self._start("explore", {"method": self.method.value, "score": self.score.value,
                                "iterations": int(self.iterations.value), "candidates": int(self.candidates.value),
                                "visits": int(self.visits.value), "seed": int(self.seed.value)}, event)

    def _on_cancel(self, event) -> None:
        if self.job_id is not None:
            try:
                self.engine.cancel(self.job_id)
            except JobError as error:
                self.report(str(error), error=True, event=event)

    # ------------------------------------------------------------------ following
    def _on_events(self, events: list[dict]) -> None:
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
            self.server.scene.add_point_cloud(f"/explore/voxels/{name}", centres.astype(np.float32), colour,
                                              point_size=point * size, point_shape="square")

    def _show_sensor(self, q: np.ndarray) -> None:
        world = self.workspace.world
        self.workspace.set_pose(q)
        pose = sensor_pose(world.robot, world.base_pose, q, Sensor().link)
        self.server.scene.add_line_segments("/explore/frustum", frustum_segments(pose, Sensor()), FRUSTUM_COLOUR,
                                            thickness=2.0, thickness_units="screen")

    def _draw_candidates(self, Q: np.ndarray, scores: np.ndarray) -> None:
        if len(Q) == 0:
            return
        world = self.workspace.world
        link = world.robot.link_index[Sensor().link]
        positions = world.robot.fk(Q, world.base_pose)[:, link, :3, 3]
        self.server.scene.add_point_cloud("/explore/candidates", positions.astype(np.float32), score_colours(scores),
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
        if job["state"] != "succeeded":
            self.report(f"{job['kind']} {job['state']}" + (f": {job['error']}" if job.get("error") else ""),
                        error=job["state"] == "failed")
            return
        result = self.engine.result(job["id"])
        self.progress.value = 100.0
        if job["kind"] == "scan":
            self.counters.content = (f"{result['reached']} of {result['poses']} poses reached, "
                                     f"{len(result['skipped'])} skipped · joins {1000 * result['planning_time_s']:.0f} ms · "
                                     f"path length {result['path_length']:.0f} units")
        self.report(f"{job['kind']} done")
