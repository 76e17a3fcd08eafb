"""Plotly figures of a trajectory's samples: position, velocity and acceleration over time, per
joint, against the limits the trajectory kept.

"all joints" plots each moving joint as a share of its limits (position across its range from
0 to 1, velocity and acceleration from -1 to 1), so joints of different units share one
figure and the dashed red lines are every joint's limit; one joint plots it in its own units
with its own limits."""

from __future__ import annotations

from collections.abc import Collection

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from workbench.trajectory.samples import SampledTrajectory

ALL_JOINTS = "all joints (share of limit)"
MAX_POINTS = 400          # time points per trace: the browser draws a figure, not a 1 kHz log
LIMIT_LINE = {"color": "rgb(200, 30, 30)", "dash": "dash", "width": 1}
ROWS = ("position", "velocity", "acceleration")


def moving_joints(samples: SampledTrajectory) -> list[int]:
    return [int(j) for j in np.flatnonzero(np.ptp(samples.positions, axis=0) > 0)]


def trajectory_figure(samples: SampledTrajectory, lower: np.ndarray, upper: np.ndarray, joint: str = ALL_JOINTS,
                      prismatic: Collection[str] = ()) -> go.Figure:
    """The figure of ``samples`` (the robot's joint ``lower``/``upper`` limits for positions;
    velocity and acceleration limits from ``samples.info["limits"]``), for one ``joint`` by
    name or :data:`ALL_JOINTS` (``prismatic``: joints in metres, not radians)."""
    limits = samples.info.get("limits", {})
    velocity = np.array([np.nan if v is None else v for v in limits.get("velocity", [])], dtype=float)
    acceleration = np.array([np.nan if v is None else v for v in limits.get("acceleration", [])], dtype=float)
    step = max(1, int(np.ceil(len(samples) / MAX_POINTS)))
    rows = np.unique(np.append(np.arange(0, len(samples), step), len(samples) - 1))
    times = samples.time_from_start[rows]
    if joint == ALL_JOINTS:
        columns = moving_joints(samples)
        span = np.where(upper > lower, upper - lower, 1.0)
        values = [(samples.positions[rows] - lower) / span, samples.velocities[rows] / velocity,
                  samples.accelerations[rows] / acceleration]
        bounds = [(0.0, 1.0), (-1.0, 1.0), (-1.0, 1.0)]
        units = ["share of range", "share of limit", "share of limit"]
    else:
        index = samples.joint_names.index(joint)
        columns = [index]
        values = [samples.positions[rows], samples.velocities[rows], samples.accelerations[rows]]
        bounds = [(lower[index], upper[index]), (-velocity[index], velocity[index]),
                  (-acceleration[index], acceleration[index])]
        units = [("m" if joint in prismatic else "rad") + per for per in ("", "/s", "/s²")]
    figure = make_subplots(rows=3, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                           subplot_titles=[f"{name} ({unit})" for name, unit in zip(ROWS, units, strict=True)])
    palette = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"]
    for row, (data, (low, high)) in enumerate(zip(values, bounds, strict=True), start=1):
        for n, column in enumerate(columns):
            figure.add_trace(go.Scatter(x=times, y=data[:, column], mode="lines", name=samples.joint_names[column],
                                        legendgroup=samples.joint_names[column], showlegend=row == 1,
                                        line={"width": 1.5, "color": palette[n % len(palette)]}), row=row, col=1)
        for bound in (low, high):
            figure.add_hline(y=float(bound), line=LIMIT_LINE, row=row, col=1)
    figure.update_xaxes(title_text="time (s)", row=3, col=1)
    figure.update_annotations(font_size=11)
    figure.update_layout(margin={"l": 35, "r": 10, "t": 40, "b": 35}, font={"size": 10},
                         legend={"orientation": "h", "y": -0.18, "font": {"size": 9}}, showlegend=len(columns) <= 12)
    return figure

