"""The convex hull of a triangle mesh as its cover, surface witness points, and spheres
inside its solid.

The compiled filters cannot test a mesh itself; a bounding box proves "free" only far from
it and nothing proves "in contact", so almost every configuration near an obstacle went to
fcl. The hull contains every triangle, so a certified separation of the hull from an obstacle
proves the mesh clear of it (the kernel finds one by support-function iterations, see
``kernels._hull_separation``); for the convex link meshes MoveIt robots usually ship the hull
is the mesh, and the bound is tight. The witnesses are points on the surface (spread over
the vertices and the centroids of a subdivision of the triangles): fcl tests a mesh as its
triangles, so a surface point inside a solid obstacle proves contact. Between two mesh
links, spheres inside a closed mesh's solid witness contact (``kernels._inscribed_pair``).
Only the thin shell in between reaches fcl.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

COVER_VERSION = 6     # bump when the construction changes: covers are cached on disk by mesh
WITNESSES = 256       # surface points per mesh
SUPPORT_LIMIT = 512   # meshes with more vertices use their hull's vertices as the support set
SPHERES = 5           # inscribed spheres kept per mesh (the largest): each costs a self pair per other mesh
                      # link, each saves fcl queries (Panda, bench checker: 1 sphere 5.9 % to fcl, 5: 4.3 %)


@dataclass(frozen=True, eq=False)
class MeshCover:
    """A mesh's kernel view, in a frame at its vertices' centroid (``centre``, in the mesh
    frame): the hull's vertices; surface witness points; spheres inside its solid (rows
    centre x, y, z, radius, reach: the largest distance from the centre to a vertex; only for
    a closed mesh); and whether the surface is one connected piece."""

    centre: np.ndarray
    hull: np.ndarray
    points: np.ndarray
    spheres: np.ndarray
    connected: bool

    @property
    def radius(self) -> float:
        return float(np.linalg.norm(self.hull, axis=1).max())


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


def _support_set(mesh: trimesh.Trimesh) -> np.ndarray:
    """Points whose convex hull is the mesh's hull: every vertex of a small mesh (exact), the
    hull's vertices (qhull) of a large one."""
    vertices = np.unique(np.asarray(mesh.vertices), axis=0)
    return vertices if len(vertices) <= SUPPORT_LIMIT else np.asarray(mesh.convex_hull.vertices)


def cover_mesh(vertices: np.ndarray, faces: np.ndarray, witnesses: int = WITNESSES) -> MeshCover:
    """The hull, ``witnesses`` surface points and inscribed spheres of a mesh."""
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    centre = vertices.mean(axis=0)
    size = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    fine_vertices, fine_faces = subdivide(vertices, faces, size / 20.0)
    surface = np.concatenate([vertices, fine_vertices[fine_faces].mean(axis=1)])
    points = _spread(surface[:: max(1, len(surface) // (20 * witnesses))], witnesses)
    _, _, vt = np.linalg.svd(vertices - centre, full_matrices=False)
    extent = np.ptp((vertices - centre) @ vt[0])
    candidates = centre + np.outer([0.0, -0.3, 0.3, -0.15, 0.15], vt[0] * extent)
    spheres = inscribed_spheres(mesh, candidates, smallest=0.02 * size)
    spheres = spheres[np.argsort(-spheres[:, 3], kind="stable")[:SPHERES]]
    spheres[:, :3] -= centre
    return MeshCover(centre, np.ascontiguousarray(_support_set(mesh) - centre), np.ascontiguousarray(points - centre),
                     spheres, mesh.body_count == 1)
