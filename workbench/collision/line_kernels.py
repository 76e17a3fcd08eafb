"""Compiled line checks with certified clearance: one call checks whole straight lines in C.

A line a -> b of ``n`` steps is checked at its points a + (i / n)(b - a), i = 1..n, as
:meth:`ConfigurationSpace.line` makes them. At every point found free, a lower bound on how
many steps every pair stays apart is computed: the distance of each robot shape's covering
spheres (:func:`workbench.collision.robot_layout.cover_spheres`) to each padded obstacle
(boxes and cylinders: from the sphere's centre to the solid) and of each self pair's, and for
a pair that still looks close the filters' own test of the two primitives (not for mesh
hulls); less the margin, divided by the most one step can move that pair
(:func:`workbench.model.kinematics.link_reach`; a joint on both chains of a self pair moves
it rigidly and does not count). The points that many steps away are free without being
checked: clearance-certified motion checking (Schwarzer, Saha & Latombe, "Exact collision
checking of robot paths", WAFR 2002; IEEE T-RO 2005), used here only to skip points of the
fixed resolution, so the answer is the same as checking every point (docs/algorithms.md,
"Lines with certified clearance"). As in a batch, a self-pair group whose joints have the
values of the point checked before keeps what it proved there: the joints a line leaves
alone (a humanoid's hands on a line of its arm) are tested once per call.

Two orders: ``sweep`` from the start (the first invalid point), or the end point, then
breadth-first bisection of what is not yet certified (a collision in the middle of a line is
found sooner). Points the filters leave undecided are returned as *pending* for the exact
checker; a sweep stops at the first proven collision, so its pending points all lie before it.
"""

from __future__ import annotations

import math

import numpy as np

from workbench.collision.kernels import (
    BOX,
    CYLINDER_BOUND,
    FREE,
    HIT,
    HULL,
    INSCRIBED,
    _ensure_pose,
    _keep_unmoved_groups,
    _point_convex_distance,
    _pose_centres,
    _prove_separated_groups,
    _scratch,
    classify_configuration,
    pair_bounds,
)
from workbench.compiled import kernel
from workbench.model.kinematics import fk_links_into


@kernel(inline=True, allocates=False)
def _separation(kind, param, T, a, okind, oparam, oT, o, threshold):
    """A lower bound on the distance of primitives a and o (posed in T and oT) that is exact
    or nearly so: the filters' own test, searching only until it exceeds ``threshold``."""
    return pair_bounds(kind[a], param, T, a, okind[o], oparam, oT, o, threshold)[0]


@kernel(inline=True, allocates=False)
def _world_pair_steps(g, w, best, robot, obstacles, world, link_T, prim_T, posed, centres, link_step, cover_start,
                      cover, world_reach, margin):
    """``best`` lowered to the steps world primitive g and its obstacle pair w stay apart,
    if fewer: bounding spheres, then the cover spheres, then (unless g is a mesh hull) the
    filters' own test of the two primitives."""
    prim_link, prim_local, kind, param, _, _, _, radius, _ = robot
    okind, oparam, _, _, _, _, obstacle_T = obstacles
    world_prim, _, pair_obstacle, pair_sphere = world
    a = world_prim[g]
    step = link_step[prim_link[a]]
    if step <= 0.0:
        return best
    dx, dy, dz = centres[0, a] - pair_sphere[0, w], centres[1, a] - pair_sphere[1, w], centres[2, a] - pair_sphere[2, w]
    # the two bounding spheres' distance - margin, world_reach[w] - (r_a + r_o + margin), is
    # below best * step only if the squared centre distance is below limit^2
    limit = world_reach[w] + best * step
    if limit < 0.0 or dx * dx + dy * dy + dz * dz >= limit * limit:
        return best
    o = pair_obstacle[w]
    solid = okind[o] == BOX or okind[o] == CYLINDER_BOUND
    other = world_reach[w] - radius[a] - margin     # the obstacle's radius
    d = math.inf                  # the spheres covering a's shape, each never below the first bound
    for c in range(cover_start[a], cover_start[a + 1]):
        cx, cy, cz = cover[0, c], cover[1, c], cover[2, c]
        if solid:
            e = _point_convex_distance(cx, cy, cz, obstacle_T, o, oparam, o, okind[o] == CYLINDER_BOUND)
        else:
            ex, ey, ez = cx - pair_sphere[0, w], cy - pair_sphere[1, w], cz - pair_sphere[2, w]
            e = math.sqrt(ex * ex + ey * ey + ez * ez) - other
        d = min(d, e - cover[3, c] - margin)
    if d < best * step and kind[a] != HULL:
        _ensure_pose(a, prim_link, prim_local, link_T, prim_T, posed)
        d = max(d, _separation(kind, param, prim_T, a, okind, oparam, obstacle_T, o, best * step + margin) - margin)
    return min(best, d / step)


@kernel(inline=True, allocates=False)
def _self_pair_steps(s, best, robot, self_pairs, link_T, prim_T, posed, centres, pair_step, cover_start, cover,
                     self_reach, margin):
    """``best`` lowered to the steps self pair s stays apart, if fewer (as for world pairs)."""
    prim_link, prim_local, kind, param, inner_kind, _, _, _, _ = robot
    self_index = self_pairs[0]
    a, b = self_index[s, 0], self_index[s, 1]
    if pair_step[s] <= 0.0 or inner_kind[a] == INSCRIBED or inner_kind[b] == INSCRIBED:
        return best
    dx, dy, dz = centres[0, a] - centres[0, b], centres[1, a] - centres[1, b], centres[2, a] - centres[2, b]
    limit = self_reach[s] + best * pair_step[s]
    if limit < 0.0 or dx * dx + dy * dy + dz * dz >= limit * limit:
        return best
    d = math.inf
    for c in range(cover_start[a], cover_start[a + 1]):
        for e in range(cover_start[b], cover_start[b + 1]):
            ex, ey, ez = cover[0, c] - cover[0, e], cover[1, c] - cover[1, e], cover[2, c] - cover[2, e]
            d = min(d, math.sqrt(ex * ex + ey * ey + ez * ez) - cover[3, c] - cover[3, e] - margin)
    if d < best * pair_step[s] and kind[a] != HULL and kind[b] != HULL:
        _ensure_pose(a, prim_link, prim_local, link_T, prim_T, posed)
        _ensure_pose(b, prim_link, prim_local, link_T, prim_T, posed)
        d = max(d, _separation(kind, param, prim_T, a, kind, param, prim_T, b, best * pair_step[s] + margin) - margin)
    return min(best, d / pair_step[s])


@kernel(inline=True, allocates=False)
def _certified_steps(robot, obstacles, world, self_pairs, link_T, prim_T, posed, centres, spheres, grouped, moves,
                     cover_start, cover, world_reach, self_reach, margin, enough, closest):
    """How many steps along the line every pair stays apart, at least: the minimum over the
    obstacle pairs and self pairs of (distance lower bound - margin) / (the most a step
    moves the pair), or ``enough`` if that is less (pairs apart by more are not refined).
    Each pair is bounded by its bounding spheres, then by the spheres covering its shapes,
    then (unless one is a mesh hull) by the filters' own test of the two primitives. Stops
    as soon as it is below 1 (nothing certified). Witness-only spheres (inside a mesh whose
    hull is tested) are left out.

    ``closest`` (kind, index, index) holds the pair that set the minimum at the point checked
    before, and is updated: bounded first, it is usually the closest again, and every pair
    after it whose bounding spheres are farther apart than its bound is passed over without
    refinement (the minimum is the same, only reached sooner)."""
    world_prim, world_start, _, _ = world
    group_start, group_cluster = self_pairs[2], self_pairs[4]
    link_step, pair_step, group_step, _, _ = moves
    best = enough
    if closest[0] == 1:
        best = _world_pair_steps(closest[1], closest[2], best, robot, obstacles, world, link_T, prim_T, posed, centres,
                                 link_step, cover_start, cover, world_reach, margin)
    elif closest[0] == 2:
        best = _self_pair_steps(closest[1], best, robot, self_pairs, link_T, prim_T, posed, centres, pair_step,
                                cover_start, cover, self_reach, margin)
    if best < 1.0:
        return best
    for g in range(world_prim.shape[0]):
        for w in range(world_start[g], world_start[g + 1]):
            lower = _world_pair_steps(g, w, best, robot, obstacles, world, link_T, prim_T, posed, centres, link_step,
                                      cover_start, cover, world_reach, margin)
            if lower < best:
                best = lower
                closest[0], closest[1], closest[2] = 1, g, w
                if best < 1.0:
                    return best
    for g in range(group_start.shape[0] - 1):
        if group_step[g] <= 0.0:
            continue
        if grouped:
            ca, cb = group_cluster[g, 0], group_cluster[g, 1]
            if ca != cb:
                dx, dy, dz = spheres[0, ca] - spheres[0, cb], spheres[1, ca] - spheres[1, cb], \
                    spheres[2, ca] - spheres[2, cb]
                if math.sqrt(dx * dx + dy * dy + dz * dz) - spheres[3, ca] - spheres[3, cb] - margin \
                        >= best * group_step[g]:
                    continue
        for s in range(group_start[g], group_start[g + 1]):
            lower = _self_pair_steps(s, best, robot, self_pairs, link_T, prim_T, posed, centres, pair_step,
                                     cover_start, cover, self_reach, margin)
            if lower < best:
                best = lower
                closest[0], closest[1], closest[2] = 2, s, 0
                if best < 1.0:
                    return best
    return best


@kernel(inline=True, allocates=False)
def _pose_cover(cover_local, cover_link, link_T, cover):
    """World centres of the cover spheres (rows x, y, z, r of ``cover``)."""
    for c in range(cover_local.shape[0]):
        k = cover_link[c]
        x, y, z = cover_local[c, 0], cover_local[c, 1], cover_local[c, 2]
        cover[0, c] = link_T[k, 0, 0] * x + link_T[k, 0, 1] * y + link_T[k, 0, 2] * z + link_T[k, 0, 3]
        cover[1, c] = link_T[k, 1, 0] * x + link_T[k, 1, 1] * y + link_T[k, 1, 2] * z + link_T[k, 1, 3]
        cover[2, c] = link_T[k, 2, 0] * x + link_T[k, 2, 1] * y + link_T[k, 2, 2] * z + link_T[k, 2, 3]
        cover[3, c] = cover_local[c, 3]


@kernel(inline=True, allocates=False)
def _line_steps(A, B, k, n, link_reach, pair_reach, group_start, link_step, pair_step, group_step, moved, delta):
    """The most one step of line k (``n`` steps) moves a point of each link, each self pair's
    points relative to each other, and any pair of each self-pair group (over the joints the
    line moves only: a humanoid's lines often move 9 of its 43)."""
    count = 0
    for j in range(A.shape[1]):
        if B[k, j] != A[k, j]:
            moved[count], delta[count] = j, abs(B[k, j] - A[k, j]) / n
            count += 1
    for l in range(link_reach.shape[0]):
        total = 0.0
        for m in range(count):
            total += delta[m] * link_reach[l, moved[m]]
        link_step[l] = total
    for s in range(pair_reach.shape[0]):
        total = 0.0
        for m in range(count):
            total += delta[m] * pair_reach[s, moved[m]]
        pair_step[s] = total
    for g in range(group_start.shape[0] - 1):
        most = 0.0
        for s in range(group_start[g], group_start[g + 1]):
            most = max(most, pair_step[s])
        group_step[g] = most


@kernel
def check_lines(A, B, steps, reach, sweep, kinematics, robot, obstacles, world, self_pairs, margin):
    """Check the lines A[k] -> B[k] of ``steps[k]`` steps (see the module docstring).

    Returns (first, pending, pending_start, checked, decided): ``first[k]`` is the index
    (1..n) of a point of line k proven in collision (with ``sweep``: the first such point),
    or -1; the undecided points of line k are ``pending[pending_start[k]:pending_start[k +
    1]]`` (ascending for a sweep); ``checked`` counts the points classified, ``decided`` the
    points of the lines (of a sweep that met a collision: up to it). ``decided`` is -1 (and nothing is checked) when a line has a step count below 1 or a non-finite end
    point.
    """
    parent, prim_link = kinematics[1], robot[0]
    cluster_start, group_mask = self_pairs[5], self_pairs[3]
    scratch = _scratch(parent, prim_link.shape[0], cluster_start.shape[0] - 1, group_mask.shape[0])
    lines = A.shape[0]
    total, longest = 0, 1
    for k in range(lines):
        total += steps[k]
        longest = max(longest, steps[k])
        if steps[k] < 1 or not (np.isfinite(A[k]).all() and np.isfinite(B[k]).all()):
            return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64), 0, -1
    first = np.full(lines, -1, dtype=np.int64)
    pending = np.empty(total, dtype=np.int64)
    pending_start = np.zeros(lines + 1, dtype=np.int64)
    queue = np.empty((2 * longest + 2, 2), dtype=np.int64)
    row = np.empty((2, A.shape[1]))     # row 1: the next point, compared with row 0 (the one before)
    record = np.empty((0, 3), dtype=np.int64)
    link_reach, pair_reach, cover_start, cover_local = reach
    cover_link = np.empty(cover_local.shape[0], dtype=np.int64)
    for p in range(prim_link.shape[0]):
        for c in range(cover_start[p], cover_start[p + 1]):
            cover_link[c] = prim_link[p]
    moves = (np.empty(link_reach.shape[0]), np.empty(pair_reach.shape[0]), np.empty(group_mask.shape[0]),
             np.empty(A.shape[1], dtype=np.int64), np.empty(A.shape[1]))
    covers = (cover_start, cover_local, cover_link, np.empty((4, cover_local.shape[0])))
    reaches = (np.sqrt(world[3][3]), np.sqrt(self_pairs[1]))      # r_a + r_b + margin of every pair
    closest = np.zeros(3, dtype=np.int64)     # the pair that set the last bound (see _certified_steps)
    checked, decided = _walk(A, B, steps, link_reach, pair_reach, moves, covers, reaches, sweep, kinematics, robot,
                             obstacles, world, self_pairs, margin, first, pending, pending_start, queue, row, record,
                             scratch, closest)
    return first, pending, pending_start, checked, decided


@kernel(allocates=False)
def _walk(A, B, steps, link_reach, pair_reach, moves, covers, reaches, sweep, kinematics, robot, obstacles, world, self_pairs,
          margin, first, pending, pending_start, queue, row, record, scratch, closest):
    base, parent, origin, axis, joint_type, source, multiplier, offset = kinematics
    prim_link, prim_local, kind, param, inner_kind, inner, exact, radius, points = robot
    okind, oparam, oinner_kind, oinner, oexact, _, obstacle_T = obstacles
    world_prim, world_start, pair_obstacle, pair_sphere = world
    self_index, self_reach2, group_start, group_mask, group_cluster, cluster_start, cluster_prims = self_pairs
    spheres, link_T, prim_T, centres, posed, group_free = scratch
    link_step, pair_step, group_step, moved, delta = moves
    cover_start, cover_local, cover_link, cover = covers
    world_reach, self_reach = reaches
    grouped = group_mask.shape[0] > 1
    dof = A.shape[1]
    checked, held, decided = 0, 0, 0
    for k in range(A.shape[0]):
        n = steps[k]
        _line_steps(A, B, k, n, link_reach, pair_reach, group_start, link_step, pair_step, group_step, moved, delta)
        queue[0, 0], queue[0, 1] = 1, n
        head, tail, initial = 0, 1, not sweep        # bisection checks the end point first
        while head < tail:
            low, high = queue[head, 0], queue[head, 1]
            head += 1
            if sweep or initial or low == high:
                i = low if sweep else high
            else:
                i = (low + high) // 2
            initial = False
            fraction = i / n
            for j in range(dof):
                row[1, j] = A[k, j] + fraction * (B[k, j] - A[k, j])
            # a self-pair group whose joints have the values of the point checked before keeps
            # what it proved there (as in a batch): the joints a line leaves alone never change
            if checked > 0:
                _keep_unmoved_groups(row, 1, group_mask, group_free)
            for j in range(dof):
                row[0, j] = row[1, j]
            checked += 1
            fk_links_into(row, 0, base, parent, origin, axis, joint_type, source, multiplier, offset, link_T)
            _pose_centres(prim_link, prim_local, link_T, centres, posed)
            if grouped:
                _prove_separated_groups(centres, radius, cluster_start, cluster_prims, group_cluster, group_free,
                                        margin, spheres)
            status, _ = classify_configuration(
                link_T, centres, prim_T, posed, prim_link, prim_local, kind, param, inner_kind, inner, exact, radius,
                okind, oparam, oinner_kind, oinner, oexact, obstacle_T,
                world_prim, world_start, pair_obstacle, pair_sphere, self_index, self_reach2, group_start, group_free,
                margin, record, 0, points)
            if status == HIT:
                first[k] = i
                break
            near = 0
            if status == FREE:
                _pose_cover(cover_local, cover_link, link_T, cover)
                certified = _certified_steps(robot, obstacles, world, self_pairs, link_T, prim_T, posed, centres,
                                             spheres, grouped, moves, cover_start, cover, world_reach, self_reach,
                                             margin, max(i - low, high - i) + 1.0, closest)
                if certified > 1.0:     # the largest whole number of steps below it
                    near = n if certified > n else math.ceil(certified) - 1
            else:
                pending[held] = i
                held += 1
            # i - near .. i + near are free; what is left of low..high goes back to the queue
            if low <= i - near - 1:
                queue[tail, 0], queue[tail, 1] = low, i - near - 1
                tail += 1
            if i + near + 1 <= high:
                queue[tail, 0], queue[tail, 1] = i + near + 1, high
                tail += 1
            if tail + 2 > queue.shape[0]:            # reuse the consumed front of the queue
                for r in range(head, tail):
                    queue[r - head, 0], queue[r - head, 1] = queue[r, 0], queue[r, 1]
                tail -= head
                head = 0
        pending_start[k + 1] = held
        # the points of the line a sweep had to decide: up to its collision (a bisection
        # that meets one is credited with the whole line, as it may meet it anywhere)
        decided += first[k] if sweep and first[k] > 0 else n
    return checked, decided
