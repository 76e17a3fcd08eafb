"""A provable cover of a triangle mesh by a few convex pieces, and surface witness points.

The compiled filters cannot test a mesh itself; a single bounding box proves "free" only far
from it and nothing proves "in contact", so almost every configuration near an obstacle went
to fcl. Here the mesh's triangles are subdivided and clustered into a few groups; each group
gets the smaller (by volume) of two convex shapes that contain all its vertices, an oriented
box or a capsule. A convex shape that contains a triangle's three vertices contains the whole
triangle, so the union of the pieces contains every triangle: a configuration in which every
piece is clear of an obstacle has the mesh clear of it (the bound that proves "free"). The
witnesses are points on the surface (spread over the group's vertices and triangle
centroids): fcl tests a mesh as its triangles, so a surface point inside a solid obstacle
proves contact. Between two mesh links, spheres inside a closed mesh's solid witness contact
(see ``kernels._inscribed_pair``). Only the thin shell in between reaches fcl.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

from workbench.collision import kernels as gk

COVER_VERSION = 3     # bump when the construction changes: covers are cached on disk by mesh
MAX_PIECES = 8
PIECE_COST = 0.08     # relative excess volume one more piece must save to be worth its test
WITNESSES = 200       # surface points per piece
SAMPLES = 20_000      # random points that measure how much space outside the mesh a cover takes
_GROW = 1e-9          # metres: round-off guard on every radius and half extent


@dataclass(frozen=True, eq=False)
class CoverPiece:
    kind: int              # gk.BOX (param: half extents) or gk.SWEPT_SPHERE (param: radius, half-length)
    param: np.ndarray
    frame: np.ndarray      # piece frame in the mesh frame (capsule axis along z)
    points: np.ndarray     # witness points on the surface, in the piece frame

    @property
    def radius(self) -> float:
        """Bounding-sphere radius about the frame origin."""
        if self.kind == gk.BOX:
            return float(np.linalg.norm(self.param))
        return float(self.param[0] + self.param[1])

    def volume(self) -> float:
        if self.kind == gk.BOX:
            return float(8.0 * np.prod(self.param))
        r, h = self.param[0], self.param[1]
        return math.pi * r * r * 2.0 * h + 4.0 / 3.0 * math.pi * r ** 3


def _principal_frame(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centre, rotation whose columns are the principal axes, largest first, right-handed)."""
    centre = points.mean(axis=0)
    if len(points) < 2:
        return centre, np.eye(3)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    rotation = vt.T.copy()
    if np.linalg.det(rotation) < 0:
        rotation[:, 2] *= -1.0
    return centre, rotation


def _frame(rotation: np.ndarray, origin: np.ndarray) -> np.ndarray:
    frame = np.eye(4)
    frame[:3, :3], frame[:3, 3] = rotation, origin
    return frame


def _box_piece(vertices: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    centre, rotation = _principal_frame(vertices)
    local = (vertices - centre) @ rotation
    low, high = local.min(axis=0), local.max(axis=0)
    half = (high - low) / 2 + _GROW
    return gk.BOX, half, _frame(rotation, centre + rotation @ ((low + high) / 2))


def _capsule_piece(vertices: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """The capsule around the slab's principal axis: radius the largest distance from the
    axis, the segment as short as that radius allows (each vertex within r of it)."""
    centre, rotation = _principal_frame(vertices)
    rotation = rotation[:, [1, 2, 0]]                    # principal axis as z
    local = (vertices - centre) @ rotation
    radial = np.hypot(local[:, 0], local[:, 1])
    r = float(radial.max())
    reach = np.sqrt(np.maximum(r * r - radial * radial, 0.0))
    low, high = float(np.max(local[:, 2] - reach)), float(np.min(local[:, 2] + reach))
    if low <= high:                                       # one sphere holds them all
        t0 = t1 = 0.5 * (low + high)
    else:
        t0, t1 = high, low
    h = 0.5 * (t1 - t0)
    return gk.SWEPT_SPHERE, np.array([r + _GROW, h, 0.0]), _frame(rotation, centre + rotation[:, 2] * 0.5 * (t0 + t1))


def subdivide(vertices: np.ndarray, faces: np.ndarray, longest: float) -> tuple[np.ndarray, np.ndarray]:
    """Split triangles at their edge midpoints until no edge is longer than ``longest``. The
    pieces lie in the original triangles, so a cover of them covers the mesh; they let a
    cover follow the surface more closely and give more surface points as witnesses.
    Returns (corners (n, 3, 3), faces as indices into the corners' rows)."""
    triangles, done = np.asarray(vertices, dtype=float)[np.asarray(faces)], []
    while len(triangles):
        a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
        edge = np.max([np.linalg.norm(a - b, axis=1), np.linalg.norm(b - c, axis=1), np.linalg.norm(c - a, axis=1)],
                      axis=0)
        done.append(triangles[edge <= longest])
        big = triangles[edge > longest]
        a, b, c = big[:, 0], big[:, 1], big[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        triangles = np.concatenate([np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    corners = np.concatenate(done)
    return corners.reshape(-1, 3), np.arange(3 * len(corners)).reshape(-1, 3)


def _spread(points: np.ndarray, count: int) -> np.ndarray:
    """Up to ``count`` of ``points``, each next one the farthest from those chosen
    (deterministic: starts at the first point)."""
    if len(points) <= count:
        return points
    chosen = [0]
    distance = np.linalg.norm(points - points[0], axis=1)
    for _ in range(count - 1):
        chosen.append(int(np.argmax(distance)))
        distance = np.minimum(distance, np.linalg.norm(points - points[chosen[-1]], axis=1))
    return points[chosen]


def _piece(vertices: np.ndarray, faces: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """The smaller of the oriented box and the capsule around the triangles' vertices."""
    used = vertices[np.unique(faces)]
    best = None
    for kind, param, frame in (_box_piece(used), _capsule_piece(used)):
        if not _inside(kind, param, frame, used).all():   # a guard: the construction contains them
            raise AssertionError("mesh cover piece does not contain its vertices")
        volume = CoverPiece(kind, param, frame, np.zeros((0, 3))).volume()
        if best is None or volume < best[0]:
            best = (volume, kind, param, frame)
    return best[1:]


def _inside(kind: int, param: np.ndarray, frame: np.ndarray, points: np.ndarray) -> np.ndarray:
    local = (points - frame[:3, 3]) @ frame[:3, :3]
    if kind == gk.BOX:
        return (np.abs(local) <= param).all(axis=1)
    axial = np.maximum(np.abs(local[:, 2]) - param[1], 0.0)
    return local[:, 0] ** 2 + local[:, 1] ** 2 + axial ** 2 <= param[0] ** 2


def _excess(pieces: list, samples: np.ndarray, solid: np.ndarray) -> float:
    """Share of the sample points inside the cover but outside the mesh's solid: where a
    cover piece cannot prove "free" although fcl would."""
    covered = np.zeros(len(samples), dtype=bool)
    for kind, param, frame in pieces:
        covered |= _inside(kind, param, frame, samples)
    return float(np.mean(covered & ~solid))


def _clusters(centroids: np.ndarray, count: int, iterations: int = 20) -> np.ndarray:
    """k-means labels of the triangle centroids, seeded by farthest-point spread."""
    centres = _spread(centroids, count).copy()
    labels = np.zeros(len(centroids), dtype=np.int64)
    for _ in range(iterations):
        labels = np.argmin(((centroids[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2), axis=1)
        moved = np.array([centroids[labels == k].mean(axis=0) if np.any(labels == k) else centres[k]
                          for k in range(len(centres))])
        if np.allclose(moved, centres):
            break
        centres = moved
    return labels


@dataclass(frozen=True, eq=False)
class MeshCover:
    """The cover pieces of a mesh; spheres inside its solid (rows centre x, y, z, radius, and
    the reach: the largest distance from the centre to a vertex), only for a closed mesh; and
    whether the surface is one connected piece."""

    pieces: list[CoverPiece]
    spheres: np.ndarray
    connected: bool


def inscribed_spheres(mesh: trimesh.Trimesh, candidates: np.ndarray, smallest: float) -> np.ndarray:
    """Spheres inside a closed mesh's solid, one per candidate centre that lies inside it, of
    radius just under the centre's exact distance to the triangles (at least ``smallest``).
    They witness self-contact of mesh links: see :func:`workbench.collision.kernels._inscribed_pair`."""
    if not mesh.is_watertight or len(candidates) == 0:
        return np.zeros((0, 5))
    inside = candidates[mesh.contains(candidates)]
    if len(inside) == 0:
        return np.zeros((0, 5))
    _, distance, _ = trimesh.proximity.closest_point(mesh, inside)
    radius = distance * (1.0 - 1e-6) - 1e-9
    reach = np.linalg.norm(mesh.vertices[None, :, :] - inside[:, None, :], axis=2).max(axis=1) * (1.0 + 1e-9) + 1e-9
    keep = radius >= smallest
    return np.column_stack([inside[keep], radius[keep], reach[keep]])


def cover_mesh(vertices: np.ndarray, faces: np.ndarray, max_pieces: int = MAX_PIECES,
               witnesses: int = WITNESSES, seed: int = 0) -> MeshCover:
    """Convex pieces whose union contains every triangle of the mesh, with up to
    ``witnesses`` surface points each.

    The mesh is subdivided (edges at most a tenth of its size), its small triangles are
    clustered into 1 .. ``max_pieces`` groups (k-means on their centroids) and each group gets
    its piece. The count that wins covers the least space outside the mesh (estimated on
    seeded random points around it), each extra piece counted as ``PIECE_COST`` of it.
    """
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    size = float(np.linalg.norm(high - low))
    fine_vertices, fine_faces = subdivide(vertices, faces, size / 10.0)
    centroids = fine_vertices[fine_faces].mean(axis=1)
    margin = 0.1 * (high - low) + 1e-3
    samples = np.random.default_rng(seed).uniform(low - margin, high + margin, (SAMPLES, 3))
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    solid = (mesh if mesh.is_watertight else mesh.convex_hull).contains(samples)
    best, best_cost = None, math.inf
    for count in range(1, max_pieces + 1):
        labels = _clusters(centroids, count)
        groups = [fine_faces[labels == k] for k in range(count) if np.any(labels == k)]
        pieces = [_piece(fine_vertices, group) for group in groups]
        cost = (_excess(pieces, samples, solid) + 1e-3) * (1.0 + PIECE_COST * (len(pieces) - 1))
        if cost < best_cost:
            best, best_cost = list(zip(pieces, groups)), cost
    cover = []
    for (kind, param, frame), group in best:
        surface = np.concatenate([fine_vertices[np.unique(group)], fine_vertices[group].mean(axis=1)])
        points = _spread(surface[:: max(1, len(surface) // (20 * witnesses))], witnesses)
        cover.append(CoverPiece(kind, param, frame, np.ascontiguousarray((points - frame[:3, 3]) @ frame[:3, :3])))
    candidates = np.array([piece.frame[:3, 3] for piece in cover] + [vertices.mean(axis=0)])
    spheres = inscribed_spheres(mesh, candidates, smallest=0.02 * size)
    return MeshCover(cover, spheres, mesh.body_count == 1)
