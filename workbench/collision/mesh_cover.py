"""The convex hull of a triangle mesh as its cover, surface witness points, and a convex
core or spheres inside its solid.

The compiled filters cannot test a mesh itself; a bounding box proves "free" only far from
it and nothing proves "in contact", so almost every configuration near an obstacle went to
fcl. The hull contains every triangle, so a certified separation of the hull from an obstacle
proves the mesh clear of it (the kernel finds one by support-function iterations, see
``kernels._hull_separation``); for the convex link meshes MoveIt robots usually ship the hull
is the mesh, and the bound is tight. The witnesses are points on the surface (spread over
the vertices and the centroids of a subdivision of the triangles): fcl tests a mesh as its
triangles, so a surface point inside a solid obstacle proves contact.

A closed mesh's solid contains its *core*: the hull's facet planes moved inward by the
mesh's largest dent (the deepest point of its surface below the hull's boundary, found by a
linear program per triangle that does not lie on the boundary). Link meshes are usually
convex up to how their quads are split into triangles, so the core is the hull less a
fraction of a millimetre. A connected shape that has a point in the core and one outside the
hull crosses the mesh's surface: that witnesses contact with a solid primitive, and with
another mesh whose connected surface does so (``kernels._mesh_contact``). A mesh with no
usable core gets spheres inside its solid instead (``kernels._inscribed_pair``). Only the
thin shell in between reaches fcl.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.optimize import linprog

COVER_VERSION = 7     # bump when the construction changes: covers are cached on disk by mesh
WITNESSES = 256       # surface points per mesh
SUPPORT_LIMIT = 512   # meshes with more vertices use their hull's vertices as the support set
SPHERES = 5           # inscribed spheres kept per mesh without a core (the largest): each costs a self pair
                      # per other mesh link, each saves fcl queries
DENT_LIMIT = 0.02     # a core needs the mesh's dents below this fraction of its size (else: spheres)
_ON_PLANE = 1e-12     # relative to the mesh's size: a vertex this close to a hull plane lies on it


@dataclass(frozen=True, eq=False)
class MeshCover:
    """A mesh's kernel view, in the frame of a small box around it (``frame``, in the mesh
    frame; ``half``: the box's half extents): the hull's vertices; surface witness points;
    ``inner_half``: the half extents of a box about the same centre inside the core (zero
    without a core); the core's planes (rows n_x, n_y, n_z, d with unit outward normals: the core is where
    n·x <= d for every row) and the dent that separates them from the hull's planes; spheres
    inside its solid (rows centre x, y, z, radius, reach: the largest distance from the
    centre to a vertex; only for a closed mesh without a core); and whether the surface is
    one connected piece."""

    frame: np.ndarray
    half: np.ndarray
    inner_half: np.ndarray
    hull: np.ndarray
    points: np.ndarray
    spheres: np.ndarray
    connected: bool
    core: np.ndarray
    dent: float

    @property
    def radius(self) -> float:
        """The largest distance of a vertex from the frame's origin."""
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


def hull_planes(mesh: trimesh.Trimesh, size: float) -> np.ndarray:
    """The distinct facet planes of the mesh's hull, rows (unit outward normal, offset)."""
    hull = mesh.convex_hull
    normals = np.asarray(hull.face_normals)
    offsets = np.max(np.asarray(mesh.vertices) @ normals.T, axis=0)   # every vertex on or below its plane
    planes = np.column_stack([normals, offsets])
    _, first = np.unique(np.round(planes / [1.0, 1.0, 1.0, size], 9), axis=0, return_index=True)
    return planes[np.sort(first)]


def largest_dent(mesh: trimesh.Trimesh, planes: np.ndarray, size: float) -> float:
    """An upper bound on how far the mesh's surface lies below its hull's boundary: 0 for a
    triangle on a hull plane, else the maximum over the triangle of the depth
    min_f (d_f - n_f·x), a concave function, by a linear program."""
    vertices = np.asarray(mesh.vertices)
    on_plane = np.abs(vertices @ planes[:, :3].T - planes[:, 3]) <= _ON_PLANE * size
    flat = (on_plane[mesh.faces[:, 0]] & on_plane[mesh.faces[:, 1]] & on_plane[mesh.faces[:, 2]]).any(axis=1)
    dent = 0.0
    for a, b, c in vertices[mesh.faces[~flat]]:
        # variables (u, v, t): x = a + u (b - a) + v (c - a); maximise t <= d_f - n_f·x
        rows = np.column_stack([planes[:, :3] @ (b - a), planes[:, :3] @ (c - a), np.ones(len(planes))])
        result = linprog([0.0, 0.0, -1.0], A_ub=np.vstack([rows, [1.0, 1.0, 0.0]]),
                         b_ub=np.append(planes[:, 3] - planes[:, :3] @ a, 1.0),
                         bounds=[(0.0, 1.0), (0.0, 1.0), (None, None)], method="highs")
        if result.status != 0:
            return np.inf
        dent = max(dent, -result.fun)
    return dent + 1e-9 * size   # above the solver's tolerance


def solid_core(mesh: trimesh.Trimesh, size: float) -> tuple[np.ndarray, float]:
    """The core of a closed mesh (its hull's planes moved inward by its largest dent) and the
    dent; no planes when the mesh is open, too concave, or the core holds no point inside it."""
    none = (np.zeros((0, 4)), 0.0)
    if not mesh.is_watertight:
        return none
    planes = hull_planes(mesh, size)
    dent = largest_dent(mesh, planes, size)
    if not dent <= DENT_LIMIT * size:
        return none
    core = planes - [0.0, 0.0, 0.0, dent]
    # the core's deepest point (Chebyshev centre): the core lies inside the solid if it does
    result = linprog([0.0, 0.0, 0.0, -1.0], A_ub=np.column_stack([core[:, :3], np.ones(len(core))]), b_ub=core[:, 3],
                     bounds=[(None, None)] * 3 + [(0.0, None)], method="highs")
    if result.status != 0 or -result.fun < 0.01 * size or not mesh.contains(result.x[None, :3])[0]:
        return none
    return core, dent


def oriented_frame(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A small box around the vertices: its frame (rotation orthonormal to rounding) and half
    extents, so that the vertices lie inside it."""
    to_origin, _ = trimesh.bounds.oriented_bounds(vertices)
    u, _, vt = np.linalg.svd(to_origin[:3, :3])
    frame = np.eye(4)
    frame[:3, :3] = (u @ vt).T
    local = (vertices - vertices.mean(axis=0)) @ frame[:3, :3]
    middle = (local.max(axis=0) + local.min(axis=0)) / 2
    frame[:3, 3] = vertices.mean(axis=0) + frame[:3, :3] @ middle
    half = np.abs((vertices - frame[:3, 3]) @ frame[:3, :3]).max(axis=0)
    return frame, half * (1 + 1e-12) + 1e-15


def inner_box(core: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Half extents of a box about the origin, axes as the frame's, inside the core (rows
    n, d: n·x <= d): the largest copy of the box ``half`` scaled alike, then each axis grown
    in turn as far as the planes allow (a corner of the box reaches n·x = |n|·h). Zero when
    the origin is not inside the core."""
    reach = np.abs(core[:, :3])
    if len(core) == 0 or np.any(core[:, 3] <= 0.0):
        return np.zeros(3)
    box = half * np.min(core[:, 3] / (reach @ half))
    for axis in range(3):
        others = core[:, 3] - reach @ box + reach[:, axis] * box[axis]
        limits = others[reach[:, axis] > 0] / reach[reach[:, axis] > 0, axis]
        box[axis] = max(box[axis], float(limits.min()) if len(limits) else box[axis])
    return box * (1 - 1e-9)


def cover_mesh(vertices: np.ndarray, faces: np.ndarray, witnesses: int = WITNESSES) -> MeshCover:
    """The hull, ``witnesses`` surface points and the core or inscribed spheres of a mesh, in
    the frame of a small box around it."""
    frame, half = oriented_frame(np.asarray(vertices, dtype=float))
    vertices = (np.asarray(vertices, dtype=float) - frame[:3, 3]) @ frame[:3, :3]
    faces = np.asarray(faces, dtype=np.int64)
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    size = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    fine_vertices, fine_faces = subdivide(vertices, faces, size / 20.0)
    surface = np.concatenate([vertices, fine_vertices[fine_faces].mean(axis=1)])
    points = _spread(surface[:: max(1, len(surface) // (20 * witnesses))], witnesses)
    core, dent = solid_core(mesh, size)
    spheres = np.zeros((0, 5))
    if len(core) == 0:
        centre = vertices.mean(axis=0)
        _, _, vt = np.linalg.svd(vertices - centre, full_matrices=False)
        extent = np.ptp((vertices - centre) @ vt[0])
        candidates = centre + np.outer([0.0, -0.3, 0.3, -0.15, 0.15], vt[0] * extent)
        spheres = inscribed_spheres(mesh, candidates, smallest=0.02 * size)
        spheres = spheres[np.argsort(-spheres[:, 3], kind="stable")[:SPHERES]]
    return MeshCover(frame, half, inner_box(core, half), np.ascontiguousarray(_support_set(mesh)),
                     np.ascontiguousarray(points), spheres, mesh.body_count == 1, np.ascontiguousarray(core), float(dent))
