"""A ``plan`` job run from a panel other than Plan (grasp sets, tasks): submitted on the open
scene, its trees drawn live under the panel's own root, its progress on the panel's bar, its
Run and Cancel buttons kept in step, and its result handed to the panel."""

from __future__ import annotations

import threading
from collections.abc import Callable

from workbench.gui.growth import GrowthDrawing, client_backlog
from workbench.gui.jobs import JobFollower
from workbench.gui.panels.planning import MAX_BACKLOG
from workbench.gui.robot_view import tool_link
from workbench.server.jobs import JobError


class PlanRun:
    """One plan job at a time for ``panel``; ``on_result(result)`` runs when a job succeeds,
    ``on_progress(data)`` with each progress event's data."""

    def __init__(self, panel, root: str, run_button, cancel_button, progress, on_result: Callable[[dict], None],
                 on_progress: Callable[[dict], None] | None = None):
        self.panel, self.root = panel, root
        self.run_button, self.cancel_button, self.progress = run_button, cancel_button, progress
        self.on_result, self.on_progress = on_result, on_progress
        self.job_id: str | None = None
        self.follower: JobFollower | None = None
        self.drawing: GrowthDrawing | None = None
        self._lock = threading.RLock()
        cancel_button.on_click(self._on_cancel)

    def start(self, params: dict, scene: dict, event, what: str) -> bool:
        """Submit the job (a refusal is reported in the panel); True when it was submitted."""
        panel = self.panel
        with self._lock:
            if self.job_id is not None:
                panel.report(f"{what} is running: cancel it first", error=True, event=event)
                return False
            try:
                job = panel.engine.submit("plan", params, scene=scene)
            except (JobError, ValueError) as error:
                panel.report(str(error), error=True, event=event)
                return False
            self.clear()
            world = panel.workspace.world
            self.drawing = GrowthDrawing(panel.server.scene, world.robot, world.base_pose, tool_link(world.robot),
                                         root=self.root)
            self.job_id = job["id"]
            self.run_button.disabled, self.cancel_button.disabled = True, False
            self.progress.value = 0.0
            panel.report(f"{what}: job {job['id'][:8]} {job['state']}")
            self.follower = JobFollower(panel.engine, job["id"], self._on_events, self._on_end)
            return True

    @property
    def running(self) -> bool:
        return self.job_id is not None

    def clear(self) -> None:
        """Remove the drawn trees (not while a job runs: its result replaces them)."""
        if self.drawing is not None and self.job_id is None:
            self.drawing.clear()
            self.drawing = None

    def close(self) -> None:
        if self.follower is not None:
            self.follower.stop()

    def _on_cancel(self, event) -> None:
        if self.job_id is not None:
            try:
                self.panel.engine.cancel(self.job_id)
            except JobError as error:
                self.panel.report(str(error), error=True, event=event)

    def _on_events(self, events: list[dict]) -> None:
        for event in events:
            if event["type"] == "growth" and self.drawing is not None:
                self.drawing.add(event["data"])
            elif event["type"] == "progress":
                if event["data"].get("fraction") is not None:
                    self.progress.value = 100.0 * event["data"]["fraction"]
                if self.on_progress is not None:
                    self.on_progress(event["data"])
        if self.drawing is not None and client_backlog(self.panel.server) <= MAX_BACKLOG:
            with self.panel.server.atomic():
                self.drawing.flush()

    def _on_end(self, job: dict) -> None:
        with self._lock:
            self.job_id, self.follower = None, None
            self.run_button.disabled, self.cancel_button.disabled = False, True
        if self.drawing is not None:
            with self.panel.server.atomic():
                self.drawing.flush()  # what waited for a slow browser
        if job["state"] != "succeeded":
            self.panel.report(f"job {job['id'][:8]} {job['state']}" + (f": {job['error']}" if job.get("error") else ""),
                              error=job["state"] == "failed")
            return
        self.progress.value = 100.0
        self.on_result(self.panel.engine.result(job["id"]))
