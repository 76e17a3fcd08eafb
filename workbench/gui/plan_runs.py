"""A ``plan`` job run from a panel (Plan, Grasps, Tasks, Roadmaps): its Run and Cancel buttons
and progress bar, the job submitted on the open scene, its trees drawn live under the panel's
own root, its result handed to the panel, and the found path played back."""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np

from workbench.gui.growth import GrowthDrawing, client_backlog
from workbench.gui.jobs import JobFollower
from workbench.gui.playback import PathPlayer
from workbench.gui.robot_view import tool_link
from workbench.server.jobs import JobError

MAX_BACKLOG = 8  # messages a browser may lag behind before growth updates wait for it
TIME_LIMIT_CAP_S = 20.0  # the task tabs' default time limit: the scene's, at most this


def stopped_message(what: str, job: dict) -> str:
    """``what 1234abcd cancelled`` (or failed, with the job's error)."""
    return f"{what} {job['id'][:8]} {job['state']}" + (f": {job['error']}" if job.get("error") else "")


class PlanRun:
    """One plan job (or one of another ``kind``, such as ``roadmap``) at a time for ``panel``.

    Its controls are added where the panel's GUI is being built: with ``settings_prefix``
    (``"Grasp"``) seed and time-limit inputs ("Grasp seed", "Grasp time limit (s)", see
    :meth:`settings`), then a Run button (``run_label``; a click calls ``on_run(event)``), a
    Cancel button and a progress bar; :meth:`add_player` adds the path's slider and Play button.
    ``on_result(result)`` runs when a job succeeded, ``on_progress(data)`` with the newest
    progress of each batch of events, ``on_stopped(job)`` after a job failed or was cancelled.
    Scene nodes go under ``root`` (``root/graph``: the trees, ``root/path``: the path)."""

    def __init__(self, panel, root: str, run_label: str, on_run: Callable, on_result: Callable[[dict], None], *,
                 cancel_label: str = "Cancel", on_progress: Callable[[dict], None] | None = None,
                 on_stopped: Callable[[dict], None] | None = None, draw_growth: bool = True,
                 settings_prefix: str | None = None, kind: str = "plan"):
        gui = panel.server.gui
        self.panel, self.root, self.draw_growth, self.kind = panel, root, draw_growth, kind
        self.on_result, self.on_progress, self.on_stopped = on_result, on_progress, on_stopped
        self.seed = self.time_limit = None
        if settings_prefix is not None:
            self.seed = gui.add_number(f"{settings_prefix} seed", 0, step=1)
            self.time_limit = gui.add_number(f"{settings_prefix} time limit (s)", TIME_LIMIT_CAP_S, step=1.0)
        self.run_button = gui.add_button(run_label, icon="player-play", color="green")
        self.run_button.on_click(on_run)
        self.cancel_button = gui.add_button(cancel_label, icon="player-stop", color="red", disabled=True)
        self.cancel_button.on_click(self._on_cancel)
        self.progress = gui.add_progress_bar(0.0, animated=False)
        self.player: PathPlayer | None = None
        self.what = "plan"
        self.job_id: str | None = None
        self.last_job: dict | None = None
        self.follower: JobFollower | None = None
        self.drawing: GrowthDrawing | None = None
        self.edges_visible = True
        self._lock = threading.RLock()

    def reset_settings(self) -> None:
        """Seed and time limit from the open scene's planner settings (the time at most 20 s)."""
        if self.seed is not None:
            planner = self.panel.workspace.scene.planner
            self.seed.value = planner.seed
            self.time_limit.value = min(float(planner.time_limit), TIME_LIMIT_CAP_S)

    def settings(self) -> dict:
        """The job parameters ``seed`` and ``time_limit`` of the inputs."""
        return {"seed": int(self.seed.value), "time_limit": float(self.time_limit.value)}

    def add_player(self, folder: str, slider_label: str, button_label: str) -> PathPlayer:
        """The path's slider and Play button in a folder (labels differ per panel: browsers find
        inputs by label)."""
        with self.panel.server.gui.add_folder(folder):
            self.player = PathPlayer(self.panel, f"{self.root}/path", slider_label, button_label)
        return self.player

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
            if self.draw_growth:
                world = panel.workspace.world
                self.drawing = GrowthDrawing(panel.server.scene, world.robot, world.base_pose,
                                             link or tool_link(world.robot), root=f"{self.root}/graph")
                self.drawing.show_edges(self.edges_visible)
            self.what, self.job_id = what, job["id"]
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

    def clear(self) -> None:
        """Remove the drawn trees and path (not while a job runs: its result replaces them)."""
        if self.job_id is not None:
            return
        if self.player is not None:
            self.player.clear()
        if self.drawing is not None:
            self.drawing.clear()
            self.drawing = None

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
        waiting = next((e["data"] for e in reversed(events) if e["type"] == "waiting"), None)
        started = any(e["type"] == "state" and e["data"].get("state") == "running" for e in events)
        if waiting is not None and not started:
            self.panel.report(f"{self.what}: job {(self.job_id or '')[:8]} {waiting['reason']}")
        elif started:
            self.panel.report(f"{self.what}: job {(self.job_id or '')[:8]} running")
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
            self.job_id, self.follower, self.last_job = None, None, job
            self.run_button.disabled, self.cancel_button.disabled = False, True
        if self.drawing is not None:
            with self.panel.server.atomic():
                self.drawing.flush()  # what waited for a slow browser
        if job["state"] != "succeeded":
            self.panel.report(stopped_message(self.what, job), error=job["state"] == "failed")
            if self.on_stopped is not None:
                self.on_stopped(job)
            return
        self.progress.value = 100.0
        self.on_result(self.panel.engine.result(job["id"]))

