"""Forward kinematics of a kinematic tree: flat per-link arrays and a compiled kernel.

The tree is flattened into arrays with one entry per link in topological order (entry 0 is
the root), so one loop over the links computes every pose from its parent's: this is what
the collision kernels call per configuration (:func:`fk_links_into`). Mimic joints and
locked joints are resolved at flattening time (:func:`resolve_driver`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from workbench.compiled import kernel, preparation_step

if TYPE_CHECKING:
    from workbench.model.robot import Robot

FIXED, REVOLUTE, PRISMATIC = 0, 1, 2


class KinematicsError(ValueError):
    """A kinematic structure that cannot be flattened (a mimic cycle)."""


@dataclass(frozen=True)
class KinematicArrays:
    """The tree as flat arrays, one entry per link (entry 0 is the root)."""

    parent: np.ndarray
    origin: np.ndarray
    axis: np.ndarray
    joint_type: np.ndarray
    source: np.ndarray       # configuration index driving the joint, -1 for none
    multiplier: np.ndarray
    offset: np.ndarray       # joint value = offset + multiplier * q[source]

    @classmethod
    def from_robot(cls, robot: Robot) -> KinematicArrays:
        n = len(robot.links)
        parent = np.full(n, -1, dtype=np.int64)
        origin = np.tile(np.eye(4), (n, 1, 1))
        axis = np.zeros((n, 3))
        joint_type = np.zeros(n, dtype=np.int64)
        source = np.full(n, -1, dtype=np.int64)
        multiplier = np.zeros(n)
        offset = np.zeros(n)
        by_child = {j.child: j for j in robot.joints.values()}
        for i, link in enumerate(robot.links[1:], start=1):
            joint = by_child[link]
            parent[i] = robot.link_index[joint.parent]
            origin[i] = joint.origin
            axis[i] = joint.axis
            joint_type[i] = {"fixed": FIXED, "prismatic": PRISMATIC}.get(joint.type, REVOLUTE)
            driver, scale, shift = resolve_driver(robot, joint.name)
            if driver is None:
                offset[i] = shift
            else:
                source[i], multiplier[i], offset[i] = robot.joint_index[driver], scale, shift
        return cls(parent, origin, axis, joint_type, source, multiplier, offset)


def resolve_driver(robot: Robot, name: str) -> tuple[str | None, float, float]:
    """Follow mimic chains to a planned joint: value = shift + scale * q[driver]."""
    scale, shift, seen = 1.0, 0.0, set()
    while True:
        if name in seen:
            raise KinematicsError(f"mimic joints form a cycle through {name!r}")
        seen.add(name)
        joint = robot.joints[name]
        if joint.type == "fixed":
            return None, 0.0, 0.0
        if name in robot.locked_joints:
            return None, 0.0, shift + scale * robot.locked_joints[name]
        if joint.mimic is None:
            return name, scale, shift
        source, multiplier, mimic_offset = joint.mimic
        shift += scale * mimic_offset
        scale *= multiplier
        name = source


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return np.array([
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ])


@kernel(allocates=False)
def fk_links_into(Q, n, base, parent, origin, axis, joint_type, source, multiplier, offset, T):
    """Link poses of configuration ``Q[n]`` into ``T`` (links, 4, 4).

    Written with scalars and indices rather than array views: numba creates a view per slice,
    which costs more than the arithmetic here.
    """
    for a in range(4):
        for b in range(4):
            T[0, a, b] = base[a, b]
    for i in range(1, parent.shape[0]):
        value = offset[i]
        if source[i] >= 0:
            value += multiplier[i] * Q[n, source[i]]
        if joint_type[i] == REVOLUTE:
            x, y, z = axis[i, 0], axis[i, 1], axis[i, 2]
            c, s = math.cos(value), math.sin(value)
            t = 1.0 - c
            r00, r01, r02 = t * x * x + c, t * x * y - s * z, t * x * z + s * y
            r10, r11, r12 = t * x * y + s * z, t * y * y + c, t * y * z - s * x
            r20, r21, r22 = t * x * z - s * y, t * y * z + s * x, t * z * z + c
            o00, o01, o02 = origin[i, 0, 0], origin[i, 0, 1], origin[i, 0, 2]
            o10, o11, o12 = origin[i, 1, 0], origin[i, 1, 1], origin[i, 1, 2]
            o20, o21, o22 = origin[i, 2, 0], origin[i, 2, 1], origin[i, 2, 2]
            m00, m01, m02 = o00 * r00 + o01 * r10 + o02 * r20, o00 * r01 + o01 * r11 + o02 * r21, o00 * r02 + o01 * r12 + o02 * r22
            m10, m11, m12 = o10 * r00 + o11 * r10 + o12 * r20, o10 * r01 + o11 * r11 + o12 * r21, o10 * r02 + o11 * r12 + o12 * r22
            m20, m21, m22 = o20 * r00 + o21 * r10 + o22 * r20, o20 * r01 + o21 * r11 + o22 * r21, o20 * r02 + o21 * r12 + o22 * r22
            m03, m13, m23 = origin[i, 0, 3], origin[i, 1, 3], origin[i, 2, 3]
        else:
            m00, m01, m02, m03 = origin[i, 0, 0], origin[i, 0, 1], origin[i, 0, 2], origin[i, 0, 3]
            m10, m11, m12, m13 = origin[i, 1, 0], origin[i, 1, 1], origin[i, 1, 2], origin[i, 1, 3]
            m20, m21, m22, m23 = origin[i, 2, 0], origin[i, 2, 1], origin[i, 2, 2], origin[i, 2, 3]
            if joint_type[i] == PRISMATIC:
                m03 += value * (m00 * axis[i, 0] + m01 * axis[i, 1] + m02 * axis[i, 2])
                m13 += value * (m10 * axis[i, 0] + m11 * axis[i, 1] + m12 * axis[i, 2])
                m23 += value * (m20 * axis[i, 0] + m21 * axis[i, 1] + m22 * axis[i, 2])
        p = parent[i]
        for a in range(3):
            p0, p1, p2, p3 = T[p, a, 0], T[p, a, 1], T[p, a, 2], T[p, a, 3]
            T[i, a, 0] = p0 * m00 + p1 * m10 + p2 * m20
            T[i, a, 1] = p0 * m01 + p1 * m11 + p2 * m21
            T[i, a, 2] = p0 * m02 + p1 * m12 + p2 * m22
            T[i, a, 3] = p0 * m03 + p1 * m13 + p2 * m23 + p3
        T[i, 3, 0] = 0.0
        T[i, 3, 1] = 0.0
        T[i, 3, 2] = 0.0
        T[i, 3, 3] = 1.0


@kernel
def fk_batch(Q, base, parent, origin, axis, joint_type, source, multiplier, offset, out):
    for n in range(Q.shape[0]):
        fk_links_into(Q, n, base, parent, origin, axis, joint_type, source, multiplier, offset, out[n])


def forward_kinematics(kinematics: KinematicArrays, Q: np.ndarray, base: np.ndarray) -> np.ndarray:
    """Poses of every link for a batch of configurations: (N, dof) -> (N, links, 4, 4)."""
    k = kinematics
    Q = np.ascontiguousarray(Q, dtype=np.float64)      # the kernel's one signature
    base = np.ascontiguousarray(base, dtype=np.float64)
    out = np.empty((Q.shape[0], k.parent.shape[0], 4, 4))
    fk_batch(Q, base, k.parent, k.origin, k.axis, k.joint_type, k.source, k.multiplier, k.offset, out)
    return out


@preparation_step("kinematics", order=10, serves="forward kinematics")
def _prepare_kinematics() -> None:
    # a root and one revolute link, as KinematicArrays.from_robot lays them out
    arrays = KinematicArrays(np.array([-1, 0], dtype=np.int64), np.tile(np.eye(4), (2, 1, 1)),
                             np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), np.array([FIXED, REVOLUTE], dtype=np.int64),
                             np.array([-1, 0], dtype=np.int64), np.array([0.0, 1.0]), np.zeros(2))
    forward_kinematics(arrays, np.zeros((1, 1)), np.eye(4))


def reference_fk(kinematics: KinematicArrays, q: np.ndarray, base: np.ndarray) -> list[np.ndarray]:
    """Plain-Python poses of every link of one configuration, the tests' reference."""
    k = kinematics
    poses = [np.asarray(base, dtype=float)]
    for i in range(1, k.parent.shape[0]):
        value = k.offset[i] + (k.multiplier[i] * q[k.source[i]] if k.source[i] >= 0 else 0.0)
        motion = np.eye(4)
        if k.joint_type[i] == REVOLUTE:
            motion[:3, :3] = rotation(k.axis[i], value)
        elif k.joint_type[i] == PRISMATIC:
            motion[:3, 3] = k.axis[i] * value
        poses.append(poses[k.parent[i]] @ k.origin[i] @ motion)
    return poses


def _shape_reach(robot: Robot) -> dict[str, float]:
    """Per link, the largest distance of a point of its shapes from the link's frame origin."""
    reach = {link: 0.0 for link in robot.links}
    for item in robot.shapes:
        reach[item.link] = max(reach[item.link],
                               float(np.linalg.norm(item.origin[:3, 3])) + item.shape.bounding_radius())
    return reach


def _joint_offset(robot: Robot, joint) -> float:
    """The largest distance of a joint's child frame origin from its parent's: the joint's
    offset plus, for a prismatic joint that is not locked, its largest travel."""
    travel = 0.0
    if joint.type == "prismatic" and joint.name not in robot.locked_joints and math.isfinite(joint.lower):
        travel = max(abs(joint.lower), abs(joint.upper))
    return float(np.linalg.norm(joint.origin[:3, 3])) + travel


def joint_reach(robot: Robot) -> np.ndarray:
    """Per joint, the largest distance a unit of its motion moves any point of the robot's
    shapes (metres per radian or per metre): the distance from the joint's axis of any point
    of the parts it moves, bounded along the kinematic chain so that it holds in every
    configuration; a prismatic joint gives 1, a joint driving mimic joints adds theirs. A
    motion that changes joint j by dq_j moves no point by more than sum_j |dq_j| reach_j."""
    children: dict[str, list] = {link: [] for link in robot.links}
    for joint in robot.joints.values():
        children[joint.parent].append(joint)
    shape_reach = _shape_reach(robot)

    def reach_below(link: str) -> float:
        """Largest distance of any point at or below ``link`` from its frame origin."""
        best = shape_reach[link]
        for joint in children[link]:
            best = max(best, _joint_offset(robot, joint) + reach_below(joint.child))
        return best

    def own_weight(joint) -> float:
        return 1.0 if joint.type == "prismatic" else reach_below(joint.child)

    weights = np.zeros(robot.dof)
    for i, name in enumerate(robot.joint_names):
        weights[i] = own_weight(robot.joints[name])
    # a joint that drives mimic joints moves their subtrees too (triangle inequality)
    for joint in robot.joints.values():
        if joint.mimic is None or joint.type == "fixed":
            continue
        driver, scale, _ = resolve_driver(robot, joint.name)
        if driver is not None:
            weights[robot.joint_index[driver]] += abs(scale) * own_weight(joint)
    return weights


def _mover_reach(robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every joint that moves (a planned joint, or a mimic joint with a planned driver): its
    driver's index, how far a unit of the driver moves each link's points through this joint
    (``reach[m, l]``, 0 when the joint is not on l's chain) and whether it lies on l's chain
    (``chain[m, l]``)."""
    parent_joint = {joint.child: joint for joint in robot.joints.values()}
    shape_reach = _shape_reach(robot)
    index = robot.joint_index
    movers: dict[str, tuple[int, float]] = {}
    for joint in robot.joints.values():
        if joint.type == "fixed":
            continue
        if joint.name in index:
            movers[joint.name] = (index[joint.name], 1.0)
        elif joint.mimic is not None:
            driver, scale, _ = resolve_driver(robot, joint.name)
            if driver is not None:
                movers[joint.name] = (index[driver], abs(scale))
    row = {name: m for m, name in enumerate(movers)}
    reach = np.zeros((len(movers), len(robot.links)))
    chain = np.zeros((len(movers), len(robot.links)), dtype=bool)
    for l, link in enumerate(robot.links):
        distance, node = shape_reach[link], link      # farthest point of l from node's frame origin
        while node in parent_joint:
            joint = parent_joint[node]
            if joint.name in row:
                moved = 1.0 if joint.type == "prismatic" else distance   # its axis passes through node's origin
                reach[row[joint.name], l] = movers[joint.name][1] * moved
                chain[row[joint.name], l] = True
            distance += _joint_offset(robot, joint)
            node = joint.parent
    drivers = np.array([driver for driver, _ in movers.values()], dtype=np.int64)
    return drivers, reach, chain


def link_reach(robot: Robot) -> np.ndarray:
    """Per planned joint j and link l, the largest distance a unit of j's motion moves a point
    of l's shapes, in any configuration (``reach[j, l]``, metres per radian or per metre; 0
    when j does not move l), through j itself and the mimic joints it drives. The bound of
    :func:`joint_reach` for one link at a time: a motion moves l's points by at most
    sum_j |dq_j| reach[j, l]."""
    drivers, reach, _ = _mover_reach(robot)
    total = np.zeros((robot.dof, len(robot.links)))
    np.add.at(total, drivers, reach)
    return total


def pair_reach(robot: Robot, link_a: np.ndarray, link_b: np.ndarray) -> np.ndarray:
    """Per planned joint j and link pair k, the largest distance a unit of j's motion moves
    the points of link ``link_a[k]`` relative to those of ``link_b[k]`` (``reach[j, k]``).

    The two chains share the joints from the root to where they branch; those move both
    links as one rigid body (distances between them are measured in the frame where the
    chains part), so only the joints, own or mimic, on exactly one of the chains count. A
    torso joint that drives mimic joints further up the torso thus moves neither a hand's
    fingers relative to its palm nor one arm relative to the other."""
    drivers, reach, chain = _mover_reach(robot)
    link_a, link_b = np.asarray(link_a, dtype=np.int64), np.asarray(link_b, dtype=np.int64)
    moved = reach[:, link_a] * ~chain[:, link_b] + reach[:, link_b] * ~chain[:, link_a]
    total = np.zeros((robot.dof, len(link_a)))
    np.add.at(total, drivers, moved)
    return total
