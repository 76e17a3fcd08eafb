"""A plan's time-parameterised trajectory in the Plan tab: the settings the plan job gets
(MoveIt's scaling factors, corner blending, jerk limits), then the trajectory it made played
back in real time with a slider in seconds, and plotted against its limits.

The trajectory is made by the plan job in its worker (``params.trajectory``,
:mod:`workbench.trajectory`); this view reads its samples through the engine
(``engine.trajectory``) and only shows them: the robot's pose at a time between two samples is
interpolated linearly for display (samples are 10 ms apart by default, a 30 Hz display frame
is 33 ms)."""

from __future__ import annotations

import threading
import time

import numpy as np

from workbench.gui.fields import Field, Invalid, Number, checked
from workbench.gui.trajectory_plots import ALL_JOINTS, moving_joints, trajectory_figure
from workbench.server.jobs import JobError
from workbench.trajectory.formats import parse
from workbench.trajectory.samples import SampledTrajectory

PLAYBACK_FPS = 30.0


class TrajectoryView:
    """Adds its controls in a folder ``folder`` of the caller's GUI container; ``panel`` is the
    Plan tab (its engine, workspace and report line)."""

    def __init__(self, panel, folder: str = "Trajectory"):
        gui = panel.server.gui
        self.panel = panel
        self.samples: SampledTrajectory | None = None
        self._playing = threading.Event()
        with gui.add_folder(folder):
            self.enabled = gui.add_checkbox("Time-parameterise", True, hint="the plan job also makes a trajectory")
            scaling = Number(above=0.0, maximum=1.0)  # MoveIt's factors, as TrajectorySettings takes them
            self.velocity_scaling = Field(gui, "Max velocity scaling", 1.0, scaling, hint="in (0, 1]")
            self.acceleration_scaling = Field(gui, "Max acceleration scaling", 1.0, scaling, hint="in (0, 1]")
            self.deviation = Field(gui, "Max blend deviation (m)", 0.05, Number(minimum=0.0, maximum=10.0, unit="m"),
                                   hint="0: stop at every waypoint")
            self.jerk_limited = gui.add_checkbox("Jerk-limited (Ruckig)", False)
            self.summary = gui.add_markdown("no trajectory yet")
            self.time = gui.add_slider("Trajectory time (s)", min=0.0, max=1.0, step=0.01, initial_value=0.0,
                                       disabled=True)
            self.time.on_update(self._on_time)
            self.play_button = gui.add_button("Play trajectory", icon="player-play", disabled=True)
            self.play_button.on_click(self._on_play)
            self.plotted = gui.add_dropdown("Plot", [ALL_JOINTS], initial_value=ALL_JOINTS)
            self.plotted.on_update(lambda _: self._plot())
            self.plot = gui.add_plotly(trajectory_figure(_empty(), np.zeros(0), np.zeros(0)), aspect=1.6,
                                       visible=False)

    # ------------------------------------------------------------------ the job's settings
    def job_params(self) -> dict:
        """``{"trajectory": settings}`` for the plan job, or ``{}`` when not asked for;
        :class:`~workbench.gui.fields.Invalid` while a field shows a refused value."""
        if not self.enabled.value:
            return {}
        velocity, acceleration, deviation = checked(self.velocity_scaling, self.acceleration_scaling, self.deviation)
        return {"trajectory": {"max_velocity_scaling_factor": float(velocity),
                               "max_acceleration_scaling_factor": float(acceleration),
                               "max_deviation": float(deviation), "jerk_limited": bool(self.jerk_limited.value)}}

    # ------------------------------------------------------------------ showing a job's trajectory
    def show(self, job_id: str) -> None:
        """Read the finished plan job's trajectory and make it playable (or say why it has none)."""
        self.clear()
        if not self.enabled.value:
            return
        try:
            text, _ = self.panel.engine.trajectory(job_id, "json")
        except JobError as error:
            self.summary.content = f"no trajectory: {error}"
            return
        samples = parse(text, "json")
        self.samples = samples
        info = samples.info
        blends = f" · {info['blends']} blended corners" if "blends" in info else ""
        self._summary = self.summary.content = (
            f"**{samples.duration:.3f} s** ({info.get('method')}{blends}, {info.get('stops')} stops) · "
            f"{len(samples)} samples at {info.get('sample_rate', 0):g} Hz · velocity "
            f"x{info.get('max_velocity_scaling_factor')}, acceleration x{info.get('max_acceleration_scaling_factor')}")
        self.time.max = max(samples.duration, 0.01)
        self.time.value = 0.0
        self.time.disabled = self.play_button.disabled = False
        names = [samples.joint_names[j] for j in moving_joints(samples)]
        self.plotted.options = [ALL_JOINTS, *names]
        self.plotted.value = ALL_JOINTS
        self._plot()
        self._show_at(0.0)

    def clear(self) -> None:
        self._playing.clear()
        self.samples = None
        self.time.disabled = self.play_button.disabled = True
        self.time.value = 0.0
        self.plot.visible = False
        self._summary = self.summary.content = "no trajectory yet"

    def close(self) -> None:
        self._playing.clear()

    def _plot(self) -> None:
        samples = self.samples
        if samples is None:
            return
        robot = self.panel.workspace.world.robot
        prismatic = [name for name in robot.joint_names if robot.joints[name].type == "prismatic"]
        self.plot.figure = trajectory_figure(samples, robot.lower, robot.upper, self.plotted.value, prismatic)
        self.plot.visible = True

    # ------------------------------------------------------------------ playback
    def pose_at(self, seconds: float) -> np.ndarray | None:
        """The configuration at ``seconds``, between samples interpolated linearly (display only)."""
        samples = self.samples
        if samples is None:
            return None
        times = samples.time_from_start
        return np.array([np.interp(seconds, times, samples.positions[:, j]) for j in range(len(samples.joint_names))])

    _shown_s = 0.0
    _summary = ""

    def _show_at(self, seconds: float) -> None:
        self._shown_s = seconds
        pose = self.pose_at(seconds)
        if pose is not None:
            self.panel.workspace.set_pose(pose)

    def _on_time(self, event) -> None:
        if event.client is None or self.samples is None:
            return
        try:
            seconds = Number(minimum=0.0, maximum=self.samples.duration, unit="s").check(float(event.target.value))
        except Invalid as error:  # typed into the slider's box: never clamped without a word
            self.time.value = self._shown_s
            self.summary.content = f"{self._summary}\n\n**Not applied:** trajectory time {error}; still {self._shown_s:g} s"
            return
        self.summary.content = self._summary
        self._show_at(seconds)

    def _on_play(self, event) -> None:
        if self._playing.is_set():
            self._playing.clear()
            return
        self._playing.set()
        threading.Thread(target=self._play, name="gui-trajectory-playback", daemon=True).start()

    def _play(self) -> None:
        """Real time: the pose at the wall-clock time since Play, until the trajectory's end."""
        samples = self.samples
        started = time.monotonic()
        while self._playing.is_set() and samples is not None and samples is self.samples:
            seconds = min(samples.duration, time.monotonic() - started)
            self.time.value = round(seconds, 2)
            self._show_at(seconds)
            if seconds >= samples.duration:
                break
            time.sleep(1.0 / PLAYBACK_FPS)
        self._playing.clear()


def _empty() -> SampledTrajectory:
    return SampledTrajectory([], [0.0], np.zeros((1, 0)), np.zeros((1, 0)), np.zeros((1, 0)),
                             {"limits": {"velocity": [], "acceleration": []}})
