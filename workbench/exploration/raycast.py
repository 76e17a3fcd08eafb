"""Ray casting for the simulated sensors and the view-point scores.

Two halves: exact ray-primitive intersection against the ground-truth obstacles (numpy, one
batch of rays per obstacle, as the intersection of the ray's parameter interval with the
shape's slabs, cylinder or spheres), and voxel traversal (Amanatides & Woo, "A fast voxel
traversal algorithm for ray tracing", Eurographics 1987) compiled with numba. Each kernel
has a plain-Python reference in the tests.
"""

from __future__ import annotations

import numpy as np
import trimesh

from workbench.collision.checker import Obstacle
from workbench.compiled import kernel, preparation_step

UNSEEN, SEEN_FREE, SEEN_OCCUPIED = 0, 1, 2


# ---------------------------------------------------------------------- rays against shapes
def _slab(origin: np.ndarray, direction: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parameter interval of each ray inside the box |x| <= half (local frame)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - origin) / direction
        t2 = (half - origin) / direction
    parallel = direction == 0.0
    inside = np.abs(origin) <= half
    low = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    high = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    return low.max(axis=1), high.min(axis=1)


def _quadratic(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interval where a t^2 + 2 b t + c <= 0 (a >= 0); empty as (inf, -inf)."""
    disc = b * b - a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(np.maximum(disc, 0.0))
        low, high = (-b - root) / a, (-b + root) / a
    degenerate = a <= 1e-15
    low = np.where(degenerate, np.where(c <= 0, -np.inf, np.inf), np.where(disc >= 0, low, np.inf))
    high = np.where(degenerate, np.where(c <= 0, np.inf, -np.inf), np.where(disc >= 0, high, -np.inf))
    return low, high


def _sphere(origin, direction, centre, radius):
    offset = origin - centre
    return _quadratic(np.einsum("ij,ij->i", direction, direction), np.einsum("ij,ij->i", offset, direction),
                      np.einsum("ij,ij->i", offset, offset) - radius * radius)


def _tube(origin, direction, radius, half_length):
    """Interval inside the finite cylinder of local axis z."""
    low, high = _quadratic(direction[:, 0] ** 2 + direction[:, 1] ** 2,
                           origin[:, 0] * direction[:, 0] + origin[:, 1] * direction[:, 1],
                           origin[:, 0] ** 2 + origin[:, 1] ** 2 - radius * radius)
    z_low, z_high = _slab(origin[:, 2:], direction[:, 2:], np.array([half_length]))
    return np.maximum(low, z_low), np.minimum(high, z_high)


def ray_intervals(obstacle: Obstacle, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parameter interval (entry, exit) of each ray inside the obstacle; entry > exit when
    the ray's line misses it. Directions need not be unit vectors."""
    pose = obstacle.pose
    local_origin = (origins - pose[:3, 3]) @ pose[:3, :3]
    local_direction = directions @ pose[:3, :3]
    shape = obstacle.shape
    if shape.kind == "box":
        return _slab(local_origin, local_direction, np.asarray(shape.size, dtype=float) / 2)
    if shape.kind == "sphere":
        return _sphere(local_origin, local_direction, np.zeros(3), shape.radius)
    if shape.kind == "cylinder":
        return _tube(local_origin, local_direction, shape.radius, shape.length / 2)
    if shape.kind == "capsule":
        half = shape.length / 2
        pieces = [_tube(local_origin, local_direction, shape.radius, half)]
        pieces += [_sphere(local_origin, local_direction, np.array([0.0, 0.0, z]), shape.radius) for z in (-half, half)]
        low = np.min([p[0] for p in pieces], axis=0)
        high = np.max([p[1] for p in pieces], axis=0)  # the three pieces overlap along the axis: one interval
        return low, high
    if shape.kind == "mesh":
        return _mesh_intervals(shape, local_origin, local_direction)
    raise ValueError(f"obstacle {obstacle.name!r}: cannot cast rays against shape kind {shape.kind!r}")


def _mesh_intervals(shape, origins, directions):
    mesh = trimesh.Trimesh(shape.vertices, shape.faces, process=False)
    locations, ray_index, _ = mesh.ray.intersects_location(origins, directions, multiple_hits=True)
    low, high = np.full(len(origins), np.inf), np.full(len(origins), -np.inf)
    if len(ray_index):
        scale = np.einsum("ij,ij->i", directions[ray_index], directions[ray_index])
        t = np.einsum("ij,ij->i", locations - origins[ray_index], directions[ray_index]) / scale
        np.minimum.at(low, ray_index, t)
        np.maximum.at(high, ray_index, t)
    inside = mesh.contains(origins) if mesh.is_watertight else np.zeros(len(origins), dtype=bool)
    low[inside] = 0.0
    return low, high


BOX, SPHERE, CYLINDER, CAPSULE = 0, 1, 2, 3
_KINDS = {"box": BOX, "sphere": SPHERE, "cylinder": CYLINDER, "capsule": CAPSULE}


def first_hits(origins: np.ndarray, directions: np.ndarray, obstacles: list[Obstacle],
               max_range: float) -> tuple[np.ndarray, np.ndarray]:
    """Distance along each unit ray to the first obstacle surface within ``max_range``
    (``max_range`` when none) and the obstacle's index (-1 when none). A ray starting inside
    an obstacle hits it at distance 0. Primitives go to the compiled kernel, meshes to
    :func:`ray_intervals`."""
    directions = np.ascontiguousarray(np.atleast_2d(np.asarray(directions, dtype=float)))
    origins = np.ascontiguousarray(np.broadcast_to(np.atleast_2d(np.asarray(origins, dtype=float)), directions.shape))
    distance = np.full(len(directions), float(max_range))
    which = np.full(len(directions), -1, dtype=np.int64)
    primitives = [i for i, o in enumerate(obstacles) if o.shape.kind in _KINDS]
    if primitives:
        kinds = np.array([_KINDS[obstacles[i].shape.kind] for i in primitives], dtype=np.int64)
        params = np.array([_parameters(obstacles[i].shape) for i in primitives], dtype=float).reshape(-1, 3)
        poses = np.ascontiguousarray(np.array([obstacles[i].pose for i in primitives], dtype=float).reshape(-1, 4, 4))
        _first_hits_kernel(origins, directions, kinds, params, poses, np.array(primitives, dtype=np.int64),
                           distance, which)
    for index, obstacle in enumerate(obstacles):
        if obstacle.shape.kind in _KINDS:
            continue
        low, high = ray_intervals(obstacle, origins, directions)
        entry = np.maximum(low, 0.0)
        hit = (low <= high) & (high >= 0.0) & (entry < distance)
        distance[hit] = entry[hit]
        which[hit] = index
    return distance, which


def _parameters(shape) -> tuple[float, float, float]:
    if shape.kind == "box":
        return tuple(0.5 * float(v) for v in shape.size)
    return (float(shape.radius), 0.5 * float(shape.length), 0.0)


@kernel(error_model="python")
def _slab_axis(o, d, half, low, high):
    """(low, high) narrowed to where o + t d lies in [-half, half]."""
    if d == 0.0:
        if abs(o) > half:
            return np.inf, -np.inf
        return low, high
    a, b = (-half - o) / d, (half - o) / d
    return max(low, min(a, b)), min(high, max(a, b))


@kernel(error_model="python")
def _quadratic_interval(a, b, c):
    """Where a t^2 + 2 b t + c <= 0 (a >= 0); empty as (inf, -inf)."""
    if a <= 1e-15:
        return (-np.inf, np.inf) if c <= 0.0 else (np.inf, -np.inf)
    disc = b * b - a * c
    if disc < 0.0:
        return np.inf, -np.inf
    root = np.sqrt(disc)
    return (-b - root) / a, (-b + root) / a


@kernel(error_model="python")
def _first_hits_kernel(origins, directions, kinds, params, poses, labels, distance, which):
    """The compiled :func:`first_hits` for boxes, spheres, cylinders and capsules: the same
    intervals as :func:`ray_intervals`, in each obstacle's frame."""
    for k in range(kinds.shape[0]):
        R = poses[k]
        h0, h1 = params[k, 0], params[k, 1]
        for r in range(origins.shape[0]):
            w0, w1, w2 = origins[r, 0] - R[0, 3], origins[r, 1] - R[1, 3], origins[r, 2] - R[2, 3]
            v0, v1, v2 = directions[r, 0], directions[r, 1], directions[r, 2]
            o0 = R[0, 0] * w0 + R[1, 0] * w1 + R[2, 0] * w2
            o1 = R[0, 1] * w0 + R[1, 1] * w1 + R[2, 1] * w2
            o2 = R[0, 2] * w0 + R[1, 2] * w1 + R[2, 2] * w2
            d0 = R[0, 0] * v0 + R[1, 0] * v1 + R[2, 0] * v2
            d1 = R[0, 1] * v0 + R[1, 1] * v1 + R[2, 1] * v2
            d2 = R[0, 2] * v0 + R[1, 2] * v1 + R[2, 2] * v2
            if kinds[k] == BOX:
                low, high = _slab_axis(o0, d0, h0, -np.inf, np.inf)
                low, high = _slab_axis(o1, d1, h1, low, high)
                low, high = _slab_axis(o2, d2, params[k, 2], low, high)
            elif kinds[k] == SPHERE:
                low, high = _quadratic_interval(d0 * d0 + d1 * d1 + d2 * d2, o0 * d0 + o1 * d1 + o2 * d2,
                                                o0 * o0 + o1 * o1 + o2 * o2 - h0 * h0)
            else:   # the finite tube; a capsule adds its end spheres
                low, high = _quadratic_interval(d0 * d0 + d1 * d1, o0 * d0 + o1 * d1, o0 * o0 + o1 * o1 - h0 * h0)
                low, high = _slab_axis(o2, d2, h1, low, high)
                if kinds[k] == CAPSULE:
                    for end in (-h1, h1):
                        p2 = o2 - end
                        s_low, s_high = _quadratic_interval(d0 * d0 + d1 * d1 + d2 * d2, o0 * d0 + o1 * d1 + p2 * d2,
                                                            o0 * o0 + o1 * o1 + p2 * p2 - h0 * h0)
                        low, high = min(low, s_low), max(high, s_high)
            entry = max(low, 0.0)
            if low <= high and high >= 0.0 and entry < distance[r]:
                distance[r] = entry
                which[r] = labels[k]


# ---------------------------------------------------------------------- voxel traversal
@kernel(error_model="python")
def _enter_grid(start, direction, length, dims):
    """Parameter interval of the ray (grid units) inside the grid box, clipped to [0, length]."""
    t0, t1 = 0.0, length
    for axis in range(3):
        if direction[axis] == 0.0:
            if start[axis] < 0.0 or start[axis] >= dims[axis]:
                return 1.0, 0.0
        else:
            a = (0.0 - start[axis]) / direction[axis]
            b = (dims[axis] - start[axis]) / direction[axis]
            if a > b:
                a, b = b, a
            t0 = max(t0, a)
            t1 = min(t1, b)
    return t0, t1


@kernel(error_model="python")
def _walk(start, direction, t0, t1, dims, out):
    """Amanatides & Woo: the voxels the segment start + t direction, t in [t0, t1), crosses
    (grid units), written to ``out`` (k, 4) as (i, j, k, exit t); returns k."""
    index = np.empty(3, dtype=np.int64)
    step = np.empty(3, dtype=np.int64)
    t_max = np.empty(3)
    t_delta = np.empty(3)
    for axis in range(3):
        p = start[axis] + t0 * direction[axis]
        cell = int(np.floor(p))
        cell = min(max(cell, 0), dims[axis] - 1)
        index[axis] = cell
        if direction[axis] > 0.0:
            step[axis] = 1
            t_max[axis] = t0 + (cell + 1 - p) / direction[axis]
            t_delta[axis] = 1.0 / direction[axis]
        elif direction[axis] < 0.0:
            step[axis] = -1
            t_max[axis] = t0 + (cell - p) / direction[axis]
            t_delta[axis] = -1.0 / direction[axis]
        else:
            step[axis] = 0
            t_max[axis] = np.inf
            t_delta[axis] = np.inf
    count = 0
    t = t0
    while t < t1 and count < out.shape[0]:
        axis = 0
        if t_max[1] < t_max[axis]:
            axis = 1
        if t_max[2] < t_max[axis]:
            axis = 2
        exit_t = min(t_max[axis], t1)
        out[count, 0] = index[0]
        out[count, 1] = index[1]
        out[count, 2] = index[2]
        out[count, 3] = exit_t
        count += 1
        t = t_max[axis]
        index[axis] += step[axis]
        t_max[axis] += t_delta[axis]
        if index[axis] < 0 or index[axis] >= dims[axis]:
            break
    return count


@kernel(error_model="python")
def _traverse(grid_origin, voxel_size, dims, origin, direction, length, out):
    """The voxels a ray from ``origin`` (world, metres) crosses up to ``length`` metres, in
    ``out`` as :func:`_walk` writes them (exit parameter in voxel units); their count."""
    start = (origin - grid_origin) / voxel_size
    t0, t1 = _enter_grid(start, direction, length / voxel_size, dims)
    if t0 >= t1:
        return 0
    return _walk(start, direction, t0, t1, dims, out)


@kernel(error_model="python")
def observe_rays(grid_origin, voxel_size, dims, origins, directions, lengths, hits, observed):
    """Mark what each ray saw in ``observed`` (flat, per voxel): the voxels it crossed up to
    ``lengths`` free, and the voxel at its end occupied when ``hits``. Occupied wins over
    free within one scan. Lengths in metres, unit directions."""
    ny, nz = dims[1], dims[2]
    out = np.empty((3 * (dims[0] + ny + nz) + 8, 4))
    for r in range(origins.shape[0]):
        # a hit walks a hair beyond the surface, into the voxel that holds it
        length = lengths[r] + 1e-9 * voxel_size if hits[r] else lengths[r]
        count = _traverse(grid_origin, voxel_size, dims, origins[r], directions[r], length, out)
        end = length / voxel_size
        for c in range(count):
            flat = (int(out[c, 0]) * ny + int(out[c, 1])) * nz + int(out[c, 2])
            value = SEEN_OCCUPIED if hits[r] and out[c, 3] >= end else SEEN_FREE
            observed[flat] = max(observed[flat], value)


@kernel(error_model="python")
def visible_voxels(grid_origin, voxel_size, dims, states, origins, directions, max_range, blocking, seen):
    """Mark in ``seen`` (flat) the voxels each ray reaches through the map ``states`` (flat):
    it crosses unknown and free voxels and stops in the first voxel whose state is
    ``blocking`` (occupied), which it sees too. The expected view of a sensor whose world is
    only the map (unknown treated as transparent): the visibility behind MPV and MER."""
    ny, nz = dims[1], dims[2]
    out = np.empty((3 * (dims[0] + ny + nz) + 8, 4))
    for r in range(origins.shape[0]):
        count = _traverse(grid_origin, voxel_size, dims, origins[r], directions[r], max_range, out)
        for c in range(count):
            flat = (int(out[c, 0]) * ny + int(out[c, 1])) * nz + int(out[c, 2])
            seen[flat] = 1
            if states[flat] == blocking:
                break


@preparation_step("ray casting", order=80, serves="simulated sensors and view scores")
def _prepare_ray_casting() -> None:
    origins, directions = np.zeros((2, 3)), np.array([[1.0, 0.0, 0.0], [0.0, 0.6, 0.8]])
    lengths, which = first_hits(origins, directions, [Obstacle.box("box", (0.2, 0.2, 0.2), (0.5, 0.0, 0.0))], 2.0)
    grid_origin, dims = np.array([-1.0, -1.0, -1.0]), np.array([4, 4, 4], dtype=np.int64)
    observed = np.zeros(64, dtype=np.uint8)
    observe_rays(grid_origin, 0.5, dims, origins, directions, lengths, which >= 0, observed)
    visible_voxels(grid_origin, 0.5, dims, np.zeros(64, dtype=np.uint8), origins, directions, 2.0, 2, observed)
