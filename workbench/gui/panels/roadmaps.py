"""Roadmaps tab: build a stored roadmap of the open scene's static obstacles as a ``roadmap``
job, list the built ones (the jobs' ``roadmap.npz`` artefacts) and the saved ones (files in the
data directory's ``roadmaps/``), save a built one under a name, and load one: its fingerprint
is checked against the open scene (a stale roadmap says what changed) and it is drawn by the
tool link, edges as line segments and vertices as points."""

from __future__ import annotations

import re
import threading
from pathlib import Path

import numpy as np

from workbench.gui.jobs import JobFollower
from workbench.gui.panels.base import Panel
from workbench.gui.robot_view import tool_link
from workbench.paths import atomic_write
from workbench.server.jobs import JobError
from workbench.server.store import NotFoundError
from workbench.tasks.jobs import ROADMAP_FILE
from workbench.tasks.roadmaps import RoadmapError, load_roadmap, read_roadmap

BUILDERS = ("prm-visibility", "prm-classic", "prm-star")
ROADMAP_EDGES, ROADMAP_VERTICES = (0, 160, 170), (0, 110, 120)
NONE = "(none yet)"
FILE_NAME = re.compile(r"[A-Za-z0-9_.-]{1,64}")


def roadmap_segments(vertices: np.ndarray, offsets: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """(m, 2) vertex pairs of a roadmap's adjacency arrays, each undirected edge once."""
    sources = np.repeat(np.arange(len(vertices)), np.diff(offsets))
    pairs = np.stack([sources, targets], axis=1)
    return pairs[pairs[:, 0] < pairs[:, 1]]


class RoadmapsPanel(Panel):
    title = "Roadmaps"
    icon = "chart-dots-3"

    def build(self) -> None:
        gui = self.server.gui
        self.builder = gui.add_dropdown("Roadmap planner", list(BUILDERS), initial_value=BUILDERS[0])
        self.samples = gui.add_number("Roadmap samples", 500, step=100, min=1)
        self.seed = gui.add_number("Roadmap seed", 0, step=1)
        self.time_limit = gui.add_number("Build time limit (s)", 120.0, step=10.0)
        self.build_button = gui.add_button("Build roadmap", icon="hammer", color="green")
        self.build_button.on_click(self._on_build)
        self.progress = gui.add_progress_bar(0.0, animated=False)
        self.add_status()
        self.choice = gui.add_dropdown("Roadmap", [NONE], initial_value=NONE)
        self.load_button = gui.add_button("Load and draw", icon="eye")
        self.load_button.on_click(self._on_load)
        self.hide_button = gui.add_button("Hide", icon="eye-off")
        self.hide_button.on_click(lambda _: self._clear_drawing())
        self.name = gui.add_text("Save as (file name)", "")
        self.save_button = gui.add_button("Save roadmap", icon="device-floppy")
        self.save_button.on_click(self._on_save)
        self.info = gui.add_markdown("")
        self.folder = Path(self.engine.store.data_dir) / "roadmaps"
        self.entries: dict[str, Path | str] = {}   # label -> saved file, or id of the job that built it
        self.job_id: str | None = None
        self.follower: JobFollower | None = None
        self._nodes: list = []
        self._lock = threading.RLock()
        self.workspace.on("opened", self._on_opened)
        self._on_opened()

    def close(self) -> None:
        if self.follower is not None:
            self.follower.stop()

    def _on_opened(self) -> None:
        self._clear_drawing()
        self._list()

    # ------------------------------------------------------------------ listing
    def _list(self, chosen: str | None = None) -> None:
        entries: dict[str, Path | str] = {}
        for job in self.engine.jobs(limit=200, state="succeeded", kind="roadmap"):
            summary = self.engine.result(job["id"])
            entries[f"built {job['id'][:8]}: {summary['planner']}, {summary['vertices']} vertices"] = job["id"]
        for path in sorted(self.folder.glob("*.npz")):
            entries[f"saved {path.stem}"] = path
        self.entries = entries
        labels = list(entries) or [NONE]
        self.choice.options = labels
        self.choice.value = chosen if chosen in labels else labels[0]

    def _chosen_file(self) -> Path:
        entry = self.entries.get(self.choice.value)
        if entry is None:
            raise RoadmapError("no roadmap chosen: build one first")
        if isinstance(entry, Path):
            return entry
        return self.engine.artefact(entry, ROADMAP_FILE)[0]

    # ------------------------------------------------------------------ building
    def _on_build(self, event) -> None:
        with self._lock:
            if self.job_id is not None:
                self.report("a roadmap is being built", error=True, event=event)
                return
            params = {"planner": self.builder.value, "samples": int(self.samples.value), "seed": int(self.seed.value),
                      "time_limit": float(self.time_limit.value), "active_joints": list(self.workspace.active)}
            try:
                job = self.engine.submit("roadmap", params, scene=self.workspace.problem_data())
            except (JobError, ValueError) as error:
                self.report(str(error), error=True, event=event)
                return
            self.job_id = job["id"]
            self.build_button.disabled = True
            self.progress.value = 0.0
            self.report(f"building a roadmap: job {job['id'][:8]} {job['state']}")
            self.follower = JobFollower(self.engine, job["id"], self._on_events, self._on_end)

    def _on_events(self, events: list[dict]) -> None:
        for event in events:
            if event["type"] == "progress" and event["data"].get("fraction") is not None:
                self.progress.value = 100.0 * event["data"]["fraction"]

    def _on_end(self, job: dict) -> None:
        with self._lock:
            self.job_id, self.follower = None, None
            self.build_button.disabled = False
        if job["state"] != "succeeded":
            self.report(f"roadmap job {job['id'][:8]} {job['state']}" + (f": {job['error']}" if job.get("error") else ""),
                        error=job["state"] == "failed")
            return
        summary = self.engine.result(job["id"])
        self.progress.value = 100.0
        label = f"built {job['id'][:8]}: {summary['planner']}, {summary['vertices']} vertices"
        self._list(label)
        self.report(f"roadmap {job['id'][:8]} built: {summary['vertices']} vertices, {summary['edges']} edges, "
                    f"{summary['components']} component(s) in {summary['build_time_s']:.1f} s")
        self._load()

    # ------------------------------------------------------------------ saving and loading
    def _on_save(self, event) -> None:
        name = self.name.value.strip().removesuffix(".npz")
        if not FILE_NAME.fullmatch(name):
            self.report("file name: use 1 to 64 letters, digits, '_', '-' or '.'", error=True, event=event)
            return
        try:
            source = self._chosen_file()
            read_roadmap(source)  # never save a damaged file under a new name
        except (RoadmapError, NotFoundError) as error:
            self.report(str(error), error=True, event=event)
            return
        target = self.folder / f"{name}.npz"
        atomic_write(target, source.read_bytes())
        self._list(f"saved {name}")
        self.report(f"saved as {target.name} in the data directory's roadmaps/")

    def _on_load(self, event) -> None:
        self._load(event)

    def _load(self, event=None) -> None:
        """Read the chosen roadmap, check it against the open scene and draw it."""
        try:
            path = self._chosen_file()
            stored = read_roadmap(path)
        except (RoadmapError, NotFoundError) as error:
            self.report(str(error), error=True, event=event)
            return
        try:
            load_roadmap(path, self.workspace.world)
            verdict = "matches the open scene"
        except RoadmapError as error:
            verdict = f"**does not match the open scene**: {error}"
        info = stored.info()
        self.info.content = (f"{info['planner']}: {info['vertices']} vertices, {info['edges']} edges, "
                             f"{info['components']} component(s), {info['samples']} samples, "
                             f"{len(info['active_joints'])} joints, built in {info['build_time_s']:.1f} s; "
                             f"keep-out {info['keep_out'] or 'none'}; {verdict}")
        self._draw(stored.roadmap.to_arrays())

    def _draw(self, arrays: dict) -> None:
        self._clear_drawing()
        world = self.workspace.world
        robot = world.robot
        vertices = arrays["vertices"]
        if vertices.ndim != 2 or vertices.shape[1] != robot.dof:
            self.report(f"the roadmap's configurations have {vertices.shape[-1]} joints, robot {robot.name} "
                        f"{robot.dof}", error=True)
            return
        if not len(vertices):
            return
        points = robot.fk(vertices, world.base_pose)[:, robot.link_index[tool_link(robot)], :3, 3].astype(np.float32)
        edges = roadmap_segments(vertices, arrays["offsets"], arrays["targets"])
        self._nodes.append(self.server.scene.add_point_cloud("/roadmaps/vertices", points, ROADMAP_VERTICES,
                                                             point_size=0.015, point_shape="circle"))
        if len(edges):
            self._nodes.append(self.server.scene.add_line_segments("/roadmaps/edges", points[edges], ROADMAP_EDGES,
                                                                   thickness=1.5, thickness_units="screen"))

    def _clear_drawing(self) -> None:
        for node in self._nodes:
            node.remove()
        self._nodes = []
