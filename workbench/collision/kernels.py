"""Compiled two-sided collision filters for convex primitives (numba).

Every primitive is either a *swept sphere* (a segment of half-length ``h`` along the local z
axis, grown by radius ``r``: a sphere when ``h == 0``, else a capsule) or a *box* (half
extents). A pair test returns bounds ``(lo, hi)`` on a separation measure whose sign is
certain: ``lo > margin`` proves the shapes apart, ``hi < -margin`` proves they overlap, and
anything in between is *undecided* and goes to the exact checker (python-fcl).

Shapes that are not exactly representable (cylinders, meshes) carry an *outer* primitive that
contains them (can prove "free") and an optional *inner* one contained in them (can prove
"in collision"). The kernels never decide a pair that python-fcl could answer differently.

The box-box test is the separating-axis theorem (Gottschalk, Lin, Manocha: "OBBTree", 1996);
segment-segment distance follows Ericson, "Real-Time Collision Detection" (2005), §5.1.9.
"""

from __future__ import annotations

import math

import numpy as np

from workbench.compiled import kernel
from workbench.model.kinematics import fk_links_into

SWEPT_SPHERE, BOX, CYLINDER_BOUND, CYLINDER_CORE, NO_SHAPE = 0, 1, 2, 3, -1
# An inner kind only: the primitive is a triangle mesh's hull (see workbench.collision.mesh_cover)
# and its witnesses are points on the mesh's surface, rows inner[a, 0] .. inner[a, 0] + inner[a, 1]
# of ``points`` in the primitive's frame. A surface point inside a solid primitive proves
# contact, since fcl tests the mesh's triangles. inner[a, 2] is the mesh's dent (see HULL) when
# its surface is one connected piece, else -1.
WITNESS_POINTS = 4
# An inner kind only: a sphere inside a closed robot mesh's solid (outer: the sphere; inner[a, 0]:
# the reach, the largest distance from its centre to the mesh's vertices). Witness-only: it
# proves contact of another mesh link's hull (see _inscribed_pair), never "free".
INSCRIBED = 5
# An outer kind of robot meshes: the convex hull of the points param[a, 0] .. + param[a, 1] of
# ``points`` (rows x, y, z, 0 in the primitive's frame), inside the box whose half extents are
# the row before them (centred at the frame's origin). Only lower bounds on the distance are
# known (_box_around_hull, _hull_distance), so it proves "free" and never "in contact" by
# itself. A closed mesh may have a core inside its solid: the param[a, 2] rows (n_x, n_y, n_z,
# d) after its witness points, planes whose inner sides meet in a convex polytope that its
# surface never enters; the hull's own planes lie the dent inner[a, 2] further out (see
# _mesh_contact). The core holds the box about the origin whose half extents are two rows
# before the hull's points (see _inner_box_contact).
HULL = 6
_GJK_ITERATIONS = 24
# A cylinder of radius r and half-length h is bounded by two shapes that contain it and
# witnessed by two it contains; each pair is tested as swept sphere and as box:
# CYLINDER_BOUND (outer; params (r, r, h)): capsule (r, h) and box (r, r, h). A lower bound on
#   the distance to either bounds the distance to the cylinder: the larger one is used (the
#   capsule is tight on the side, the box on the flat ends; near a rim neither is, and
#   classify_pair then runs GJK on the cylinder itself).
# CYLINDER_CORE (inner; params (r/√2, r/√2, h)): capsule (min(r, h), max(h - r, 0)) and the
#   inscribed box (r/√2, r/√2, h). Overlap with either proves overlap with the cylinder.
FREE, HIT, UNDECIDED = 0, 1, 2
_GOLDEN = 0.6180339887498949
_SEGMENT_BOX_ITERATIONS = 36


@kernel(inline=True, allocates=False)
def _point_box_distance(px, py, pz, T, j, half, k):
    dx, dy, dz = px - T[j, 0, 3], py - T[j, 1, 3], pz - T[j, 2, 3]
    total = 0.0
    for i in range(3):
        local = T[j, 0, i] * dx + T[j, 1, i] * dy + T[j, 2, i] * dz
        excess = abs(local) - half[k, i]
        if excess > 0.0:
            total += excess * excess
    return math.sqrt(total)


@kernel(inline=True, allocates=False)
def _point_cylinder_distance(px, py, pz, T, j, param, k):
    """Distance from a point to the solid cylinder of radius ``param[k, 0]`` and half-length
    ``param[k, 2]`` along the z axis of frame ``T[j]`` (0 inside)."""
    dx, dy, dz = px - T[j, 0, 3], py - T[j, 1, 3], pz - T[j, 2, 3]
    x = T[j, 0, 0] * dx + T[j, 1, 0] * dy + T[j, 2, 0] * dz
    y = T[j, 0, 1] * dx + T[j, 1, 1] * dy + T[j, 2, 1] * dz
    z = T[j, 0, 2] * dx + T[j, 1, 2] * dy + T[j, 2, 2] * dz
    radial = max(math.sqrt(x * x + y * y) - param[k, 0], 0.0)
    axial = max(abs(z) - param[k, 2], 0.0)
    return math.sqrt(radial * radial + axial * axial)


@kernel(inline=True, allocates=False)
def _point_convex_distance(px, py, pz, T, j, param, k, cylinder):
    if cylinder:
        return _point_cylinder_distance(px, py, pz, T, j, param, k)
    return _point_box_distance(px, py, pz, T, j, param, k)


@kernel(allocates=False)
def segment_box_bounds(TS, i, half_length, TB, j, half, k, decide_above, decide_below, cylinder):
    """Bounds (lo, hi) on the distance from segment ``TS[i]`` to box ``TB[j]`` (or, with
    ``cylinder``, to the cylinder of :func:`_point_cylinder_distance`).

    The distance from a point moving along the segment to a convex body is a convex,
    1-Lipschitz function of the arc length, so a golden-section search brackets its minimum
    and the bracket width turns the best value found into a certified lower bound. The
    search stops as soon as the bounds decide the question: ``lo > decide_above`` or
    ``hi < decide_below``.
    """
    cx, cy, cz = TS[i, 0, 3], TS[i, 1, 3], TS[i, 2, 3]
    ax, ay, az = TS[i, 0, 2], TS[i, 1, 2], TS[i, 2, 2]
    centre = _point_convex_distance(cx, cy, cz, TB, j, half, k, cylinder)
    if half_length <= 0.0:
        return centre, centre
    a, b = -half_length, half_length
    if centre - half_length > decide_above or centre < decide_below:
        return max(centre - half_length, 0.0), centre
    best = min(
        centre,
        _point_convex_distance(cx + a * ax, cy + a * ay, cz + a * az, TB, j, half, k, cylinder),
        _point_convex_distance(cx + b * ax, cy + b * ay, cz + b * az, TB, j, half, k, cylinder),
    )
    t1 = b - _GOLDEN * (b - a)
    t2 = a + _GOLDEN * (b - a)
    f1 = _point_convex_distance(cx + t1 * ax, cy + t1 * ay, cz + t1 * az, TB, j, half, k, cylinder)
    f2 = _point_convex_distance(cx + t2 * ax, cy + t2 * ay, cz + t2 * az, TB, j, half, k, cylinder)
    for _ in range(_SEGMENT_BOX_ITERATIONS):
        best = min(best, f1, f2)
        lower = max(best - (b - a), 0.0)
        if best == 0.0 or best < decide_below or lower > decide_above:
            return lower, best
        if f1 < f2:
            b, t2, f2 = t2, t1, f1
            t1 = b - _GOLDEN * (b - a)
            f1 = _point_convex_distance(cx + t1 * ax, cy + t1 * ay, cz + t1 * az, TB, j, half, k, cylinder)
        else:
            a, t1, f1 = t1, t2, f2
            t2 = a + _GOLDEN * (b - a)
            f2 = _point_convex_distance(cx + t2 * ax, cy + t2 * ay, cz + t2 * az, TB, j, half, k, cylinder)
    best = min(best, f1, f2)
    return max(best - (b - a), 0.0), best


@kernel(allocates=False)
def segment_segment_distance(TA, i, ha, TB, j, hb):
    """Distance between two segments, each centred at a frame origin along its z axis."""
    p1x, p1y, p1z = TA[i, 0, 3] - ha * TA[i, 0, 2], TA[i, 1, 3] - ha * TA[i, 1, 2], TA[i, 2, 3] - ha * TA[i, 2, 2]
    p2x, p2y, p2z = TB[j, 0, 3] - hb * TB[j, 0, 2], TB[j, 1, 3] - hb * TB[j, 1, 2], TB[j, 2, 3] - hb * TB[j, 2, 2]
    d1x, d1y, d1z = 2.0 * ha * TA[i, 0, 2], 2.0 * ha * TA[i, 1, 2], 2.0 * ha * TA[i, 2, 2]
    d2x, d2y, d2z = 2.0 * hb * TB[j, 0, 2], 2.0 * hb * TB[j, 1, 2], 2.0 * hb * TB[j, 2, 2]
    rx, ry, rz = p1x - p2x, p1y - p2y, p1z - p2z
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    eps = 1e-14
    if a <= eps and e <= eps:
        s, t = 0.0, 0.0
    elif a <= eps:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e <= eps:
            t, s = 0.0, min(max(-c / a, 0.0), 1.0)
        else:
            b = d1x * d2x + d1y * d2y + d1z * d2z
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t, s = 0.0, min(max(-c / a, 0.0), 1.0)
            elif t > 1.0:
                t, s = 1.0, min(max((b - c) / a, 0.0), 1.0)
    qx = p1x + d1x * s - (p2x + d2x * t)
    qy = p1y + d1y * s - (p2y + d2y * t)
    qz = p1z + d1z * s - (p2z + d2z * t)
    return math.sqrt(qx * qx + qy * qy + qz * qz)


@kernel(allocates=False)
def box_box_separation(TA, i, HA, ka, TB, j, HB, kb):
    """Largest separation of the two boxes' projections over the 15 SAT axes.

    Positive: a separating axis exists and the boxes are at least that far apart.
    Negative: no axis separates them, so they overlap.
    """
    a0, a1, a2 = HA[ka, 0], HA[ka, 1], HA[ka, 2]
    b0, b1, b2 = HB[kb, 0], HB[kb, 1], HB[kb, 2]
    # R = A^T B and the centre offset in A's frame
    r00 = TA[i, 0, 0] * TB[j, 0, 0] + TA[i, 1, 0] * TB[j, 1, 0] + TA[i, 2, 0] * TB[j, 2, 0]
    r01 = TA[i, 0, 0] * TB[j, 0, 1] + TA[i, 1, 0] * TB[j, 1, 1] + TA[i, 2, 0] * TB[j, 2, 1]
    r02 = TA[i, 0, 0] * TB[j, 0, 2] + TA[i, 1, 0] * TB[j, 1, 2] + TA[i, 2, 0] * TB[j, 2, 2]
    r10 = TA[i, 0, 1] * TB[j, 0, 0] + TA[i, 1, 1] * TB[j, 1, 0] + TA[i, 2, 1] * TB[j, 2, 0]
    r11 = TA[i, 0, 1] * TB[j, 0, 1] + TA[i, 1, 1] * TB[j, 1, 1] + TA[i, 2, 1] * TB[j, 2, 1]
    r12 = TA[i, 0, 1] * TB[j, 0, 2] + TA[i, 1, 1] * TB[j, 1, 2] + TA[i, 2, 1] * TB[j, 2, 2]
    r20 = TA[i, 0, 2] * TB[j, 0, 0] + TA[i, 1, 2] * TB[j, 1, 0] + TA[i, 2, 2] * TB[j, 2, 0]
    r21 = TA[i, 0, 2] * TB[j, 0, 1] + TA[i, 1, 2] * TB[j, 1, 1] + TA[i, 2, 2] * TB[j, 2, 1]
    r22 = TA[i, 0, 2] * TB[j, 0, 2] + TA[i, 1, 2] * TB[j, 1, 2] + TA[i, 2, 2] * TB[j, 2, 2]
    e = 1e-12
    q00, q01, q02 = abs(r00) + e, abs(r01) + e, abs(r02) + e
    q10, q11, q12 = abs(r10) + e, abs(r11) + e, abs(r12) + e
    q20, q21, q22 = abs(r20) + e, abs(r21) + e, abs(r22) + e
    dx, dy, dz = TB[j, 0, 3] - TA[i, 0, 3], TB[j, 1, 3] - TA[i, 1, 3], TB[j, 2, 3] - TA[i, 2, 3]
    t0 = TA[i, 0, 0] * dx + TA[i, 1, 0] * dy + TA[i, 2, 0] * dz
    t1 = TA[i, 0, 1] * dx + TA[i, 1, 1] * dy + TA[i, 2, 1] * dz
    t2 = TA[i, 0, 2] * dx + TA[i, 1, 2] * dy + TA[i, 2, 2] * dz
    # face axes of A, then of B
    best = abs(t0) - a0 - (b0 * q00 + b1 * q01 + b2 * q02)
    best = max(best, abs(t1) - a1 - (b0 * q10 + b1 * q11 + b2 * q12))
    best = max(best, abs(t2) - a2 - (b0 * q20 + b1 * q21 + b2 * q22))
    if best > 0.0:
        return best
    best = max(best, abs(t0 * r00 + t1 * r10 + t2 * r20) - (a0 * q00 + a1 * q10 + a2 * q20) - b0)
    best = max(best, abs(t0 * r01 + t1 * r11 + t2 * r21) - (a0 * q01 + a1 * q11 + a2 * q21) - b1)
    best = max(best, abs(t0 * r02 + t1 * r12 + t2 * r22) - (a0 * q02 + a1 * q12 + a2 * q22) - b2)
    if best > 0.0:
        return best
    # edge-edge axes A_i x B_j, normalised; parallel edges repeat a face axis and are skipped
    best = _edge_axis(best, r00, t2 * r10 - t1 * r20, a1 * q20 + a2 * q10, b1 * q02 + b2 * q01)
    best = _edge_axis(best, r01, t2 * r11 - t1 * r21, a1 * q21 + a2 * q11, b0 * q02 + b2 * q00)
    best = _edge_axis(best, r02, t2 * r12 - t1 * r22, a1 * q22 + a2 * q12, b0 * q01 + b1 * q00)
    best = _edge_axis(best, r10, t0 * r20 - t2 * r00, a0 * q20 + a2 * q00, b1 * q12 + b2 * q11)
    best = _edge_axis(best, r11, t0 * r21 - t2 * r01, a0 * q21 + a2 * q01, b0 * q12 + b2 * q10)
    best = _edge_axis(best, r12, t0 * r22 - t2 * r02, a0 * q22 + a2 * q02, b0 * q11 + b1 * q10)
    best = _edge_axis(best, r20, t1 * r00 - t0 * r10, a0 * q10 + a1 * q00, b1 * q22 + b2 * q21)
    best = _edge_axis(best, r21, t1 * r01 - t0 * r11, a0 * q11 + a1 * q01, b0 * q22 + b2 * q20)
    best = _edge_axis(best, r22, t1 * r02 - t0 * r12, a0 * q12 + a1 * q02, b0 * q21 + b1 * q20)
    return best


@kernel(inline=True, allocates=False)
def _edge_axis(best, r, projection, ra, rb):
    norm_sq = 1.0 - r * r
    if norm_sq < 1e-10:
        return best
    return max(best, (abs(projection) - ra - rb) / math.sqrt(norm_sq))


@kernel(inline=True, allocates=False)
def _swept_sphere(mode, param, k):
    """(radius, half-length) of a swept sphere (mode 0), of the capsule around a cylinder
    (mode 1, CYLINDER_BOUND) or of the capsule inside one (mode 2, CYLINDER_CORE)."""
    if mode == 1:
        return param[k, 0], param[k, 2]
    if mode == 2:
        r, h = param[k, 0] * math.sqrt(2.0), param[k, 2]
        return min(r, h), max(h - r, 0.0)
    return param[k, 0], param[k, 1]


@kernel(inline=True, allocates=False)
def _basic_bounds(kind_a, mode_a, param_a, Ta, a, kind_b, mode_b, param_b, Tb, b, margin):
    """Bounds for two primitives seen as swept spheres or boxes."""
    if kind_a == SWEPT_SPHERE and kind_b == SWEPT_SPHERE:
        ra, ha = _swept_sphere(mode_a, param_a, a)
        rb, hb = _swept_sphere(mode_b, param_b, b)
        d = segment_segment_distance(Ta, a, ha, Tb, b, hb) - ra - rb
        return d, d
    if kind_a == BOX and kind_b == BOX:
        s = box_box_separation(Ta, a, param_a, a, Tb, b, param_b, b)
        return s, s
    if kind_a == SWEPT_SPHERE:
        r, h = _swept_sphere(mode_a, param_a, a)
        lo, hi = segment_box_bounds(Ta, a, h, Tb, b, param_b, b, r + margin, r - margin, False)
        return lo - r, hi - r
    r, h = _swept_sphere(mode_b, param_b, b)
    lo, hi = segment_box_bounds(Tb, b, h, Ta, a, param_a, a, r + margin, r - margin, False)
    return lo - r, hi - r


@kernel(inline=True, allocates=False)
def _mode(kind):
    return 1 if kind == CYLINDER_BOUND else 2 if kind == CYLINDER_CORE else 0


@kernel(inline=True, allocates=False)
def pair_bounds(kind_a, param_a, Ta, a, kind_b, param_b, Tb, b, margin):
    """Bounds (lo, hi) on the separation of primitives a and b (negative: overlap).

    Iterative tests may stop once ``lo > margin`` or ``hi < -margin`` is established. For the
    cylinder shapes only ``lo`` (bound) or ``hi`` (core) is meaningful, except for a cylinder
    against a swept sphere: that pair is measured exactly (segment-to-cylinder distance).
    """
    mode_a, mode_b = _mode(kind_a), _mode(kind_b)
    if mode_a == 0 and mode_b == 0:
        return _basic_bounds(kind_a, 0, param_a, Ta, a, kind_b, 0, param_b, Tb, b, margin)
    if kind_a == CYLINDER_BOUND and kind_b == SWEPT_SPHERE:
        r = param_b[b, 0]
        lo, hi = segment_box_bounds(Tb, b, param_b[b, 1], Ta, a, param_a, a, r + margin, r - margin, True)
        return lo - r, hi - r
    if kind_b == CYLINDER_BOUND and kind_a == SWEPT_SPHERE:
        r = param_a[a, 0]
        lo, hi = segment_box_bounds(Ta, a, param_a[a, 1], Tb, b, param_b, b, r + margin, r - margin, True)
        return lo - r, hi - r
    view_a = SWEPT_SPHERE if mode_a else kind_a
    view_b = SWEPT_SPHERE if mode_b else kind_b
    lo, hi = _basic_bounds(view_a, mode_a, param_a, Ta, a, view_b, mode_b, param_b, Tb, b, margin)
    if lo > margin or hi < -margin:
        return lo, hi
    view_a = BOX if mode_a else kind_a
    view_b = BOX if mode_b else kind_b
    lo_box, hi_box = _basic_bounds(view_a, mode_a, param_a, Ta, a, view_b, mode_b, param_b, Tb, b, margin)
    return max(lo, lo_box), min(hi, hi_box)


@kernel(inline=True, allocates=False)
def _exact_cylinder_pair(kind_a, exact_a, kind_b, exact_b):
    """A cylinder against an exact swept sphere (sphere, capsule) is measured exactly."""
    return ((kind_a == CYLINDER_BOUND and exact_b and kind_b == SWEPT_SPHERE)
            or (kind_b == CYLINDER_BOUND and exact_a and kind_a == SWEPT_SPHERE))


@kernel(inline=True, allocates=False)
def _point_inside(x, y, z, kind, param, T, j, margin):
    """Whether point (x, y, z) lies inside solid j by more than ``margin``: an exact box or
    swept sphere, or the cylinder that a CYLINDER_BOUND bounds."""
    dx, dy, dz = x - T[j, 0, 3], y - T[j, 1, 3], z - T[j, 2, 3]
    lx = T[j, 0, 0] * dx + T[j, 1, 0] * dy + T[j, 2, 0] * dz
    ly = T[j, 0, 1] * dx + T[j, 1, 1] * dy + T[j, 2, 1] * dz
    lz = T[j, 0, 2] * dx + T[j, 1, 2] * dy + T[j, 2, 2] * dz
    if kind == BOX:
        return abs(lx) < param[j, 0] - margin and abs(ly) < param[j, 1] - margin and abs(lz) < param[j, 2] - margin
    if kind == CYLINDER_BOUND:
        return lx * lx + ly * ly < (param[j, 0] - margin) ** 2 and abs(lz) < param[j, 2] - margin
    axial = max(abs(lz) - param[j, 1], 0.0)
    return lx * lx + ly * ly + axial * axial < (param[j, 0] - margin) ** 2


@kernel(inline=True, allocates=False)
def _witness_pair(Tw, w, first, count, points, kind, param, exact, T, j, margin):
    """HIT when a witness point of mesh w (posed in Tw) lies inside solid j, else
    UNDECIDED (also when j is not a solid whose inside is known: a mesh bound, another mesh)."""
    if not (exact[j] or kind[j] == CYLINDER_BOUND):
        return UNDECIDED
    for i in range(first, first + count):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        x = Tw[w, 0, 0] * px + Tw[w, 0, 1] * py + Tw[w, 0, 2] * pz + Tw[w, 0, 3]
        y = Tw[w, 1, 0] * px + Tw[w, 1, 1] * py + Tw[w, 1, 2] * pz + Tw[w, 1, 3]
        z = Tw[w, 2, 0] * px + Tw[w, 2, 1] * py + Tw[w, 2, 2] * pz + Tw[w, 2, 3]
        if _point_inside(x, y, z, kind[j], param, T, j, margin):
            return HIT
    return UNDECIDED


@kernel(inline=True, allocates=False)
def _support(kind, param, T, j, points, nx, ny, nz):
    """The point of shape j (posed in T) farthest in direction n: hull, box, the segment of a
    swept sphere (its radius is left to the caller) or the cylinder of a CYLINDER_BOUND
    (other kinds: their box of param)."""
    cx, cy, cz = T[j, 0, 3], T[j, 1, 3], T[j, 2, 3]
    if kind == HULL:
        lx = T[j, 0, 0] * nx + T[j, 1, 0] * ny + T[j, 2, 0] * nz
        ly = T[j, 0, 1] * nx + T[j, 1, 1] * ny + T[j, 2, 1] * nz
        lz = T[j, 0, 2] * nx + T[j, 1, 2] * ny + T[j, 2, 2] * nz
        first = int(param[j, 0])
        best, chosen = -np.inf, first
        for i in range(first, first + int(param[j, 1])):
            value = points[i, 0] * lx + points[i, 1] * ly + points[i, 2] * lz
            if value > best:
                best, chosen = value, i
        px, py, pz = points[chosen, 0], points[chosen, 1], points[chosen, 2]
        return (cx + T[j, 0, 0] * px + T[j, 0, 1] * py + T[j, 0, 2] * pz,
                cy + T[j, 1, 0] * px + T[j, 1, 1] * py + T[j, 1, 2] * pz,
                cz + T[j, 2, 0] * px + T[j, 2, 1] * py + T[j, 2, 2] * pz)
    if kind == SWEPT_SPHERE or kind == CYLINDER_BOUND:
        h = param[j, 1] if kind == SWEPT_SPHERE else param[j, 2]
        along = T[j, 0, 2] * nx + T[j, 1, 2] * ny + T[j, 2, 2] * nz
        s = h if along >= 0.0 else -h
        x, y, z = cx + s * T[j, 0, 2], cy + s * T[j, 1, 2], cz + s * T[j, 2, 2]
        if kind == SWEPT_SPHERE:
            return x, y, z
        r = param[j, 0]
        px, py, pz = nx - along * T[j, 0, 2], ny - along * T[j, 1, 2], nz - along * T[j, 2, 2]
        norm = math.sqrt(px * px + py * py + pz * pz)
        if norm < 1e-12:
            return x, y, z
        return x + r * px / norm, y + r * py / norm, z + r * pz / norm
    x, y, z = cx, cy, cz
    for k in range(3):
        s = param[j, k] if T[j, 0, k] * nx + T[j, 1, k] * ny + T[j, 2, k] * nz >= 0.0 else -param[j, k]
        x, y, z = x + s * T[j, 0, k], y + s * T[j, 1, k], z + s * T[j, 2, k]
    return x, y, z


@kernel(allocates=False)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel(allocates=False)
def _minus(a, b):
    return a[0] - b[0], a[1] - b[1], a[2] - b[2]


@kernel(allocates=False)
def _along(a, t, b):
    """a + t b"""
    return a[0] + t * b[0], a[1] + t * b[1], a[2] + t * b[2]


@kernel(allocates=False)
def _cross(a, b):
    return a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]


@kernel(allocates=False)
def _closest_on_triangle(a, b, c):
    """The point of triangle abc closest to the origin and the corners it depends on (bits
    1, 2, 4 for a, b, c): Ericson, "Real-Time Collision Detection" (2005), §5.1.5."""
    ab, ac = _minus(b, a), _minus(c, a)
    d1, d2 = -_dot(ab, a), -_dot(ac, a)
    if d1 <= 0.0 and d2 <= 0.0:
        return a, 1
    d3, d4 = -_dot(ab, b), -_dot(ac, b)
    if d3 >= 0.0 and d4 <= d3:
        return b, 2
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        return _along(a, d1 / (d1 - d3), ab), 3
    d5, d6 = -_dot(ab, c), -_dot(ac, c)
    if d6 >= 0.0 and d5 <= d6:
        return c, 4
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        return _along(a, d2 / (d2 - d6), ac), 5
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and d4 - d3 >= 0.0 and d5 - d6 >= 0.0:
        return _along(b, (d4 - d3) / ((d4 - d3) + (d5 - d6)), _minus(c, b)), 6
    denom = 1.0 / (va + vb + vc)
    return _along(_along(a, vb * denom, ab), vc * denom, ac), 7


@kernel(allocates=False)
def _origin_beyond(p, q, r, s):
    """Whether the origin is not strictly on the side of plane pqr where s is."""
    n = _cross(_minus(q, p), _minus(r, p))
    return -_dot(p, n) * _dot(_minus(s, p), n) <= 0.0


@kernel(allocates=False)
def _pick(mask, p0, p1, p2, p3):
    """The count and corners (in order) of the face of at most three corners whose bits are
    set in ``mask``."""
    q0, q1, q2 = p0, p0, p0
    count = 0
    for i in range(4):
        if mask & (1 << i):
            p = p0 if i == 0 else p1 if i == 1 else p2 if i == 2 else p3
            if count == 0:
                q0 = p
            elif count == 1:
                q1 = p
            else:
                q2 = p
            count += 1
    return count, q0, q1, q2, p3


@kernel(allocates=False)
def _closest_on_simplex(count, p0, p1, p2, p3):
    """The point of the simplex (``count`` corners) closest to the origin, and the bits of
    the corners of the smallest face holding it (15 with the origin inside a tetrahedron)."""
    if count == 1:
        return p0, 1
    if count == 2:
        d = _minus(p1, p0)
        dd = _dot(d, d)
        t = -_dot(p0, d) / dd if dd > 0.0 else 0.0
        if t <= 0.0:
            return p0, 1
        if t >= 1.0:
            return p1, 2
        return _along(p0, t, d), 3
    if count == 3:
        return _closest_on_triangle(p0, p1, p2)
    best, mask, best_sq = p0, 0, np.inf
    if _origin_beyond(p0, p1, p2, p3):
        v, m = _closest_on_triangle(p0, p1, p2)
        best, mask, best_sq = v, m, _dot(v, v)
    if _origin_beyond(p0, p2, p3, p1):
        v, m = _closest_on_triangle(p0, p2, p3)
        if _dot(v, v) < best_sq:
            best, mask, best_sq = v, (m & 1) | ((m & 2) << 1) | ((m & 4) << 1), _dot(v, v)
    if _origin_beyond(p0, p3, p1, p2):
        v, m = _closest_on_triangle(p0, p3, p1)
        if _dot(v, v) < best_sq:
            best, mask, best_sq = v, (m & 1) | ((m & 2) << 2) | ((m & 4) >> 1), _dot(v, v)
    if _origin_beyond(p1, p3, p2, p0):
        v, m = _closest_on_triangle(p1, p3, p2)
        if _dot(v, v) < best_sq:
            best, mask = v, ((m & 1) << 1) | ((m & 2) << 2) | (m & 4)
    if mask == 0:
        return (0.0, 0.0, 0.0), 15
    return best, mask


@kernel(allocates=False)
def _hull_distance(kind_a, param_a, Ta, a, kind_b, param_b, Tb, b, points, margin):
    """A certified lower bound on the distance between shapes a and b (one a HULL), with the
    last support points of a and of b.

    GJK on the Minkowski difference B - A (Gilbert, Johnson, Keerthi: "A fast procedure for
    computing the distance between complex objects in three-dimensional space", 1988), from
    the centres' difference. Each direction v gives the bound v·w/|v| with w the difference's
    support point against v, whatever the simplex arithmetic did; swept spheres are their
    segments, less the radius. Stops once the bound exceeds ``margin``, the iteration
    converges, or the origin lies in the simplex (the hulls overlap)."""
    radius = (param_a[a, 0] if kind_a == SWEPT_SPHERE else 0.0) + (param_b[b, 0] if kind_b == SWEPT_SPHERE else 0.0)
    v = (Tb[b, 0, 3] - Ta[a, 0, 3], Tb[b, 1, 3] - Ta[a, 1, 3], Tb[b, 2, 3] - Ta[a, 2, 3])
    if _dot(v, v) < 1e-24:
        v = (1.0, 0.0, 0.0)
    zero = (0.0, 0.0, 0.0)
    p0, p1, p2, p3, count = zero, zero, zero, zero, 0
    best = -np.inf
    sa, sb = zero, zero
    for _ in range(_GJK_ITERATIONS):
        vv = _dot(v, v)
        if not vv > 1e-24:      # also NaN from a degenerate simplex: the bound so far stands
            break
        sa = _support(kind_a, param_a, Ta, a, points, v[0], v[1], v[2])
        sb = _support(kind_b, param_b, Tb, b, points, -v[0], -v[1], -v[2])
        w = _minus(sb, sa)
        vw = _dot(v, w)
        norm = math.sqrt(vv)
        best = max(best, vw / norm - radius)
        if best > margin or (count > 0 and vv - vw <= 1e-12 * vv):
            break
        if count == 0:
            p0 = w
        elif count == 1:
            p1 = w
        elif count == 2:
            p2 = w
        else:
            p3 = w
        v, mask = _closest_on_simplex(count + 1, p0, p1, p2, p3)
        if mask == 15:
            break
        count, p0, p1, p2, p3 = _pick(mask, p0, p1, p2, p3)
    return best, sa, sb


@kernel(allocates=False)
def _box_around_hull(kind_a, param_a, Ta, a, kind_b, param_b, Tb, b, points, margin):
    """A lower bound on the distance between shapes a and b (one a HULL) from the box around
    each hull: the separating-axis test against a box or another hull's box, the segment
    search against a swept sphere; -inf for other shapes."""
    if kind_a == HULL and kind_b == HULL:
        return box_box_separation(Ta, a, points, int(param_a[a, 0]) - 1, Tb, b, points, int(param_b[b, 0]) - 1)
    if kind_a == HULL:
        return _box_around_hull_of(Ta, a, int(param_a[a, 0]) - 1, kind_b, param_b, Tb, b, points, margin)
    return _box_around_hull_of(Tb, b, int(param_b[b, 0]) - 1, kind_a, param_a, Ta, a, points, margin)


@kernel(inline=True, allocates=False)
def _box_around_hull_of(Th, h, row, kind, param, T, j, points, margin):
    if kind == BOX:
        return box_box_separation(Th, h, points, row, T, j, param, j)
    if kind == SWEPT_SPHERE:
        r = param[j, 0]
        lo, _ = segment_box_bounds(T, j, param[j, 1], Th, h, points, row, r + margin, r - margin, False)
        return lo - r
    return -np.inf


@kernel(inline=True, allocates=False)
def _sticks_out(Ts, s, hx, hy, hz, radius, To, o, H, row, margin):
    """Whether the box of half extents (hx, hy, hz) posed in Ts[s], grown by ``radius``, has a
    point more than ``margin`` outside the box H[row] posed in To[o] (both about their
    frames' origins): along some axis of the second box, its support passes the face."""
    dx, dy, dz = Ts[s, 0, 3] - To[o, 0, 3], Ts[s, 1, 3] - To[o, 1, 3], Ts[s, 2, 3] - To[o, 2, 3]
    for k in range(3):
        ux, uy, uz = To[o, 0, k], To[o, 1, k], To[o, 2, k]
        reach = (abs(ux * Ts[s, 0, 0] + uy * Ts[s, 1, 0] + uz * Ts[s, 2, 0]) * hx
                 + abs(ux * Ts[s, 0, 1] + uy * Ts[s, 1, 1] + uz * Ts[s, 2, 1]) * hy
                 + abs(ux * Ts[s, 0, 2] + uy * Ts[s, 1, 2] + uz * Ts[s, 2, 2]) * hz)
        if abs(ux * dx + uy * dy + uz * dz) + reach + radius > H[row, k] + margin:
            return True
    return False


@kernel(allocates=False)
def _inner_box_contact(kind_a, param_a, inner_a, exact_a, Ta, a, kind_b, param_b, inner_b, exact_b, Tb, b, points,
                       margin):
    """Contact from the boxes of a mesh with a core (one of a, b is a HULL): the box inside its
    core overlaps the other shape by more than ``margin``, and the other shape has a point
    outside the box around the mesh, so it reaches from inside the mesh's solid to outside
    and crosses its surface. Against another mesh both must do so, and both surfaces be
    connected: then neither solid holds the other, and the surfaces meet. Other shapes: no
    proof."""
    if kind_a == HULL:
        return _inner_box_contact_of(param_a, inner_a, Ta, a, kind_b, param_b, inner_b, exact_b, Tb, b, points, margin)
    return _inner_box_contact_of(param_b, inner_b, Tb, b, kind_a, param_a, inner_a, exact_a, Ta, a, points, margin)


@kernel(inline=True, allocates=False)
def _inner_box_contact_of(param_a, inner_a, Ta, a, kind_b, param_b, inner_b, exact_b, Tb, b, points, margin):
    if param_a[a, 2] < 1.0:
        return False
    core_a, around_a = int(param_a[a, 0]) - 2, int(param_a[a, 0]) - 1
    if kind_b == HULL:
        if param_b[b, 2] < 1.0 or inner_a[a, 2] < 0.0 or inner_b[b, 2] < 0.0:
            return False
        core_b, around_b = int(param_b[b, 0]) - 2, int(param_b[b, 0]) - 1
        return (box_box_separation(Ta, a, points, core_a, Tb, b, points, core_b) < -margin
                and _sticks_out(Ta, a, points[core_a, 0], points[core_a, 1], points[core_a, 2], 0.0, Tb, b, points,
                                around_b, margin)
                and _sticks_out(Tb, b, points[core_b, 0], points[core_b, 1], points[core_b, 2], 0.0, Ta, a, points,
                                around_a, margin))
    if not exact_b:
        return False
    if kind_b == BOX:
        return (box_box_separation(Ta, a, points, core_a, Tb, b, param_b, b) < -margin
                and _sticks_out(Tb, b, param_b[b, 0], param_b[b, 1], param_b[b, 2], 0.0, Ta, a, points, around_a,
                                margin))
    if kind_b == SWEPT_SPHERE:
        r = param_b[b, 0]
        _, hi = segment_box_bounds(Tb, b, param_b[b, 1], Ta, a, points, core_a, r + margin, r - margin, False)
        return hi - r < -margin and _sticks_out(Tb, b, 0.0, 0.0, param_b[b, 1], r, Ta, a, points, around_a, margin)
    return False


@kernel(allocates=False)
def _core_excess(x, y, z, T, j, param, inner, points, stop_above):
    """The largest excess n·p - d of point (x, y, z) over the core planes of mesh j (posed in
    T): negative inside the core (the distance to its boundary); the scan stops as soon as
    the excess passes ``stop_above``."""
    dx, dy, dz = x - T[j, 0, 3], y - T[j, 1, 3], z - T[j, 2, 3]
    lx = T[j, 0, 0] * dx + T[j, 1, 0] * dy + T[j, 2, 0] * dz
    ly = T[j, 0, 1] * dx + T[j, 1, 1] * dy + T[j, 2, 1] * dz
    lz = T[j, 0, 2] * dx + T[j, 1, 2] * dy + T[j, 2, 2] * dz
    first = int(inner[j, 0] + inner[j, 1])
    best = -np.inf
    for i in range(first, first + int(param[j, 2])):
        excess = points[i, 0] * lx + points[i, 1] * ly + points[i, 2] * lz - points[i, 3]
        if excess > best:
            best = excess
            if best > stop_above:
                return best
    return best


@kernel(allocates=False)
def _crosses_core(T, j, param, inner, points, radius, margin, x, y, z, inside, outside):
    """Fold one key point of a convex solid (a box corner, a swept sphere's end, grown by
    ``radius``) into (inside, outside): whether the solid has a point in mesh j's core by
    more than ``margin``, and one beyond its hull by more than ``margin``."""
    stop = -margin if outside else margin + inner[j, 2] - radius
    excess = _core_excess(x, y, z, T, j, param, inner, points, stop)
    return inside or excess < -margin, outside or excess + radius > margin + inner[j, 2]


@kernel(allocates=False)
def _solid_crosses_mesh(Tm, m, param_m, inner_m, kind, param, T, j, points, margin):
    """Whether the box or swept sphere j has a point in the core of mesh m and one beyond its
    hull: being connected, it then meets the mesh's surface, and fcl the triangles there."""
    inside, outside = False, False
    if kind[j] == BOX:
        for corner in range(8):
            x, y, z = T[j, 0, 3], T[j, 1, 3], T[j, 2, 3]
            for k in range(3):
                s = param[j, k] if corner & (1 << k) else -param[j, k]
                x, y, z = x + s * T[j, 0, k], y + s * T[j, 1, k], z + s * T[j, 2, k]
            inside, outside = _crosses_core(Tm, m, param_m, inner_m, points, 0.0, margin, x, y, z, inside, outside)
            if inside and outside:
                return True
        return False
    h, r = param[j, 1], param[j, 0]
    for end in (-h, h):
        x, y, z = T[j, 0, 3] + end * T[j, 0, 2], T[j, 1, 3] + end * T[j, 1, 2], T[j, 2, 3] + end * T[j, 2, 2]
        inside, outside = _crosses_core(Tm, m, param_m, inner_m, points, r, margin, x, y, z, inside, outside)
        if inside and outside:
            return True
    return False


@kernel(allocates=False)
def _surface_crosses_mesh(Tw, w, param_w, inner_w, sw, Tm, m, param_m, inner_m, points, margin):
    """Whether mesh w's surface (one connected piece) has a point in the core of mesh m and
    one beyond m's hull: it then crosses m's surface, and fcl finds the triangles there. The
    candidates: w's support vertex ``sw`` towards m, and w's vertex farthest from m."""
    if inner_w[w, 2] < 0.0 or param_m[m, 2] < 1.0:
        return False
    if _core_excess(sw[0], sw[1], sw[2], Tm, m, param_m, inner_m, points, -margin) >= -margin:
        return False
    far = _support(HULL, param_w, Tw, w, points, Tw[w, 0, 3] - Tm[m, 0, 3], Tw[w, 1, 3] - Tm[m, 1, 3],
                   Tw[w, 2, 3] - Tm[m, 2, 3])
    bound = margin + inner_m[m, 2]
    return _core_excess(far[0], far[1], far[2], Tm, m, param_m, inner_m, points, bound) > bound


@kernel(allocates=False)
def _mesh_contact(Tw, w, param_w, inner_w, sw, kind, param, inner, exact, T, j, sj, points, margin):
    """HIT when mesh w (posed in Tw, ``sw`` its GJK support vertex) provably touches shape j
    of the other set (``sj`` its support point), else UNDECIDED. Against a solid primitive: a
    vertex or witness point of w's surface inside it, or the primitive crossing w's core
    (_solid_crosses_mesh); against another mesh: either surface crossing the other's core
    (_surface_crosses_mesh)."""
    if kind[j] == HULL:
        if (_surface_crosses_mesh(Tw, w, param_w, inner_w, sw, T, j, param, inner, points, margin)
                or _surface_crosses_mesh(T, j, param, inner, sj, Tw, w, param_w, inner_w, points, margin)):
            return HIT
        return UNDECIDED
    if not (exact[j] or kind[j] == CYLINDER_BOUND):
        return UNDECIDED
    if _point_inside(sw[0], sw[1], sw[2], kind[j], param, T, j, margin):
        return HIT
    if _witness_pair(Tw, w, int(inner_w[w, 0]), int(inner_w[w, 1]), points, kind, param, exact, T, j, margin) == HIT:
        return HIT
    crossing = (param_w[w, 2] > 0.0 and (kind[j] == BOX or kind[j] == SWEPT_SPHERE)
                and _solid_crosses_mesh(Tw, w, param_w, inner_w, kind, param, T, j, points, margin))
    return HIT if crossing else UNDECIDED


@kernel(allocates=False)
def _inscribed_pair(Tw, w, inner_w, points, Ts, j, radius, reach, margin):
    """HIT when mesh A (primitive w, posed in Tw) has a witness point inside the sphere j
    inside mesh B's solid and another one beyond B's reach (so outside B's solid): A's surface,
    when it is one connected piece (inner_w[w, 2]), then passes from inside B to outside and
    crosses B's surface, where fcl finds intersecting triangles. Otherwise FREE (no proof)."""
    if inner_w[w, 2] < 0.0:
        return FREE
    inside, outside = False, False
    cx, cy, cz = Ts[j, 0, 3], Ts[j, 1, 3], Ts[j, 2, 3]
    deep, far = (radius - margin) ** 2, (reach + margin) ** 2
    for i in range(int(inner_w[w, 0]), int(inner_w[w, 0]) + int(inner_w[w, 1])):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        x = Tw[w, 0, 0] * px + Tw[w, 0, 1] * py + Tw[w, 0, 2] * pz + Tw[w, 0, 3] - cx
        y = Tw[w, 1, 0] * px + Tw[w, 1, 1] * py + Tw[w, 1, 2] * pz + Tw[w, 1, 3] - cy
        z = Tw[w, 2, 0] * px + Tw[w, 2, 1] * py + Tw[w, 2, 2] * pz + Tw[w, 2, 3] - cz
        d2 = x * x + y * y + z * z
        inside = inside or d2 < deep
        outside = outside or d2 > far
        if inside and outside:
            return HIT
    return FREE


@kernel(allocates=False)
def _hull_pair(kind_a, param_a, inner_kind_a, inner_a, exact_a, Ta, a,
               kind_b, param_b, inner_kind_b, inner_b, exact_b, Tb, b, margin, points):
    """:func:`classify_pair` when a or b is a mesh's HULL: its box, the boxes' contact test,
    GJK, then the witnesses of contact."""
    if _box_around_hull(kind_a[a], param_a, Ta, a, kind_b[b], param_b, Tb, b, points, margin) > margin:
        return FREE
    if _inner_box_contact(kind_a[a], param_a, inner_a, exact_a[a], Ta, a, kind_b[b], param_b, inner_b, exact_b[b],
                          Tb, b, points, margin):
        return HIT
    lower, sa, sb = _hull_distance(kind_a[a], param_a, Ta, a, kind_b[b], param_b, Tb, b, points, margin)
    if lower > margin:
        return FREE
    if inner_kind_a[a] == INSCRIBED:
        return _inscribed_pair(Tb, b, inner_b, points, Ta, a, param_a[a, 0], inner_a[a, 0], margin)
    if inner_kind_b[b] == INSCRIBED:
        return _inscribed_pair(Ta, a, inner_a, points, Tb, b, param_b[b, 0], inner_b[b, 0], margin)
    if lower > 0.0:
        return UNDECIDED    # apart, but by less than the margin
    if kind_a[a] == HULL:
        return _mesh_contact(Ta, a, param_a, inner_a, sa, kind_b, param_b, inner_b, exact_b, Tb, b, sb, points, margin)
    return _mesh_contact(Tb, b, param_b, inner_b, sb, kind_a, param_a, inner_a, exact_a, Ta, a, sa, points, margin)


@kernel(inline=True, allocates=False)
def classify_pair(kind_a, param_a, inner_kind_a, inner_a, exact_a, Ta, a,
                  kind_b, param_b, inner_kind_b, inner_b, exact_b, Tb, b, margin, points):
    """FREE, HIT or UNDECIDED for primitive a of one set and b of another (posed in Ta, Tb).

    A set is given by its outer kinds and parameters, inner kinds and parameters, and whether
    the outer shape is exact; ``points`` holds the hull vertices and witness points of meshes.
    """
    if kind_a[a] == HULL or kind_b[b] == HULL:
        return _hull_pair(kind_a, param_a, inner_kind_a, inner_a, exact_a, Ta, a,
                          kind_b, param_b, inner_kind_b, inner_b, exact_b, Tb, b, margin, points)
    lo, hi = pair_bounds(kind_a[a], param_a, Ta, a, kind_b[b], param_b, Tb, b, margin)
    if lo > margin:
        return FREE
    if inner_kind_a[a] == INSCRIBED or inner_kind_b[b] == INSCRIBED:
        return FREE     # a witness-only sphere against anything but a mesh hull
    if (exact_a[a] and exact_b[b]) or _exact_cylinder_pair(kind_a[a], exact_a[a], kind_b[b], exact_b[b]):
        if hi < -margin:
            return HIT
    elif inner_kind_a[a] != NO_SHAPE and inner_kind_b[b] != NO_SHAPE:
        _, inner_hi = pair_bounds(inner_kind_a[a], inner_a, Ta, a, inner_kind_b[b], inner_b, Tb, b, margin)
        if inner_hi < -margin:
            return HIT
    # two boxes' separating-axis gap falls short of their distance where they meet edge to
    # edge, and the capsule and the box around a cylinder both stick out at its rims: GJK on
    # the solids themselves (exact supports) proves such pairs apart
    if kind_a[a] != SWEPT_SPHERE and kind_b[b] != SWEPT_SPHERE and \
            _hull_distance(kind_a[a], param_a, Ta, a, kind_b[b], param_b, Tb, b, points, margin)[0] > margin:
        return FREE
    return UNDECIDED


@kernel(inline=True, allocates=False)
def _pose_centres(prim_link, prim_local, link_T, centres, posed):
    """Centres of the primitives after FK, as rows x, y, z of ``centres`` (their full poses are
    composed on demand by :func:`_ensure_pose`, for the few pairs that pass the sphere test)."""
    for p in range(prim_link.shape[0]):
        k = prim_link[p]
        x, y, z = prim_local[p, 0, 3], prim_local[p, 1, 3], prim_local[p, 2, 3]
        centres[0, p] = link_T[k, 0, 0] * x + link_T[k, 0, 1] * y + link_T[k, 0, 2] * z + link_T[k, 0, 3]
        centres[1, p] = link_T[k, 1, 0] * x + link_T[k, 1, 1] * y + link_T[k, 1, 2] * z + link_T[k, 1, 3]
        centres[2, p] = link_T[k, 2, 0] * x + link_T[k, 2, 1] * y + link_T[k, 2, 2] * z + link_T[k, 2, 3]
        posed[p] = False


@kernel(inline=True, allocates=False)
def _ensure_pose(p, prim_link, prim_local, link_T, prim_T, posed):
    if posed[p]:
        return
    k = prim_link[p]
    for r in range(3):
        l0, l1, l2, l3 = link_T[k, r, 0], link_T[k, r, 1], link_T[k, r, 2], link_T[k, r, 3]
        for c in range(4):
            prim_T[p, r, c] = l0 * prim_local[p, 0, c] + l1 * prim_local[p, 1, c] + l2 * prim_local[p, 2, c]
        prim_T[p, r, 3] += l3
    prim_T[p, 3, 0] = 0.0
    prim_T[p, 3, 1] = 0.0
    prim_T[p, 3, 2] = 0.0
    prim_T[p, 3, 3] = 1.0
    posed[p] = True


# A configuration is classified from plain arrays only: numba pays for every array taken out
# of a tuple (a view plus reference counting), so the tuples of the Python side are unpacked
# once per batch.  Robot primitives: prim_link, prim_local (pose in the link), kind, param,
# inner_kind, inner, exact, radius.  Obstacles: the same (o*) with poses obstacle_T.
#
# World pairs are grouped by robot primitive: group g holds primitive world_prim[g] against
# the obstacles pair_obstacle[world_start[g]:world_start[g + 1]]; column w of pair_sphere
# holds obstacle w's centre and the squared reach (radius sum + margin)^2, so the sphere pass
# is one contiguous loop that counts close obstacles (integer counting vectorises) before any
# of them is looked at. Self pairs: rows (a, b) of self_pairs, squared reach in self_reach2,
# in groups (see workbench.collision.robot_layout.self_pair_arrays) that a cluster sphere test or
# an unchanged joint mask proves free as a whole.
# (Python 3.11 passes calls of more than 30 arguments as *args, which numba cannot inline:
# hence the stacked arrays.)


@kernel(inline=True, allocates=False)
def _world_pair(a, o, centres, prim_link, prim_local, link_T, prim_T, posed,
                kind, param, inner_kind, inner, exact, radius,
                okind, oparam, oinner_kind, oinner, oexact, obstacle_T, margin, points):
    """Classify robot primitive a against obstacle o once their bounding spheres overlap."""
    # a's bounding sphere against the obstacle itself (box or cylinder): certified, needs only
    # a's centre, and much tighter than the obstacle's bounding sphere for walls and pillars
    if (okind[o] == BOX or okind[o] == CYLINDER_BOUND) and _point_convex_distance(
            centres[0, a], centres[1, a], centres[2, a], obstacle_T, o, oparam, o,
            okind[o] == CYLINDER_BOUND) - radius[a] > margin:
        return FREE
    _ensure_pose(a, prim_link, prim_local, link_T, prim_T, posed)
    return classify_pair(kind, param, inner_kind, inner, exact, prim_T, a,
                         okind, oparam, oinner_kind, oinner, oexact, obstacle_T, o, margin, points)


@kernel(inline=True, allocates=False)
def _self_pair(a, b, prim_link, prim_local, link_T, prim_T, posed, kind, param, inner_kind, inner, exact, margin,
               points):
    _ensure_pose(a, prim_link, prim_local, link_T, prim_T, posed)
    _ensure_pose(b, prim_link, prim_local, link_T, prim_T, posed)
    return classify_pair(kind, param, inner_kind, inner, exact, prim_T, a,
                         kind, param, inner_kind, inner, exact, prim_T, b, margin, points)


@kernel(inline=True, allocates=False)
def _close(centres, a, x, y, z, reach2):
    dx, dy, dz = centres[0, a] - x, centres[1, a] - y, centres[2, a] - z
    return dx * dx + dy * dy + dz * dz <= reach2


@kernel(inline=True, allocates=False)
def _tally(result, status, record, rows, pair_kind, a, b):
    """Fold one pair's result into the configuration's status; an undecided pair is recorded
    as row ``rows`` (pair_kind, a, b) of ``record`` (past its capacity: counted, not written)."""
    if result == HIT:
        return HIT, rows
    if result == UNDECIDED:
        if rows < record.shape[0]:
            record[rows, 0], record[rows, 1], record[rows, 2] = pair_kind, a, b
        rows += 1
        if status == FREE:
            return UNDECIDED, rows
    return status, rows


@kernel(inline=True, allocates=False)
def _self_pass(start, stop, self_pairs, self_reach2, centres, prim_link, prim_local, link_T, prim_T, posed, kind,
               param, inner_kind, inner, exact, margin, points, status, record, rows):
    """Self pairs ``start`` to ``stop`` folded into ``status``: (status, rows, all of them FREE).
    Stops at the first HIT."""
    free = True
    for s in range(start, stop):
        a, b = self_pairs[s, 0], self_pairs[s, 1]
        if not _close(centres, a, centres[0, b], centres[1, b], centres[2, b], self_reach2[s]):
            continue
        result = _self_pair(a, b, prim_link, prim_local, link_T, prim_T, posed, kind, param, inner_kind, inner,
                            exact, margin, points)
        if result == HIT:
            return HIT, rows, False
        free = free and result == FREE
        status, rows = _tally(result, status, record, rows, 1, a, b)
    return status, rows, free


# Inlined into _classify_rows, which runs without reference counting: numba would otherwise
# count references to each of these arrays on every configuration, which cost more than the
# whole sphere pass (measured 2x slower).
@kernel(inline=True, allocates=False)
def classify_configuration(link_T, centres, prim_T, posed,
                           prim_link, prim_local, kind, param, inner_kind, inner, exact, radius,
                           okind, oparam, oinner_kind, oinner, oexact, obstacle_T,
                           world_prim, world_start, pair_obstacle, pair_sphere,
                           self_pairs, self_reach2, group_start, group_free, margin, record, rows, points):
    """Classify one configuration whose link poses are in ``link_T`` (centres already posed);
    it stops at the first HIT.

    Self pairs come in groups (rows ``group_start[g]`` to ``group_start[g + 1]``); a group with
    ``group_free[g]`` set is known free and skipped. On return ``group_free[g]`` says whether
    every pair of group g is proven free in this configuration (of the groups reached).
    Undecided pairs are recorded from row ``rows`` of ``record`` (int array) on, as rows
    (kind, i, j): kind 0 = robot primitive i vs obstacle j, 1 = robot primitives i and j.
    Returns (FREE | HIT | UNDECIDED, rows after the last recorded).
    """
    status = FREE
    if group_free.shape[0] <= 1:   # one group (a small arm): no group bookkeeping, measured ~10 % faster
        status, rows, _ = _self_pass(0, self_pairs.shape[0], self_pairs, self_reach2, centres, prim_link, prim_local,
                                     link_T, prim_T, posed, kind, param, inner_kind, inner, exact, margin, points,
                                     status, record, rows)
        if status == HIT:
            return HIT, rows
    else:
        for g in range(group_free.shape[0]):
            if group_free[g]:
                continue
            status, rows, group_free[g] = _self_pass(group_start[g], group_start[g + 1], self_pairs, self_reach2,
                                                     centres, prim_link, prim_local, link_T, prim_T, posed, kind,
                                                     param, inner_kind, inner, exact, margin, points, status, record,
                                                     rows)
            if status == HIT:
                return HIT, rows
    for g in range(world_prim.shape[0]):
        a = world_prim[g]
        x, y, z = centres[0, a], centres[1, a], centres[2, a]
        start, stop = world_start[g], world_start[g + 1]
        close = 0
        for w in range(start, stop):
            dx, dy, dz = x - pair_sphere[0, w], y - pair_sphere[1, w], z - pair_sphere[2, w]
            close += dx * dx + dy * dy + dz * dz <= pair_sphere[3, w]
        if close == 0:
            continue
        for w in range(start, stop):
            dx, dy, dz = x - pair_sphere[0, w], y - pair_sphere[1, w], z - pair_sphere[2, w]
            if dx * dx + dy * dy + dz * dz > pair_sphere[3, w]:
                continue
            o = pair_obstacle[w]
            result = _world_pair(a, o, centres, prim_link, prim_local, link_T, prim_T, posed, kind, param,
                                 inner_kind, inner, exact, radius, okind, oparam, oinner_kind, oinner, oexact,
                                 obstacle_T, margin, points)
            if result == HIT:
                return HIT, rows
            status, rows = _tally(result, status, record, rows, 0, a, o)
    return status, rows


# Voxel occupancy (see workbench.collision.layers.VoxelLayer): states are bytes 0 unknown,
# 1 free, 2 occupied; the coarse grid holds per 4x4x4 block the bits of what it contains, so
# the search skips blocks with nothing that blocks the primitive at hand.
VOXEL_OCCUPIED_BIT, VOXEL_UNKNOWN_BIT = 1, 2


@kernel(inline=True, allocates=False)
def _aabb_extent(a, kind, param, prim_T, radius, axis):
    """Half extent along world ``axis`` of the axis-aligned box around primitive a's outer
    shape (posed in prim_T): exact for boxes and swept spheres, the capsule around a
    cylinder for cylinders, the bounding sphere otherwise."""
    if kind[a] == BOX:
        return (abs(prim_T[a, axis, 0]) * param[a, 0] + abs(prim_T[a, axis, 1]) * param[a, 1]
                + abs(prim_T[a, axis, 2]) * param[a, 2])
    if kind[a] == SWEPT_SPHERE:
        return abs(prim_T[a, axis, 2]) * param[a, 1] + param[a, 0]
    if kind[a] == CYLINDER_BOUND:
        return abs(prim_T[a, axis, 2]) * param[a, 2] + param[a, 0]
    return radius[a]


@kernel(inline=True, allocates=False)
def _voxel_range(centre, extent, grow, low, size, count):
    """First and last voxel index along one axis that a primitive's box may touch."""
    first = math.floor((centre - extent - grow - low) / size)
    last = math.floor((centre + extent + grow - low) / size)
    return max(first, 0), min(last, count - 1)


@kernel(allocates=False)
def classify_voxels(centres, prim_T, posed, prim_link, prim_local, link_T, kind, param, inner_kind, inner, exact,
                    radius, voxel_prims, unknown_prims, states, coarse, geometry,
                    vkind, vparam, vinner_kind, vinner, vexact, voxel_T, margin, status, record, rows, points):
    """Fold the voxel pairs of one configuration into ``status`` (FREE or UNDECIDED so far).

    Each blocking voxel near a primitive is an exact box (``vparam``: half side plus padding)
    tested with the box kernels, after a point-box test of the primitive's bounding sphere;
    it stops at the first HIT. Undecided pairs are recorded as (2, primitive, flat voxel
    index); rows past the record's capacity are counted, not written.
    """
    nx, ny, nz = states.shape[0], states.shape[1], states.shape[2]
    ox, oy, oz, size, block, half = geometry[0], geometry[1], geometry[2], geometry[3], int(geometry[4]), geometry[5]
    grow = half - 0.5 * size + margin
    for g in range(voxel_prims.shape[0]):
        a = voxel_prims[g]
        _ensure_pose(a, prim_link, prim_local, link_T, prim_T, posed)
        cx, cy, cz = centres[0, a], centres[1, a], centres[2, a]
        x0, x1 = _voxel_range(cx, _aabb_extent(a, kind, param, prim_T, radius, 0), grow, ox, size, nx)
        y0, y1 = _voxel_range(cy, _aabb_extent(a, kind, param, prim_T, radius, 1), grow, oy, size, ny)
        z0, z1 = _voxel_range(cz, _aabb_extent(a, kind, param, prim_T, radius, 2), grow, oz, size, nz)
        if x0 > x1 or y0 > y1 or z0 > z1:
            continue
        unknown_blocks = unknown_prims[a]
        mask = VOXEL_OCCUPIED_BIT | (VOXEL_UNKNOWN_BIT if unknown_blocks else 0)
        reach = radius[a] + margin
        for bx in range(x0 // block, x1 // block + 1):
            for by in range(y0 // block, y1 // block + 1):
                for bz in range(z0 // block, z1 // block + 1):
                    if (coarse[bx, by, bz] & mask) == 0:
                        continue
                    for ix in range(max(x0, bx * block), min(x1, bx * block + block - 1) + 1):
                        vx = ox + (ix + 0.5) * size
                        ex = max(abs(cx - vx) - half, 0.0)
                        for iy in range(max(y0, by * block), min(y1, by * block + block - 1) + 1):
                            vy = oy + (iy + 0.5) * size
                            ey = max(abs(cy - vy) - half, 0.0)
                            for iz in range(max(z0, bz * block), min(z1, bz * block + block - 1) + 1):
                                state = states[ix, iy, iz]
                                if state != 2 and not (state == 0 and unknown_blocks):
                                    continue
                                vz = oz + (iz + 0.5) * size
                                ez = max(abs(cz - vz) - half, 0.0)
                                if ex * ex + ey * ey + ez * ez > reach * reach:
                                    continue
                                voxel_T[0, 0, 3], voxel_T[0, 1, 3], voxel_T[0, 2, 3] = vx, vy, vz
                                result = classify_pair(kind, param, inner_kind, inner, exact, prim_T, a, vkind, vparam,
                                                       vinner_kind, vinner, vexact, voxel_T, 0, margin, points)
                                if result == HIT:
                                    return HIT, rows
                                if result == UNDECIDED:
                                    if status == FREE:
                                        status = UNDECIDED
                                    if rows < record.shape[0]:
                                        record[rows, 0], record[rows, 1] = 2, a
                                        record[rows, 2] = (ix * ny + iy) * nz + iz
                                    rows += 1
    return status, rows


@kernel
def _voxel_box(geometry):
    """The kernel arrays of one voxel box (half side plus padding), posed in the returned frame."""
    half = geometry[5]
    vkind = np.full(1, BOX, dtype=np.int64)
    vparam = np.full((1, 3), half)
    vexact = np.ones(1, dtype=np.bool_)
    voxel_T = np.zeros((1, 4, 4))
    for i in range(4):
        voxel_T[0, i, i] = 1.0
    return vkind, vparam, vexact, voxel_T


@kernel(inline=True, allocates=False)
def _finite_row(Q, n):
    for j in range(Q.shape[1]):
        if not math.isfinite(Q[n, j]):
            return False
    return True



@kernel(inline=True, allocates=False)
def _keep_unmoved_groups(Q, n, group_mask, group_free):
    """Keep the "proven free" flag of the self-pair groups whose joints have the same values in
    configuration n as in n - 1 (their pairs' relative poses are then the same); clear the
    others. Joint j is bit min(j, 62) of a group's mask."""
    moved = np.int64(0)
    for j in range(Q.shape[1]):
        if Q[n, j] != Q[n - 1, j]:
            moved |= np.int64(1) << min(j, 62)
    for g in range(group_mask.shape[0]):
        if group_mask[g] & moved:
            group_free[g] = False


@kernel(inline=True, allocates=False)
def _prove_separated_groups(centres, radius, cluster_start, cluster_prims, group_cluster, group_free, margin, spheres):
    """Mark free the self-pair groups whose two clusters' bounding spheres are apart by more
    than ``margin``: then so is every primitive pair between them. A cluster's sphere is
    centred at the mean of its primitives' centres, with the radius reaching the farthest of
    their bounding spheres (grown by 1 nm against rounding). One cluster proves nothing."""
    if cluster_start.shape[0] <= 2:
        return
    for c in range(cluster_start.shape[0] - 1):
        first, stop = cluster_start[c], cluster_start[c + 1]
        x, y, z = 0.0, 0.0, 0.0
        for i in range(first, stop):
            p = cluster_prims[i]
            x, y, z = x + centres[0, p], y + centres[1, p], z + centres[2, p]
        count = stop - first
        x, y, z = x / count, y / count, z / count
        reach = 0.0
        for i in range(first, stop):
            p = cluster_prims[i]
            dx, dy, dz = centres[0, p] - x, centres[1, p] - y, centres[2, p] - z
            reach = max(reach, math.sqrt(dx * dx + dy * dy + dz * dz) + radius[p])
        spheres[0, c], spheres[1, c], spheres[2, c], spheres[3, c] = x, y, z, reach + 1e-9
    for g in range(group_cluster.shape[0]):
        a, b = group_cluster[g, 0], group_cluster[g, 1]
        if group_free[g] or a == b:
            continue
        dx, dy, dz = spheres[0, a] - spheres[0, b], spheres[1, a] - spheres[1, b], spheres[2, a] - spheres[2, b]
        reach = spheres[3, a] + spheres[3, b] + margin
        if dx * dx + dy * dy + dz * dz > reach * reach:
            group_free[g] = True

@kernel
def _scratch(parent, n_prims, n_clusters, n_groups):
    """Work arrays of a batch: cluster spheres, link poses, primitive poses and centres, which
    primitives are posed, which self-pair groups are known free."""
    return (np.empty((4, n_clusters)), np.empty((parent.shape[0], 4, 4)), np.empty((n_prims, 4, 4)),
            np.empty((3, n_prims)), np.zeros(n_prims, dtype=np.bool_), np.zeros(n_groups, dtype=np.bool_))


@kernel
def classify_batch(Q, kinematics, robot, obstacles, world, self_pairs, margin, stop_at_first, out, record,
                   record_start):
    """Classify configurations in order into ``out``; returns how many were evaluated.

    ``robot``/``obstacles``/``world``/``self_pairs`` are the tuples built by
    :mod:`workbench.collision.checker`. A configuration with a non-finite value is HIT (never
    valid). With ``stop_at_first`` it stops after the first configuration that is not FREE.
    The undecided pairs of an UNDECIDED configuration n (the ones the exact checker must
    test) are rows ``record_start[n]`` to ``record_start[n + 1]`` of ``record``, as for
    :func:`classify_configuration`; rows past the record's capacity are counted, not written.
    """
    parent, prim_link = kinematics[1], robot[0]
    cluster_start, group_mask = self_pairs[5], self_pairs[3]
    scratch = _scratch(parent, prim_link.shape[0], cluster_start.shape[0] - 1, group_mask.shape[0])
    return _classify_rows(Q, kinematics, robot, obstacles, world, self_pairs, None, None, margin, stop_at_first, out,
                          record, record_start, scratch)


@kernel
def classify_batch_in_grid(Q, kinematics, robot, obstacles, world, self_pairs, voxels, margin, stop_at_first, out,
                           record, record_start):
    """:func:`classify_batch` in a world with a voxel grid, ``voxels`` as the checker builds it."""
    parent, prim_link = kinematics[1], robot[0]
    cluster_start, group_mask = self_pairs[5], self_pairs[3]
    scratch = _scratch(parent, prim_link.shape[0], cluster_start.shape[0] - 1, group_mask.shape[0])
    return _classify_rows(Q, kinematics, robot, obstacles, world, self_pairs, voxels, _voxel_box(voxels[2]), margin,
                          stop_at_first, out, record, record_start, scratch)


# The loop over configurations, without reference counting (_nrt=False; every array it reads
# belongs to classify_batch for the whole call), with classify_configuration inlined into it.
# A call of classify_configuration per configuration passed about 230 machine words (each array
# is a pointer, sizes and strides): on the small arms that cost 4-5 % of the batch (perf, see
# docs/algorithms.md), and inlining it made the batch 10-15 % faster than before.
# It is the one kernel compiled twice: without a grid (``voxels`` None: numba compiles the
# voxel pass away, and no grid arrays are passed in from Python on each call, about 1 us of
# the 6 us a single check costs) and with one (only for exploration's mapped worlds).
@kernel(allocates=False)
def _classify_rows(Q, kinematics, robot, obstacles, world, self_pairs, voxels, voxel_box, margin, stop_at_first,
                   out, record, record_start, scratch):
    base, parent, origin, axis, joint_type, source, multiplier, offset = kinematics
    prim_link, prim_local, kind, param, inner_kind, inner, exact, radius, points = robot
    okind, oparam, oinner_kind, oinner, oexact, _, obstacle_T = obstacles
    world_prim, world_start, pair_obstacle, pair_sphere = world
    self_index, self_reach2, group_start, group_mask, group_cluster, cluster_start, cluster_prims = self_pairs
    spheres, link_T, prim_T, centres, posed, group_free = scratch
    grouped = group_mask.shape[0] > 1
    rows = 0
    record_start[0] = 0
    for n in range(Q.shape[0]):
        if not _finite_row(Q, n):
            out[n] = HIT
            for g in range(group_free.shape[0]):
                group_free[g] = False
        else:
            if n > 0 and grouped:
                _keep_unmoved_groups(Q, n, group_mask, group_free)
            fk_links_into(Q, n, base, parent, origin, axis, joint_type, source, multiplier, offset, link_T)
            _pose_centres(prim_link, prim_local, link_T, centres, posed)
            if grouped:
                _prove_separated_groups(centres, radius, cluster_start, cluster_prims, group_cluster, group_free,
                                        margin, spheres)
            out[n], found = classify_configuration(
                link_T, centres, prim_T, posed, prim_link, prim_local, kind, param, inner_kind, inner, exact, radius,
                okind, oparam, oinner_kind, oinner, oexact, obstacle_T,
                world_prim, world_start, pair_obstacle, pair_sphere, self_index, self_reach2, group_start, group_free,
                margin, record, rows, points)
            if voxels is not None and out[n] != HIT:
                states, coarse, geometry, unknown_prims, voxel_prims = voxels
                vkind, vparam, vexact, voxel_T = voxel_box
                out[n], found = classify_voxels(
                    centres, prim_T, posed, prim_link, prim_local, link_T, kind, param, inner_kind, inner, exact,
                    radius, voxel_prims, unknown_prims, states, coarse, geometry,
                    vkind, vparam, vkind, vparam, vexact, voxel_T, margin, out[n], record, found, points)
            if out[n] == UNDECIDED:
                rows = found
        record_start[n + 1] = rows
        if stop_at_first and out[n] != FREE:
            return n + 1
    return Q.shape[0]


@kernel
def undecided_pairs(q, kinematics, robot, obstacles, world, self_pairs, margin, capacity):
    """Status, undecided pair rows of configuration ``q`` (only these go to the exact checker)
    and their number, which exceeds the rows returned when more than ``capacity`` rows of
    voxel pairs would be needed (call again with a larger capacity). Arguments as for
    :func:`classify_batch`."""
    out, record, record_start = _record_of_one(world, self_pairs, capacity)
    classify_batch(q.reshape(1, -1), kinematics, robot, obstacles, world, self_pairs, margin, False, out, record,
                   record_start)
    return out[0], record[:min(record_start[1], record.shape[0])].copy(), record_start[1]


@kernel
def undecided_pairs_in_grid(q, kinematics, robot, obstacles, world, self_pairs, voxels, margin, capacity):
    """:func:`undecided_pairs` in a world with a voxel grid (see :func:`classify_batch_in_grid`)."""
    out, record, record_start = _record_of_one(world, self_pairs, capacity)
    classify_batch_in_grid(q.reshape(1, -1), kinematics, robot, obstacles, world, self_pairs, voxels, margin, False,
                           out, record, record_start)
    return out[0], record[:min(record_start[1], record.shape[0])].copy(), record_start[1]


@kernel
def _record_of_one(world, self_pairs, capacity):
    return (np.empty(1, dtype=np.int64), np.empty((self_pairs[0].shape[0] + world[2].shape[0] + capacity + 1, 3),
                                                  dtype=np.int64), np.empty(2, dtype=np.int64))


@kernel
def self_pair_contacts(Q, kinematics, robot, self_pairs, margin, counts):
    """For sampling the allowed-collision matrix: per self pair, count the configurations in
    which it is not proven free (``counts[s, 0]``) and those in which it is proven in contact
    (``counts[s, 1]``)."""
    base, parent, origin, axis, joint_type, source, multiplier, offset = kinematics
    prim_link, prim_local, kind, param, inner_kind, inner, exact, _, points = robot
    self_index, self_reach2 = self_pairs[0], self_pairs[1]
    _, link_T, prim_T, centres, posed, _ = _scratch(parent, prim_link.shape[0], 0, 0)
    for n in range(Q.shape[0]):
        fk_links_into(Q, n, base, parent, origin, axis, joint_type, source, multiplier, offset, link_T)
        _pose_centres(prim_link, prim_local, link_T, centres, posed)
        for s in range(self_index.shape[0]):
            a, b = self_index[s, 0], self_index[s, 1]
            if not _close(centres, a, centres[0, b], centres[1, b], centres[2, b], self_reach2[s]):
                continue
            result = _self_pair(a, b, prim_link, prim_local, link_T, prim_T, posed, kind, param, inner_kind, inner,
                                exact, margin, points)
            if result != FREE:
                counts[s, 0] += 1
            if result == HIT:
                counts[s, 1] += 1
