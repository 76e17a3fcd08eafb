"""The robot as the compiled filters see it: FK arrays, each primitive's frame in its link,
its reach sphere over all configurations, and the self pairs' sphere-pass layout."""

from __future__ import annotations

import numpy as np

from workbench.collision.shapes import KernelShape
from workbench.model.kinematics import FIXED, PRISMATIC
from workbench.model.robot import Robot


def kinematics_arrays(robot: Robot, base_pose: np.ndarray) -> tuple:
    """The FK arrays, cut after the last link that carries a shape: links are in topological
    order, so the links beyond it (tool frames) need no FK for collision checking."""
    k = robot.kinematics
    used = max((robot.link_index[s.link] for s in robot.shapes), default=0) + 1
    return (np.ascontiguousarray(base_pose, dtype=np.float64), *(np.ascontiguousarray(a[:used]) for a in (
        k.parent, k.origin, k.axis, k.joint_type, k.source, k.multiplier, k.offset)))


def robot_frames(robot: Robot, shapes: list[KernelShape]) -> tuple[np.ndarray, np.ndarray]:
    """Per primitive: the index of its link and its kernel frame in that link."""
    link_of = np.array([robot.link_index[s.link] for s in robot.shapes], dtype=np.int64)
    local = np.array([s.origin @ p.offset for s, p in zip(robot.shapes, shapes)]).reshape(-1, 4, 4)
    return link_of, np.ascontiguousarray(local)


def self_pair_arrays(pairs: np.ndarray, radius: np.ndarray, margin: float) -> tuple:
    """(pairs, squared reach) of the self pairs, the layout of the kernels' sphere pass."""
    pairs = np.ascontiguousarray(pairs, dtype=np.int64)
    return pairs, (radius[pairs[:, 0]] + radius[pairs[:, 1]] + margin) ** 2


def shape_poses(robot: Robot, q: np.ndarray, base_pose: np.ndarray) -> list[np.ndarray]:
    """World poses of the robot's shapes by the plain-Python FK (the reference's own FK)."""
    links = robot.fk_reference(q, base_pose)
    return [links[s.link] @ s.origin for s in robot.shapes]


def reach_spheres(robot: Robot, base_pose: np.ndarray, shapes: list[KernelShape]) -> tuple[np.ndarray, np.ndarray]:
    """Per robot primitive, a fixed sphere (centres, radii) that contains it in every
    configuration, for dropping obstacles it can never reach.

    The frame of the first moving joint above a primitive does not move when that joint is
    revolute (it only turns about its origin); everything below it lies within the summed
    lengths of the joint offsets (plus prismatic travel) from that point. Primitives of the
    root body get their own radius (they never move and are tested once against each
    obstacle, see :mod:`workbench.collision.layers`).
    """
    k = robot.kinematics
    link_T = robot.fk(robot.home()[None, :], base_pose)[0]
    largest = np.maximum(np.abs(robot.lower), np.abs(robot.upper))
    travel = np.zeros(len(robot.links))
    for i in range(1, len(robot.links)):
        if k.joint_type[i] == PRISMATIC:  # prismatic: the frame moves along the axis by up to this
            stroke = abs(k.multiplier[i]) * largest[k.source[i]] if k.source[i] >= 0 else 0.0
            travel[i] = abs(k.offset[i]) + stroke if np.isfinite(stroke) else np.inf
    centres, radii = [], []
    for shape, local, prim in zip(robot.shapes, robot_frames(robot, shapes)[1], shapes):
        link = robot.link_index[shape.link]
        reach = float(np.linalg.norm(local[:3, 3])) + prim.radius
        anchor = None
        while link > 0:
            if k.joint_type[link] != FIXED or k.source[link] >= 0:
                anchor = link  # topmost moving joint so far
            link = k.parent[link]
        link = robot.link_index[shape.link]
        if anchor is None:
            centres.append(link_T[link] @ local[:, 3])
            radii.append(prim.radius)
            continue
        while link != anchor:
            reach += float(np.linalg.norm(k.origin[link][:3, 3])) + travel[link]
            link = k.parent[link]
        reach += travel[anchor]
        centres.append(link_T[k.parent[anchor]] @ k.origin[anchor][:, 3])
        radii.append(reach)
    return np.array(centres)[:, :3].reshape(-1, 3), np.array(radii)
