"""A planned path in the workspace: drawn as a link's trace and played back on the shown robot
with a slider and a Play button. Every panel that shows paths (plan, grasp sets, tasks,
roadmap queries) owns one."""

from __future__ import annotations

import threading
import time

import numpy as np

from workbench.gui.fields import Invalid, Number

DENSE_SAMPLES = 240  # configurations along the path, evenly spaced in C-space
PLAYBACK_SECONDS = 4.0
PLAYBACK_FPS = 30.0
PATH_COLOUR = (220, 30, 30)


def path_positions(path: np.ndarray, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Configurations along a waypoint path, evenly spaced by C-space distance, and the
    fraction of the way at each."""
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(steps)])
    total = along[-1] if along[-1] > 0 else 1.0
    fractions = np.linspace(0.0, 1.0, samples)
    configurations = np.array([np.interp(fractions * total, along, path[:, j]) for j in range(path.shape[1])]).T
    return configurations, fractions


class PathPlayer:
    """Adds a position slider and a Play button (in the caller's current GUI container; labels
    differ per panel, as browsers find inputs by label) and draws paths under ``node``;
    :meth:`show` takes a (K, dof) waypoint path."""

    def __init__(self, panel, node: str, slider_label: str, button_label: str):
        gui = panel.server.gui
        self.panel, self.node = panel, node
        self.position = gui.add_slider(slider_label, min=0.0, max=1.0, step=0.001, initial_value=0.0,
                                       disabled=True)
        self.position.on_update(self._on_position)
        self.play_button = gui.add_button(button_label, icon="player-play", disabled=True)
        self.play_button.on_click(self._on_play)
        self.dense = np.zeros((0, 0))
        self._line = None
        self._playing = threading.Event()

    def show(self, path: np.ndarray, link: str) -> None:
        """Draw ``path`` at ``link`` and show its first configuration."""
        self.clear()
        world = self.panel.workspace.world
        if len(path) == 0:
            return
        self.dense, _ = path_positions(np.asarray(path, dtype=float), DENSE_SAMPLES)
        points = world.robot.fk(self.dense, world.base_pose)[:, world.robot.link_index[link], :3, 3]
        segments = np.stack([points[:-1], points[1:]], axis=1)
        self._line = self.panel.server.scene.add_line_segments(self.node, segments, PATH_COLOUR, thickness=5.0,
                                                               thickness_units="screen")
        self.position.disabled = self.play_button.disabled = False
        self.position.value = self._fraction = 0.0
        self.panel.workspace.set_pose(self.dense[0])

    def clear(self) -> None:
        self._playing.clear()
        if self._line is not None:
            self._line.remove()
            self._line = None
        self.dense = np.zeros((0, 0))
        self.position.disabled = self.play_button.disabled = True

    def close(self) -> None:
        self._playing.clear()

    _fraction = 0.0

    def _show_at(self, fraction: float) -> None:
        self._fraction = fraction
        dense = self.dense
        if len(dense):
            self.panel.workspace.set_pose(dense[round(fraction * (len(dense) - 1))])

    def _on_position(self, event) -> None:
        if event.client is None:
            return
        try:
            fraction = Number(minimum=0.0, maximum=1.0).check(float(event.target.value))
        except Invalid as error:  # typed into the slider's box: never clamped without a word
            self.position.value = self._fraction
            self.panel.report(f"Not applied: {self.position.label} {error} (0 is the start, 1 the goal); "
                              f"still {self._fraction:g}", error=True)
            return
        self._show_at(fraction)

    def _on_play(self, event) -> None:
        if self._playing.is_set():
            self._playing.clear()
            return
        self._playing.set()
        threading.Thread(target=self._play, name="gui-path-playback", daemon=True).start()

    def _play(self) -> None:
        started = time.monotonic()
        while self._playing.is_set() and len(self.dense):
            fraction = min(1.0, (time.monotonic() - started) / PLAYBACK_SECONDS)
            self.position.value = fraction
            self._show_at(fraction)
            if fraction >= 1.0:
                break
            time.sleep(1.0 / PLAYBACK_FPS)
        self._playing.clear()
