"""A ``plan`` job run from a panel (Plan, Grasps, Tasks, Roadmaps): its Run and Cancel buttons
and progress bar, the job submitted on the open scene, its place in the queue, its trees drawn
live under the panel's own root (within the drawing's budget), its result handed to the panel,
and the found path played back.

A job belongs to the scene that was open when it started: when another scene opens, its
drawing goes at once and its result is not drawn (it would be another scene's), and the panel
says so when it ends."""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np

from workbench.gui.fields import Field, Number, checked
from workbench.gui.growth import EDGE_BUDGET, GrowthDrawing, client_backlog
from workbench.gui.jobs import JobFollower
from workbench.gui.playback import PathPlayer
from workbench.gui.robot_view import tool_link
from workbench.gui.wording import job_news, stopped
from workbench.scenes.schema import MAX_SEED
from workbench.server.jobs import JobError

MAX_BACKLOG = 8  # messages a browser may lag behind before growth updates wait for it
TIME_LIMIT_CAP_S = 20.0  # the task tabs' default time limit: the scene's, at most this


def seed_rule() -> Number:
    return Number(integer=True, minimum=0, maximum=MAX_SEED)


def time_limit_rule(engine) -> Number:
    """More than 0 s, at most the server's limit (``limits.max_time_limit_s``)."""
    return Number(above=0.0, maximum=engine.limits.max_time_limit_s, unit="s", limit="the server's limit")


class PlanRun:
    """One plan job (or one of another ``kind``, such as ``roadmap``) at a time for ``panel``.

    Its controls are added where the panel's GUI is being built: with ``settings_prefix``
    (``"Grasp"``) seed and time-limit fields ("Grasp seed", "Grasp time limit (s)", see
    :meth:`settings`), then a Run button (``run_label``; a click calls ``on_run(event)``), a
    Cancel button and a progress bar; :meth:`add_player` adds the path's slider and Play button,
    :meth:`add_clear_button` a button that removes the drawing.
    ``on_result(result)`` runs when a job succeeded, ``on_progress(data)`` with the newest
    progress of each batch of events, ``on_stopped(job)`` after a job failed or was cancelled,
    ``on_other_scene(job)`` when a job of a scene no longer open ended (its result is not shown).
    Scene nodes go under ``root`` (``root/graph``: the trees, ``root/path``: the path)."""

    def __init__(self, panel, root: str, run_label: str, on_run: Callable, on_result: Callable[[dict], None], *,
                 cancel_label: str = "Cancel", on_progress: Callable[[dict], None] | None = None,
                 on_stopped: Callable[[dict], None] | None = None, draw_growth: bool = True,
                 settings_prefix: str | None = None, kind: str = "plan",
                 on_other_scene: Callable[[dict], None] | None = None):
        gui = panel.server.gui
        self.panel, self.root, self.draw_growth, self.kind = panel, root, draw_growth, kind
        self.on_result, self.on_progress, self.on_stopped = on_result, on_progress, on_stopped
        self.on_other_scene = on_other_scene
        self.seed = self.time_limit = None
        if settings_prefix is not None:
            self.seed = Field(gui, f"{settings_prefix} seed", 0, seed_rule())
            self.time_limit = Field(gui, f"{settings_prefix} time limit (s)", TIME_LIMIT_CAP_S,
                                    time_limit_rule(panel.engine))
        self.run_button = gui.add_button(run_label, icon="player-play", color="green")
        self.run_button.on_click(on_run)
        self.cancel_button = gui.add_button(cancel_label, icon="player-stop", color="red", disabled=True)
        self.cancel_button.on_click(self._on_cancel)
        self.progress = gui.add_progress_bar(0.0, animated=False)
        self.player: PathPlayer | None = None
        self.clear_button = None
        self.what = "plan"
        self.job_id: str | None = None
        self.job_scene: tuple[int, str] | None = None  # (workspace opening, scene id) the running job plans
        self.last_job: dict | None = None
        self.follower: JobFollower | None = None
        self.drawing: GrowthDrawing | None = None
        self.edges_visible = True
        self.edge_budget = EDGE_BUDGET
        self._lock = threading.RLock()
        panel.workspace.on("opened", self._on_opened)

    def reset_settings(self) -> None:
        """Seed and time limit from the open scene's planner settings (the time at most 20 s)."""
        if self.seed is not None:
            planner = self.panel.workspace.scene.planner
            self.seed.set(planner.seed)
            self.time_limit.set(min(float(planner.time_limit), TIME_LIMIT_CAP_S))

    def settings(self) -> dict:
        """The job parameters ``seed`` and ``time_limit`` of the fields; :class:`Invalid` while one
        shows a refused value."""
        seed, time_limit = checked(self.seed, self.time_limit)
        return {"seed": seed, "time_limit": float(time_limit)}

    def add_player(self, folder: str, slider_label: str, button_label: str) -> PathPlayer:
        """The path's slider and Play button in a folder (labels differ per panel: browsers find
        inputs by label)."""
        with self.panel.server.gui.add_folder(folder):
            self.player = PathPlayer(self.panel, f"{self.root}/path", slider_label, button_label)
        return self.player

    def add_clear_button(self, label: str, on_clear: Callable[[], None] | None = None) -> None:
        """A button that removes the drawn trees and path (``on_clear`` then tidies the panel)."""
        self.clear_button = self.panel.server.gui.add_button(label, icon="eraser")

        def clear(event) -> None:
            if self.running:
                self.panel.report(f"{self.what} is running: its drawing goes with Cancel, or when it ends",
                                  error=True, event=event)
                return
            self.clear()
            if on_clear is not None:
                on_clear()

        self.clear_button.on_click(clear)

    def show_path(self, path, link: str | None = None) -> None:
        """Draw ``path`` (K, dof) at ``link`` (default: the tool link) and make it playable."""
        if self.player is not None:
            self.player.show(np.asarray(path, dtype=float), link or tool_link(self.panel.workspace.world.robot))

    def start(self, params: dict, scene: dict, event, what: str, link: str | None = None) -> bool:
        """Submit the job (a refusal is reported in the panel) and draw its growth at ``link``
        (default: the tool link); True when it was submitted."""
        panel = self.panel
        with self._lock:
            if self.job_id is not None:
                panel.report(f"{self.what} is running: cancel it first", error=True, event=event)
                return False
            try:
                job = panel.engine.submit(self.kind, params, scene=scene)
            except (JobError, ValueError) as error:
                panel.report(str(error), error=True, event=event)
                return False
            self.clear()
            workspace = panel.workspace
            if self.draw_growth:
                world = workspace.world
                self.drawing = GrowthDrawing(panel.server.scene, world.robot, world.base_pose,
                                             link or tool_link(world.robot), root=f"{self.root}/graph",
                                             max_edges=self.edge_budget)
                self.drawing.show_edges(self.edges_visible)
            self.what, self.job_id = what, job["id"]
            self.job_scene = (workspace.openings, workspace.scene_id)
            self.run_button.disabled, self.cancel_button.disabled = True, False
            self.progress.value = 0.0
            panel.report(f"{what}: job {job['id'][:8]} {job['state']}")
            self.follower = JobFollower(panel.engine, job["id"], self._on_events, self._on_end)
            return True

    def show_edges(self, visible: bool) -> None:
        """Draw the trees' edges (or only their vertices), now and in the next jobs."""
        self.edges_visible = visible
        if self.drawing is not None:
            self.drawing.show_edges(visible)

    @property
    def running(self) -> bool:
        return self.job_id is not None

    @property
    def of_open_scene(self) -> bool:
        """Whether the running (or last) job plans the scene that is open now."""
        return self.job_scene is None or self.job_scene[0] == self.panel.workspace.openings

    def clear(self) -> None:
        """Remove the drawn trees and path (not while a job runs: its result replaces them)."""
        if self.job_id is not None:
            return
        self._remove_drawing()

    def _remove_drawing(self) -> None:
        if self.player is not None:
            self.player.clear()
        drawing, self.drawing = self.drawing, None
        if drawing is not None:
            drawing.clear()

    def _on_opened(self) -> None:
        """Another scene: the drawing goes, also that of a job still running (its growth and
        result are another scene's from now on)."""
        with self._lock:
            self._remove_drawing()
            self.progress.value = 0.0
            if self.job_id is not None:
                self.panel.report(f"{self.what} {self.job_id[:8]} still runs on scene {self.job_scene[1]}, which is "
                                  "no longer open: its result will not be drawn (Cancel stops it)")

    def close(self) -> None:
        if self.player is not None:
            self.player.close()
        if self.follower is not None:
            self.follower.stop()

    def _on_cancel(self, event) -> None:
        job_id = self.job_id
        if job_id is not None:
            try:
                self.panel.engine.cancel(job_id)
            except JobError as error:
                self.panel.report(str(error), error=True, event=event)

    def _on_events(self, events: list[dict]) -> None:
        if not self.of_open_scene:
            return
        news = job_news(events)
        if news is not None:
            self.panel.report(f"{self.what}: job {(self.job_id or '')[:8]} {news}")
        drawing = self.drawing
        if drawing is not None:
            for event in events:
                if event["type"] == "growth":
                    drawing.add(event["data"])
        progress = next((e["data"] for e in reversed(events) if e["type"] == "progress"), None)
        if progress is not None:
            if progress.get("fraction") is not None:
                self.progress.value = 100.0 * progress["fraction"]
            if self.on_progress is not None:
                self.on_progress(progress)
        if drawing is not None and client_backlog(self.panel.server) <= MAX_BACKLOG:
            with self.panel.server.atomic():
                drawing.flush()

    def _on_end(self, job: dict) -> None:
        with self._lock:
            same_scene = self.of_open_scene
            scene_id = self.job_scene[1] if self.job_scene else ""
            self.job_id, self.follower, self.last_job = None, None, job
            self.run_button.disabled, self.cancel_button.disabled = False, True
        if not same_scene:
            self.panel.report(f"{self.what} {job['id'][:8]} of scene {scene_id} {job['state']}; not shown: "
                              f"scene {self.panel.workspace.scene_id} is open now")
            if self.on_other_scene is not None:
                self.on_other_scene(job)
            return
        if self.drawing is not None:
            with self.panel.server.atomic():
                self.drawing.flush()  # what waited for a slow browser
        if job["state"] != "succeeded":
            self.progress.value = 0.0  # a full bar would say it was done
            self.panel.report(stopped(self.what, job), error=job["state"] == "failed")
            if self.on_stopped is not None:
                self.on_stopped(job)
            return
        self.progress.value = 100.0
        self.on_result(self.panel.engine.result(job["id"]))

