"""Roadmaps tab: build a stored roadmap of the open scene's static obstacles as a ``roadmap``
job, list the built ones (the jobs' ``roadmap.npz`` artefacts) and the saved ones (files in the
data directory's ``roadmaps/``), save a built one under a name, and load one: its fingerprint
is checked against the open scene (a stale roadmap says what changed) and it is drawn by the
tool link, edges as line segments and vertices as points. "Plan on this roadmap" plans the
shown start and goal on the chosen roadmap (a ``plan`` job naming the roadmap job, optionally
re-validating a stale one), draws the path and plays it back."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from workbench.gui.fields import Field, Invalid, Number, checked
from workbench.gui.growth import EDGE_BUDGET
from workbench.gui.panels.base import Panel
from workbench.gui.plan_runs import PlanRun, seed_rule, time_limit_rule
from workbench.gui.robot_view import tool_link
from workbench.gui.wording import outcome, path_length
from workbench.paths import atomic_write
from workbench.planning import catalog
from workbench.server.store import NotFoundError
from workbench.tasks.jobs import ROADMAP_FILE
from workbench.tasks.roadmaps import RoadmapError, load_roadmap, read_roadmap

ROADMAP_EDGES, ROADMAP_VERTICES = (0, 160, 170), (0, 110, 120)
NONE = "(none yet)"
# what loading a stale roadmap notes (workbench.tasks.roadmaps.load_roadmap), unlike the build's notes
LOADING_NOTES = ("re-validated", "static obstacles removed")
FILE_NAME = re.compile(r"[A-Za-z0-9_.-]{1,64}")
DEFAULT_SAMPLES, MAX_SAMPLES, DEFAULT_BUILD_S = 500, 10_000_000, 120.0   # MAX_SAMPLES: the roadmap job's


def roadmap_answer(result: dict, metric_unit: float = 0.01) -> str:
    """A plan result on a stored roadmap in one line: status, query time (and the graph
    search's share), path (its length in metric units of ``metric_unit`` metres), the roadmap's
    size, and whether re-validation dropped anything."""
    details = result.get("details", {})
    roadmap = details.get("roadmap", {})
    loading = [note for note in roadmap.get("notes", []) if note.startswith(LOADING_NOTES)]
    search = details.get("planner_time_s")
    text = (f"**{result['status']}** in {1000 * result['planning_time_s']:.1f} ms"
            + (f" (graph search {1000 * search:.1f} ms)" if search is not None else "")
            + (f" · path length {path_length(result['path_length'], metric_unit)} over {len(result['path'])} waypoints"
               if result["path"] else "")
            + f" · roadmap {roadmap.get('vertices', '?')} vertices, {roadmap.get('edges', '?')} edges")
    return text + " · " + ("; ".join(loading) if loading else "no re-validation: the roadmap matched the scene")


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
        builders = catalog.planner_names("roadmap")
        self.builder = gui.add_dropdown("Roadmap planner", list(builders), initial_value=builders[0])
        self.samples = Field(gui, "Roadmap samples", DEFAULT_SAMPLES, Number(integer=True, minimum=1, maximum=MAX_SAMPLES))
        self.seed = Field(gui, "Roadmap seed", 0, seed_rule())
        self.time_limit = Field(gui, "Build time limit (s)", DEFAULT_BUILD_S, time_limit_rule(self.engine))
        self.building = PlanRun(self, "/roadmaps/build", "Build roadmap", self._on_build, self._on_built,
                                cancel_label="Cancel build", draw_growth=False, kind="roadmap",
                                on_other_scene=lambda job: self._list())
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
        with gui.add_folder("Query the chosen roadmap"):
            self.revalidate = gui.add_checkbox("Re-validate a stale roadmap", False)
            self.query = PlanRun(self, "/roadmaps/query", "Plan on this roadmap", self._on_query, self._on_answer,
                                 cancel_label="Cancel query", draw_growth=False)
            self.answer = gui.add_markdown("")
        self.query.add_player("Path on the roadmap", "Roadmap path position", "Play roadmap path")
        self.folder = Path(self.engine.store.data_dir) / "roadmaps"
        self.entries: dict[str, Path | str] = {}   # label -> saved file, or id of the job that built it
        self._nodes: list = []
        self.workspace.on("opened", self._on_opened)
        self.workspace.on("scene", self._on_scene)
        self._on_opened()

    def close(self) -> None:
        self.building.close()
        self.query.close()

    def _on_opened(self) -> None:
        self._clear_drawing()
        self._forget_answer()
        self.info.content = self.name.value = ""
        self.samples.set(DEFAULT_SAMPLES)
        self.seed.set(0)
        self.time_limit.set(DEFAULT_BUILD_S)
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

    def _chosen_entry(self) -> Path | str:
        entry = self.entries.get(self.choice.value)
        if entry is None:
            raise RoadmapError("no roadmap chosen: build one first")
        return entry

    def _chosen_file(self) -> Path:
        entry = self._chosen_entry()
        if isinstance(entry, Path):
            return entry
        return self.engine.artefact(entry, ROADMAP_FILE)[0]

    def _job_of(self, entry: Path | str) -> str:
        """The roadmap job a plan job can name: a built entry's, or for a saved file the listed
        built roadmap it is a byte-for-byte copy of."""
        if isinstance(entry, str):
            return entry
        data = entry.read_bytes()
        for job_id in (e for e in self.entries.values() if isinstance(e, str)):
            built = self.engine.artefact(job_id, ROADMAP_FILE)[0]
            if built.stat().st_size == len(data) and built.read_bytes() == data:
                return job_id
        raise RoadmapError(f"saved roadmap {entry.stem} is no copy of a built roadmap job this server keeps: a plan "
                           f"job names a roadmap job (query the file with `workbench roadmap query`)")

    # ------------------------------------------------------------------ building
    def _on_build(self, event) -> None:
        try:
            samples, seed, time_limit = checked(self.samples, self.seed, self.time_limit)
        except Invalid as error:
            self.report(f"not built: {error}", error=True, event=event)
            return
        params = {"planner": self.builder.value, "samples": samples, "seed": seed, "time_limit": float(time_limit),
                  "active_joints": list(self.workspace.active)}
        self.building.start(params, self.workspace.problem_data(), event, "roadmap build")

    def _on_built(self, summary: dict) -> None:
        job_id = self.building.last_job["id"]
        label = f"built {job_id[:8]}: {summary['planner']}, {summary['vertices']} vertices"
        self._list(label)
        self.report(f"roadmap {job_id[:8]} built: {summary['vertices']:,} vertices, {summary['edges']:,} edges, "
                    f"{summary['components']} component(s) in {summary['build_time_s']:.1f} s")
        self._load()

    # ------------------------------------------------------------------ planning on a roadmap
    def _on_query(self, event) -> None:
        try:
            roadmap = self._job_of(self._chosen_entry())
        except (RoadmapError, NotFoundError) as error:
            self.report(str(error), error=True, event=event)
            return
        params = {"roadmap": roadmap, "revalidate": bool(self.revalidate.value)}
        if self.query.start(params, self.workspace.problem_data(), event, f"plan on roadmap {roadmap[:8]}"):
            self.answer.content = ""

    def _on_answer(self, result: dict) -> None:
        self.answer.content = roadmap_answer(result, self.workspace.world.robot.metric_unit)
        self.report(f"planned on the roadmap: {outcome(result)}", error=not result["path"])
        if result["path"]:
            self.query.show_path(result["path"])

    def _on_scene(self) -> None:
        self._forget_answer()
        if self._nodes:
            self._load()  # check the drawn roadmap against the edited scene again

    def _forget_answer(self) -> None:
        self.answer.content = ""
        self.query.clear()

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
        shown = (f" (drawn: every vertex and {EDGE_BUDGET:,} of the edges, evenly chosen: the drawing's budget)"
                 if info["edges"] > EDGE_BUDGET else "")
        self.info.content = (f"{info['planner']}: {info['vertices']:,} vertices, {info['edges']:,} edges{shown}, "
                             f"{info['components']} component(s), {info['samples']:,} samples, "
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
        if len(edges) > EDGE_BUDGET:  # an even share of them: the whole roadmap's spread, in the budget
            edges = edges[np.linspace(0, len(edges) - 1, EDGE_BUDGET).round().astype(int)]
        self._nodes.append(self.server.scene.add_point_cloud("/roadmaps/vertices", points, ROADMAP_VERTICES,
                                                             point_size=0.015, point_shape="circle"))
        if len(edges):
            self._nodes.append(self.server.scene.add_line_segments("/roadmaps/edges", points[edges], ROADMAP_EDGES,
                                                                   thickness=1.5, thickness_units="screen"))

    def _clear_drawing(self) -> None:
        for node in self._nodes:
            node.remove()
        self._nodes = []
