"""Where a newly opened scene is looked at from: the robot in the middle of the view, from a
direction in which no obstacle stands between the camera and the robot.

The preferred view is from behind the robot's left shoulder, slightly above (the view the
workbench always had); in a scene where an obstacle hides the robot from there (Justin's
``justin_wall_0.5``: a wall right behind it) the camera goes round the robot and up until the
sight lines to the robot's links are clear, or as clear as they get. Obstacles count with their
axis-aligned bounding boxes, which is conservative for rotated ones."""

from __future__ import annotations

import math

import numpy as np

PREFERRED = np.array([-2.4, -3.0, 1.9])   # from the robot's centre, for a robot of REFERENCE_RADIUS
REFERENCE_RADIUS = 1.35                   # m: the KR16's links at its start pose, with their reach
LINK_REACH = 0.25                         # m: how far a link's geometry reaches beyond its frame
AZIMUTH_STEPS = 12                        # 30 degrees apart
ELEVATIONS = (None, math.radians(45), math.radians(65))   # None: the preferred view's own


def obstacle_boxes(scene, folder=None) -> np.ndarray:
    """(n, 2, 3) lower and upper corners of the scene's obstacles' world bounding boxes."""
    boxes = []
    for spec in scene.obstacles:
        corners = _local_corners(spec, folder)
        world = corners @ spec.pose()[:3, :3].T + spec.pose()[:3, 3]
        boxes.append((world.min(axis=0), world.max(axis=0)))
    return np.array(boxes, dtype=float).reshape(-1, 2, 3)


def _local_corners(spec, folder) -> np.ndarray:
    if spec.shape == "box":
        half = np.asarray(spec.size, dtype=float) / 2
    elif spec.shape == "sphere":
        half = np.full(3, float(spec.radius))
    elif spec.shape in ("cylinder", "capsule"):
        cap = float(spec.radius) if spec.shape == "capsule" else 0.0
        half = np.array([spec.radius, spec.radius, float(spec.length) / 2 + cap], dtype=float)
    else:
        from workbench.scenes.world import obstacle_from_spec

        return np.asarray(obstacle_from_spec(spec, folder).shape.vertices, dtype=float)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    return signs * half


def blocked(start: np.ndarray, ends: np.ndarray, boxes: np.ndarray) -> int:
    """How many of the segments from ``start`` to each of ``ends`` (m, 3) pass through a box."""
    if not len(boxes) or not len(ends):
        return 0
    direction = ends - start                                   # (m, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        inverse = 1.0 / direction
        low = (boxes[None, :, 0, :] - start) * inverse[:, None, :]   # (m, n, 3)
        high = (boxes[None, :, 1, :] - start) * inverse[:, None, :]
    near = np.nan_to_num(np.minimum(low, high), nan=-np.inf)
    far = np.nan_to_num(np.maximum(low, high), nan=np.inf)
    enter, leave = near.max(axis=2), far.min(axis=2)
    # a box the segment passes through before it reaches the link (a box around the link
    # itself, a floor it stands on, hides it from every side alike and decides nothing)
    hits = (enter <= leave) & (leave > 0.0) & (enter < 0.98) & (enter > 0.0)
    return int(hits.any(axis=1).sum())


def robot_points(robot, q: np.ndarray, base_pose: np.ndarray) -> np.ndarray:
    """(n, 3) positions of the links that have geometry (a mobile base's world frame has none)."""
    links = sorted({robot.link_index[shape.link] for shape in robot.shapes}) or list(range(len(robot.links)))
    return robot.fk(np.asarray(q, dtype=float)[None, :], base_pose)[0, links, :3, 3]


def view(link_positions: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(camera position, look-at point)`` for a robot whose links are at ``link_positions``
    (n, 3), among obstacles of bounding ``boxes``; farther away for a larger robot."""
    points = np.asarray(link_positions, dtype=float).reshape(-1, 3)
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    radius = float(np.linalg.norm(points - centre, axis=1).max()) + LINK_REACH
    distance = np.linalg.norm(PREFERRED) * max(1.0, radius / REFERENCE_RADIUS)
    azimuth0 = math.atan2(PREFERRED[1], PREFERRED[0])
    elevation0 = math.asin(PREFERRED[2] / np.linalg.norm(PREFERRED))
    best = None
    for elevation in ELEVATIONS:
        elevation = elevation0 if elevation is None else elevation
        for step in sorted(range(AZIMUTH_STEPS), key=lambda k: min(k, AZIMUTH_STEPS - k)):
            azimuth = azimuth0 + 2 * math.pi * step / AZIMUTH_STEPS
            offset = distance * np.array([math.cos(elevation) * math.cos(azimuth),
                                          math.cos(elevation) * math.sin(azimuth), math.sin(elevation)])
            hidden = blocked(centre + offset, points, boxes)
            if best is None or hidden < best[0]:
                best = (hidden, centre + offset)
            if hidden == 0:
                return best[1], centre
    return best[1], centre
