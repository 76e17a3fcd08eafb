"""The robot as the compiled filters see it: FK arrays, each primitive's frame in its link,
its reach sphere over all configurations, and the self pairs' sphere-pass layout."""

from __future__ import annotations

import hashlib
import io
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from workbench.collision import kernels as gk
from workbench.collision.mesh_cover import COVER_VERSION, MeshCover, cover_mesh
from workbench.collision.obstacles import check_robot_geometry
from workbench.collision.shapes import KernelShape, kernel_arrays, kernel_shape
from workbench.model.kinematics import FIXED, PRISMATIC
from workbench.model.robot import Robot
from workbench.model.shapes import Shape
from workbench.paths import CACHE_DIR, atomic_write


def kinematics_arrays(robot: Robot, base_pose: np.ndarray) -> tuple:
    """The FK arrays, cut after the last link that carries a shape: links are in topological
    order, so the links beyond it (tool frames) need no FK for collision checking."""
    k = robot.kinematics
    used = max((robot.link_index[s.link] for s in robot.shapes), default=0) + 1
    return (np.ascontiguousarray(base_pose, dtype=np.float64), *(np.ascontiguousarray(a[:used]) for a in (
        k.parent, k.origin, k.axis, k.joint_type, k.source, k.multiplier, k.offset)))


@dataclass(frozen=True, eq=False)
class RobotPrimitives:
    """The robot's kernel primitives: one per shape (a mesh: its hull, see
    :mod:`workbench.collision.mesh_cover`) plus witness-only spheres inside meshes, with the
    robot shape each belongs to."""

    shapes: list[KernelShape]
    shape_of: np.ndarray     # primitive -> index into robot.shapes
    link_of: np.ndarray      # primitive -> link index
    local: np.ndarray        # primitive's kernel frame in its link, (n, 4, 4)
    points: np.ndarray       # meshes' inner and outer box, hull vertices, witness points (x, y, z, 0), core planes
    witness_only: np.ndarray  # primitive proves contact only (spheres inside a mesh): no world pairs

    def arrays(self) -> tuple:
        """(link, local frame, kind, param, inner kind, inner, exact, radius, points): the
        robot tuple of the kernels."""
        return (self.link_of, self.local, *kernel_arrays(self.shapes), self.points)


def _rows(points: np.ndarray) -> np.ndarray:
    """Points as rows (x, y, z, 0) of the kernels' point array."""
    return np.column_stack([points, np.zeros(len(points))])


def robot_primitives(robot: Robot, cover_meshes: bool = True) -> RobotPrimitives:
    """Kernel primitives of every robot shape; a mesh becomes its hull with surface witness
    points and the planes of its core (:mod:`workbench.collision.mesh_cover`), plus
    witness-only spheres inside it when it has no core (or, without ``cover_meshes``, one
    bounding box that proves nothing in contact). Refuses (ValueError) a robot whose geometry
    is not finite or absurdly large (:func:`check_robot_geometry`)."""
    check_robot_geometry(robot)
    shapes, shape_of, link_of, local, points, witness_only = [], [], [], [], [np.zeros((0, 4))], []
    count = 0

    def add(shape: KernelShape, index: int, link: int, frame: np.ndarray, only_witness: bool = False) -> None:
        shapes.append(shape)
        shape_of.append(index)
        link_of.append(link)
        local.append(frame)
        witness_only.append(only_witness)

    for index, link_shape in enumerate(robot.shapes):
        link = robot.link_index[link_shape.link]
        if link_shape.shape.kind == "mesh" and cover_meshes:
            cover = _cover(link_shape.shape)
            frame = cover.frame
            first = count + 2                                  # after the two boxes
            hull = np.array([first, len(cover.hull), len(cover.core)])
            inner = np.array([first + len(cover.hull), len(cover.points), cover.dent if cover.connected else -1.0])
            add(KernelShape(gk.HULL, hull, gk.WITNESS_POINTS, inner, False, cover.radius, frame),
                index, link, link_shape.origin @ frame)
            points += [_rows(np.array([cover.inner_half, cover.half])), _rows(cover.hull), _rows(cover.points), cover.core]
            count = first + len(cover.hull) + len(cover.points) + len(cover.core)
            for x, y, z, radius, reach in cover.spheres:
                centre = frame.copy()
                centre[:3, 3] = frame[:3, :3] @ (x, y, z) + frame[:3, 3]     # the spheres are in the cover's frame
                add(KernelShape(gk.SWEPT_SPHERE, np.array([radius, 0.0, 0.0]), gk.INSCRIBED, np.array([reach, 0.0, 0.0]),
                                False, radius, centre), index, link, link_shape.origin @ centre, only_witness=True)
            continue
        shape = kernel_shape(link_shape.shape)
        add(shape, index, link, link_shape.origin @ shape.offset)
    return RobotPrimitives(shapes, np.array(shape_of, dtype=np.int64), np.array(link_of, dtype=np.int64),
                           np.ascontiguousarray(np.array(local).reshape(-1, 4, 4)),
                           np.ascontiguousarray(np.concatenate(points)), np.array(witness_only, dtype=bool))


@lru_cache(maxsize=256)
def _cover_of(vertices: bytes, faces: bytes, shape: tuple) -> MeshCover:
    """The cover of one mesh, from the disk cache (keyed by the mesh's bytes) when there."""
    digest = hashlib.sha256(vertices + faces + f"{shape}:{COVER_VERSION}".encode()).hexdigest()[:20]
    path = CACHE_DIR / "mesh_cover" / f"{digest}.npz"
    fields = ("frame", "half", "inner_half", "hull", "points", "spheres", "connected", "core", "dent")
    try:
        with np.load(path) as stored:
            return MeshCover(*(stored[name] for name in fields[:6]), bool(stored["connected"]), stored["core"],
                             float(stored["dent"]))
    except (OSError, ValueError, KeyError):
        pass
    cover = cover_mesh(np.frombuffer(vertices).reshape(shape), np.frombuffer(faces, dtype=np.int64).reshape(-1, 3))
    buffer = io.BytesIO()
    np.savez(buffer, **{name: np.asarray(getattr(cover, name)) for name in fields})
    try:
        atomic_write(path, buffer.getvalue())
    except OSError:
        pass  # a read-only cache only costs the computation next time
    return cover


def _cover(shape: Shape) -> MeshCover:
    """The cover of a mesh shape, computed once per distinct mesh."""
    vertices = np.ascontiguousarray(shape.vertices, dtype=np.float64)
    faces = np.ascontiguousarray(shape.faces, dtype=np.int64)
    return _cover_of(vertices.tobytes(), faces.tobytes(), vertices.shape)


def self_pair_arrays(pairs: np.ndarray, radius: np.ndarray, margin: float, joint_masks: np.ndarray | None = None,
                     prim_cluster: np.ndarray | None = None) -> tuple:
    """The layout of the kernels' self pass: (pairs, squared reach, group starts, group joint
    masks, group clusters, cluster starts, cluster primitives).

    Pairs are grouped by the two clusters (:func:`prim_clusters`) their primitives belong to; a
    group whose clusters' spheres are apart is proven free at once, and a batch carries a
    group's proof over to the next configuration when none of the joints in its mask (see
    :func:`pair_joint_masks`) moved. Without masks any motion clears a proof; without clusters
    there is one cluster, which proves nothing."""
    pairs = np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2)
    prim_cluster = np.zeros(len(radius), dtype=np.int64) if prim_cluster is None else np.asarray(prim_cluster)
    masks = np.full(len(pairs), -1, dtype=np.int64) if joint_masks is None else np.asarray(joint_masks, dtype=np.int64)
    first = np.minimum(prim_cluster[pairs[:, 0]], prim_cluster[pairs[:, 1]])
    second = np.maximum(prim_cluster[pairs[:, 0]], prim_cluster[pairs[:, 1]])
    order = np.lexsort((second, first))
    pairs, masks, first, second = np.ascontiguousarray(pairs[order]), masks[order], first[order], second[order]
    new_group = np.r_[True, (first[1:] != first[:-1]) | (second[1:] != second[:-1])] if len(pairs) else np.zeros(0, bool)
    starts = np.flatnonzero(new_group)
    group_start = np.append(starts, len(pairs)).astype(np.int64)
    group_mask = np.bitwise_or.reduceat(masks, starts) if len(pairs) else np.zeros(0, dtype=np.int64)
    group_cluster = np.ascontiguousarray(np.stack([first[starts], second[starts]], axis=1), dtype=np.int64)
    cluster_prims = np.argsort(prim_cluster, kind="stable").astype(np.int64)
    cluster_start = np.searchsorted(prim_cluster[cluster_prims], np.arange(prim_cluster.max(initial=0) + 2)).astype(np.int64)
    return (pairs, (radius[pairs[:, 0]] + radius[pairs[:, 1]] + margin) ** 2, group_start,
            np.ascontiguousarray(group_mask, dtype=np.int64), group_cluster, cluster_start, cluster_prims)


def prim_clusters(robot: Robot, prims: RobotPrimitives, radius: np.ndarray, limit: float = 0.25) -> np.ndarray:
    """Cluster of each primitive: the largest subtree of links above it whose primitives' spheres
    fit, in the home configuration, in a sphere of radius ``limit`` (a hand with its fingers);
    a link whose own subtree is larger is a cluster of its own. The kernels bound each cluster
    per configuration, so the choice affects only speed."""
    k = robot.kinematics
    link_T = robot.fk(robot.home()[None, :], np.eye(4))[0]
    centres = np.einsum("nij,nj->ni", link_T[prims.link_of], prims.local[:, :, 3])[:, :3]
    below: list[list[int]] = [[] for _ in robot.links]
    for p, link in enumerate(prims.link_of):
        below[int(link)].append(p)
    for link in range(len(robot.links) - 1, 0, -1):
        below[int(k.parent[link])] += below[link]

    def fits(link: int) -> bool:
        members = below[link]
        if not members:
            return True
        centre = centres[members].mean(axis=0)
        return float(np.max(np.linalg.norm(centres[members] - centre, axis=1) + radius[members])) <= limit

    root = list(range(len(robot.links)))
    for link in range(1, len(robot.links)):
        up = int(k.parent[link])
        if fits(link) and fits(up) and below[up]:
            root[link] = root[up]
    _, cluster = np.unique([root[int(link)] for link in prims.link_of], return_inverse=True)
    return cluster.astype(np.int64)


def pair_joint_masks(robot: Robot, link_of: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Per self pair of primitives, the joints that can change its relative pose: those of the
    links strictly below the two links' common ancestor, each as bit min(joint, 62)."""
    k = robot.kinematics

    def chain(link: int) -> list[int]:
        links = [link]
        while k.parent[links[-1]] >= 0:
            links.append(int(k.parent[links[-1]]))
        return links

    def bits(links: list[int]) -> int:
        return sum({1 << min(int(k.source[i]), 62) for i in links if k.joint_type[i] != FIXED and k.source[i] >= 0})

    masks = []
    for a, b in np.asarray(pairs, dtype=np.int64).reshape(-1, 2):
        up_a, up_b = chain(int(link_of[a])), chain(int(link_of[b]))
        common = set(up_a) & set(up_b)
        masks.append(bits([i for i in up_a if i not in common]) | bits([i for i in up_b if i not in common]))
    return np.array(masks, dtype=np.int64)


def shape_poses(robot: Robot, q: np.ndarray, base_pose: np.ndarray) -> list[np.ndarray]:
    """World poses of the robot's shapes by the plain-Python FK (the reference's own FK)."""
    links = robot.fk_reference(q, base_pose)
    return [links[s.link] @ s.origin for s in robot.shapes]


def reach_spheres(robot: Robot, base_pose: np.ndarray, prims: RobotPrimitives) -> tuple[np.ndarray, np.ndarray]:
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
    for first, local, prim in zip(prims.link_of, prims.local, prims.shapes):
        link = int(first)
        reach = float(np.linalg.norm(local[:3, 3])) + prim.radius
        anchor = None
        while link > 0:
            if k.joint_type[link] != FIXED or k.source[link] >= 0:
                anchor = link  # topmost moving joint so far
            link = k.parent[link]
        link = int(first)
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


def cover_spheres(shape: Shape, most: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Spheres whose union contains ``shape`` (in its own frame): centres (m, 3) and radii.

    The shape lies inside the cylinder of radius rho about its long axis (for a mesh: the
    principal axis of its vertices, rho their largest distance from it, which bounds their
    convex hull too); cut into m equal slabs along the axis, the slab of length L lies in the
    sphere of radius sqrt(rho^2 + (L/2)^2) about its middle. Slabs at most rho long keep that
    radius within 1.12 rho. The line kernel uses them as a tighter clearance bound than one
    sphere for long links (slabs of up to 2 rho, radii up to 1.41 rho, left the line
    kernel checking 15 % more points of the mesh Panda's shortened paths)."""
    if shape.kind == "sphere":
        return np.zeros((1, 3)), np.array([shape.radius + 1e-9])
    if shape.kind == "box":
        half = np.asarray(shape.size, dtype=float) / 2
        long = int(np.argmax(half))
        axis = np.eye(3)[long]
        rho = float(np.linalg.norm(np.delete(half, long)))
        low, high, middle = -half[long], half[long], np.zeros(3)
    elif shape.kind in ("capsule", "cylinder"):
        axis, rho, middle = np.array([0.0, 0.0, 1.0]), shape.radius, np.zeros(3)
        high = shape.length / 2 + (shape.radius if shape.kind == "capsule" else 0.0)
        low = -high
    else:
        vertices = np.asarray(shape.vertices, dtype=float)
        middle = vertices.mean(axis=0)
        axis = np.linalg.svd(vertices - middle, full_matrices=False)[2][0]
        along = (vertices - middle) @ axis
        rho = float(np.linalg.norm((vertices - middle) - np.outer(along, axis), axis=1).max())
        low, high = float(along.min()), float(along.max())
    count = int(min(most, max(1, math.ceil((high - low) / max(rho, 1e-9)))))
    length = (high - low) / count
    centres = middle + np.outer(low + length * (np.arange(count) + 0.5), axis)
    # 1 nm more against rounding, as the cluster spheres
    return centres, np.full(count, math.sqrt(rho * rho + (length / 2) ** 2) + 1e-9)
