"""Path shortening: greedy hops to the farthest visible point, from both ends, then corner
cuts; lines are checked lazily and the result is verified whole.

The passes (deterministic, no random numbers; the hops are the greedy "farthest visible"
pruning, the cuts a form of the shortcuts of Geraerts & Overmars 2007, "Creating
high-quality paths for motion planning"):

1. **Hops forward.** From the start, jump to the farthest point of the path (densified at the
   resolution) that a straight line reaches; repeat from there. Under the weighted L1 metric
   the gain of a shortcut from a fixed point never decreases as its far end moves on along
   the path (triangle inequality), so the farthest visible point is the best one.
2. **Hops backward**, the same from the goal over the path of step 1: it moves the corners
   that step 1 left at points of the planner's path to better places.
3. **Corner cuts**, a few rounds: at every waypoint, lines from a point of the segment before
   to a point of the segment after (at 1/2, 1/4, 1/8 of each); the free one of largest gain
   replaces the corner.

Candidates are probed in one batch per hop or round (their midpoints, ``probe_points``). Checking is lazy, as in lazy PRM (Bohlin & Kavraki 2000): most
lines accepted are superseded by later ones, so a line is *accepted* once its points about
``accept_spacing`` resolutions apart are free (all of them for short lines), and only the
lines of the final path are checked whole. If one of them collides, it is marked blocked and
the passes run again; they are deterministic and every check is remembered, so a rerun checks
only what it has not seen. The last allowed rerun checks every line whole before accepting it.

Every segment of the returned path has been checked at the resolution, point for point as
:meth:`ConfigurationSpace.line` makes them, and is added to a :class:`CheckedSegments` (keyed
by the bits of its end points) so that a later re-validation can skip it. The final batch
checks the start too and records it as the segment (start, start), whose ``space.line`` is
the start alone: the re-validation of a shortened path then needs no checker call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from workbench.compiled import kernel, preparation_step
from workbench.planning.local_planner import CheckedSegments, LocalPlanner, certified_lines, segment_key
from workbench.planning.problem import Termination
from workbench.planning.space import ConfigurationSpace

# the final check of shortened paths is judged on its own for the certified line check: its
# lines run through the open space between a planner's trees, not out of their pockets
VERIFY_LEDGER = "shortcut"


@dataclass
class ShortcutOptions:
    """``hop_candidates``: points of the path tried as a hop's end, besides the waypoints;
    ``probe_points``: bisection points of every candidate checked in one batch (the midpoint
    first) before the best are checked further;
    ``corner_fractions``: where a corner cut leaves and rejoins the two segments, as fractions
    of each (at most 1/2, so that cuts at neighbouring corners never overlap);
    ``corner_rounds``: rounds of corner cuts at most (fewer once a round gains less than
    ``round_gain`` of the length); ``accept_spacing``: a line is accepted when its points
    about this many resolutions apart are free; ``short_line``: lines of at most this many
    points are checked whole before they are accepted; ``reruns``: how often the passes run
    again after a blocked final line; ``min_gain``: shortest improvement taken, metric units."""

    hop_candidates: int = 16
    probe_points: int = 1
    corner_fractions: tuple[float, ...] = (0.5, 0.25, 0.125)
    corner_rounds: int = 4
    accept_spacing: int = 3
    short_line: int = 16
    reruns: int = 4
    min_gain: float = 1e-6
    round_gain: float = 0.01

    def __post_init__(self):
        if not all(0.0 < f <= 0.5 for f in self.corner_fractions):
            raise ValueError(f"corner_fractions must lie in (0, 0.5] (cuts at neighbouring corners must not overlap), "
                             f"got {self.corner_fractions}")
        if min(self.hop_candidates, self.accept_spacing, self.probe_points) < 1 or min(self.short_line, self.corner_rounds,
                                                                    self.reruns) < 0:
            raise ValueError("hop_candidates, probe_points and accept_spacing must be at least 1; short_line, "
                             "corner_rounds and reruns must not be negative")


def shortcut_path(path: np.ndarray, local_planner: LocalPlanner, termination: Termination,
                  options: ShortcutOptions | None = None, checked: CheckedSegments | None = None) -> np.ndarray:
    """A path with the same end points, never longer, every segment checked at the resolution.

    The passes stop when ``termination`` fires (what they have is verified all the same).
    Segments in ``checked`` on entry are taken as free; every segment of the result is added
    to it. Returns the input unchanged when nothing shorter was verified.
    """
    options = options if options is not None else ShortcutOptions()
    checked = checked if checked is not None else CheckedSegments()
    path = _without_repeats(np.array(path, dtype=float))
    space = local_planner.space
    if len(path) < 3 or termination:
        return path
    length = float(np.sum(space.distance(path[:-1], path[1:])))
    if length - space.distance(path[0], path[-1]) <= options.min_gain:
        return path                     # no line can be shorter than the path
    lines = LineChecks(space, local_planner.checker, checked)
    passes = _Passes(path, lines, options, termination)
    start = lines.line(path[0], path[0])     # space.line(a, a) is [a]: the start point itself
    restart = 0
    for attempt in range(options.reruns + 1):
        exact = attempt == options.reruns          # the last run checks every line it accepts whole
        short, origins = passes.run(0 if exact else restart, exact)
        final = [lines.line(a, b) for a, b in pairwise(short)]
        free = lines.verify([start, *final])       # the start too, in the same batch
        if not free[0]:
            return path                 # the start collides: the re-validation will say so
        free = free[1:]
        if free.all():
            if float(np.sum(space.distance(short[:-1], short[1:]))) > length:
                return path
            checked.add(path[0], path[0])
            for a, b in pairwise(short):
                checked.add(a, b)
            return short
        blocked = [origins[k] for k in np.flatnonzero(~free)]
        if termination or None in blocked:
            return path                 # out of time, or a piece of an input segment collides
        for key in blocked:
            lines.block(key)
        restart = min(passes.accepted_in[key] for key in blocked)
    return path


# ---------------------------------------------------------------------- compiled geometry
# The passes handle a few dozen candidate lines at a time; one compiled call per hop or round
# replaces some fifty small numpy calls. Points are made with the arithmetic of
# ConfigurationSpace.line, a + (i / n) * (b - a), so they equal its points bit for bit.

@kernel
def _steps(a, b, weights, resolution):
    distance = 0.0
    for j in range(a.shape[0]):
        distance += abs(a[j] - b[j]) * weights[j]
    return max(1, math.ceil(distance / resolution - 1e-9))


@kernel
def _probe_batch(a, b, weights, resolution, count):
    """Step counts of the lines a[k] -> b[k] and their probe points: the ``count`` entries of
    their bisection order after the end point (the midpoint first); with the line each point
    belongs to."""
    lines, dof = a.shape
    steps = np.empty(lines, dtype=np.int64)
    total = 0
    for k in range(lines):
        steps[k] = _steps(a[k], b[k], weights, resolution)
        total += min(steps[k], count + 1) - 1
    points = np.empty((total, dof))
    owner = np.empty(total, dtype=np.int64)
    order = np.empty(count + 1, dtype=np.int64)
    row = 0
    for k in range(lines):
        n = steps[k]
        made = _bisection_prefix(n, count + 1, order)
        for slot in range(1, made):
            fraction = (order[slot] + 1) / n
            for j in range(dof):
                points[row, j] = a[k, j] + fraction * (b[k, j] - a[k, j])
            owner[row] = k
            row += 1
    return steps, points, owner


@kernel
def _dense_point(path, ends, steps, index, out):
    """Point ``index`` of the densified path into ``out`` (a segment's last point is its end
    waypoint itself); returns its segment and the fraction of the segment it lies at."""
    segment = min(np.searchsorted(ends, index), len(ends) - 1)
    inner = index - (ends[segment] - steps[segment])
    if inner == steps[segment]:
        out[:] = path[segment + 1]
    else:
        fraction = inner / steps[segment]
        for j in range(path.shape[1]):
            out[j] = path[segment, j] + fraction * (path[segment + 1, j] - path[segment, j])
    return segment, inner / steps[segment]


@kernel
def _distance(a, b, weights):
    distance = 0.0
    for j in range(a.shape[0]):
        distance += abs(a[j] - b[j]) * weights[j]
    return distance


@kernel
def _dense_layout(path, weights, resolution):
    """Per segment of ``path``: its length, its steps at the resolution, the index of its end
    point in the densified path, and the length of the path before it."""
    count = path.shape[0] - 1
    lengths, before = np.empty(count), np.empty(count)
    steps, ends = np.empty(count, dtype=np.int64), np.empty(count, dtype=np.int64)
    total, index = 0.0, 0
    for s in range(count):
        lengths[s] = _distance(path[s], path[s + 1], weights)
        steps[s] = max(1, math.ceil(lengths[s] / resolution - 1e-9))
        before[s] = total
        total += lengths[s]
        index += steps[s]
        ends[s] = index
    return lengths, steps, ends, before


@kernel
def _hop_candidates(path, ends, steps, before, lengths, here, here_along, own, count, min_gain, weights):
    """Candidate ends of a hop from point ``here`` (on segment ``own``, which it leaves): the
    later waypoints and ``count`` points spread over the rest of the path, farthest first,
    those whose shortcut would gain more than ``min_gain``; their indices and points."""
    last, first = ends[-1], ends[own] + 1
    marks = np.zeros(last + 1, dtype=np.bool_)
    for s in range(own + 1, len(ends)):
        marks[ends[s]] = True
    for c in range(count):
        marks[first + int((last - first) * (c / (count - 1) if count > 1 else 1.0))] = True
    indices = np.empty(last + 1, dtype=np.int64)
    points = np.empty((last + 1, path.shape[1]))
    kept = 0
    for index in range(last, first - 1, -1):
        if not marks[index]:
            continue
        segment, fraction = _dense_point(path, ends, steps, index, points[kept])
        gain = before[segment] + fraction * lengths[segment] - here_along - _distance(here, points[kept], weights)
        if gain > min_gain:
            indices[kept] = index
            kept += 1
    return indices[:kept], points[:kept]


@kernel
def _corner_candidates(path, ends, steps, before, lengths, fractions, min_gain, weights):
    """Corner cuts at every inner waypoint w: from the point at fraction fa before w to the
    point at fraction fb after it, for every pair of fractions, those that gain more than
    ``min_gain``; grouped by corner, the largest gain first: corners, start and end points."""
    corners = path.shape[0] - 2
    most = corners * len(fractions) ** 2
    corner = np.empty(most, dtype=np.int64)
    gains = np.empty(most)
    starts = np.empty((most, path.shape[1]))
    finishes = np.empty((most, path.shape[1]))
    kept = 0
    for w in range(1, path.shape[0] - 1):
        here = ends[w - 1]
        for fa in fractions:
            u = here - math.floor(steps[w - 1] * fa)
            if u >= here:
                continue
            for fb in fractions:
                v = here + math.floor(steps[w] * fb)
                if v <= here:
                    continue
                su, au = _dense_point(path, ends, steps, u, starts[kept])
                sv, av = _dense_point(path, ends, steps, v, finishes[kept])
                gain = (before[sv] + av * lengths[sv]) - (before[su] + au * lengths[su]) \
                    - _distance(starts[kept], finishes[kept], weights)
                if gain > min_gain:
                    corner[kept], gains[kept] = w, gain
                    kept += 1
    order = np.argsort(corner[:kept] * (2.0 * gains[:kept].max() + 1.0 if kept else 1.0) - gains[:kept],
                       kind="mergesort")
    return corner[order], starts[order], finishes[order]


@kernel
def _bisection_prefix(n, stop, out):
    """The first ``stop`` entries of local_planner.bisection_order(n) into ``out`` (the same
    breadth-first bisection: the end point, then midpoints level by level)."""
    out[0] = n - 1
    count = 1
    lows = np.empty(2 * n + 1, dtype=np.int64)
    highs = np.empty(2 * n + 1, dtype=np.int64)
    lows[0], highs[0] = 0, n
    head, tail = 0, 1
    while head < tail and count < stop:
        low, high = lows[head], highs[head]
        head += 1
        middle = (low + high) // 2
        if middle == low or middle == high:
            continue
        out[count] = middle - 1
        count += 1
        lows[tail], highs[tail], lows[tail + 1], highs[tail + 1] = low, middle, middle, high
        tail += 2
    return count


@kernel(inline=True)
def _write_line(a, b, n, begin, stop, with_end, order, points, row):
    """The points of the line from a to b: ``order[begin:stop]`` of its bisection order over
    ``n`` steps, then ``order[0]`` (its end point) when ``with_end``, into ``points`` from
    ``row`` on; returns the row after the last written."""
    made = _bisection_prefix(n, max(stop, 1), order)
    first, last = max(begin, 1), min(stop, made)
    for i in range(first, last + (1 if with_end else 0)):
        fraction = (order[i if i < last else 0] + 1) / n
        for j in range(a.shape[0]):
            points[row, j] = a[j] + fraction * (b[j] - a[j])
        row += 1
    return row


@kernel
def _line_points(starts, ends, numbers):
    """For every line k, with ``steps, begin, stop, with_end = numbers[k]``: its points as
    :func:`_write_line` makes them, with the line each point belongs to."""
    steps, begin, stop, with_end = numbers[:, 0], numbers[:, 1], numbers[:, 2], numbers[:, 3] != 0
    lines, dof = starts.shape
    count = 0
    for k in range(lines):
        count += max(0, stop[k] - begin[k]) + (1 if with_end[k] else 0)
    points = np.empty((count, dof))
    owner = np.empty(count, dtype=np.int64)
    order = np.empty(steps.max() + 1 if lines else 1, dtype=np.int64)
    row = 0
    for k in range(lines):
        end = _write_line(starts[k], ends[k], steps[k], begin[k], stop[k], with_end[k], order, points, row)
        owner[row:end] = k
        row = end
    return points[:row], owner[:row]


@kernel
def _single_line_points(a, b, steps, begin, stop, with_end):
    """:func:`_line_points` for one line (the same points in the same order), without the
    arrays of many lines."""
    order = np.empty(steps + 1, dtype=np.int64)
    points = np.empty((max(0, stop - begin) + (1 if with_end else 0), a.shape[0]))
    row = _write_line(a, b, steps, begin, stop, with_end, order, points, 0)
    return points[:row]


@preparation_step("shortcut", order=50, serves="shortening paths")
def _prepare_shortcut() -> None:
    """Every kernel above, with the argument types the passes below give them."""
    path = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 0.0], [3.0, 0.5]])
    weights, resolution = np.ones(2), 0.1
    lengths, steps, ends, before = _dense_layout(path, weights, resolution)
    _hop_candidates(path, ends, steps, before, lengths, path[0], 0.0, 0, 4, 0.01, weights)
    _corner_candidates(path, ends, steps, before, lengths, np.array([0.5, 1.0]), 0.01, weights)
    _probe_batch(path[:2].copy(), path[2:].copy(), weights, resolution, 3)
    _line_points(path[:2].copy(), path[2:].copy(), np.array([[10, 1, 4, 1], [12, 1, 5, 0]], dtype=np.int64))
    _single_line_points(path[0], path[1], 10, 1, 4, True)


# ---------------------------------------------------------------------- checking lines
class _Line:
    """A straight line and how much of it is checked: the bisection order's ``order[1:done]``
    and, when ``end_done``, ``order[0]`` (the end point)."""

    __slots__ = ("a", "b", "done", "end_done", "exact_steps", "free", "steps")

    def __init__(self, a: np.ndarray, b: np.ndarray, steps: int, exact_steps: bool, done: int = 1):
        self.a, self.b = a, b
        self.steps, self.exact_steps = steps, exact_steps
        self.done, self.end_done, self.free = done, False, True


def _acceptance(line: _Line, spacing: int, short: int) -> int:
    """Bisection points after which a line is accepted: all for short lines, else those about
    ``spacing`` resolutions apart."""
    return line.steps if line.steps <= short else -(-line.steps // spacing) + 1


class LineChecks:
    """The lines tried while shortening, checked in bisection order in growing prefixes, many
    lines per checker call, and remembered by their end points.

    Candidates take their number of steps from one vectorised distance; a line checked whole
    takes it from :meth:`ConfigurationSpace.steps`, so its points are those of ``space.line``
    bit for bit (if the two counts ever differ, the line is checked again from the start).
    """

    def __init__(self, space: ConfigurationSpace, checker, known_free: CheckedSegments | None = None):
        self.space = space
        self.checker = checker
        self.known_free = known_free if known_free is not None else CheckedSegments()
        self.lines: dict[bytes, _Line] = {}

    def line(self, a: np.ndarray, b: np.ndarray) -> _Line:
        key = segment_key(a, b)
        line = self.lines.get(key)
        if line is None:
            line = self.lines[key] = _Line(a, b, self.space.steps(a, b), True)
            if key in self.known_free.keys:
                line.done, line.end_done = line.steps, True
        return line

    def block(self, key: bytes) -> None:
        self.lines[key].free = False

    def probe(self, a: np.ndarray, b: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
        """Which lines a[k] -> b[k] have the ``count`` first points of their bisection order
        after the end point free, in one checker call, and their step counts; nothing is
        remembered until :meth:`candidate`."""
        steps, points, owner = _probe_batch(a, b, self.space.unit_weights, self.space.resolution, count)
        free = np.ones(len(a), dtype=bool)
        if len(owner):
            free[owner[~self.checker.is_valid_batch(points)]] = False
        return free, steps

    def candidate(self, a: np.ndarray, b: np.ndarray, steps: int, probed: int) -> _Line:
        """The line a -> b after it passed :meth:`probe` with ``probed`` points and ``steps`` steps."""
        key = segment_key(a, b)
        line = self.lines.get(key)
        if line is None:
            line = self.lines[key] = _Line(a, b, steps, False, min(steps, probed + 1))
        return line

    def accept(self, lines: list[_Line], spacing: int, short: int) -> np.ndarray:
        return self.extend(lines, [_acceptance(line, spacing, short) for line in lines])

    def verify(self, lines: list[_Line]) -> np.ndarray:
        """Check every point of every line (at their exact step counts); whether each is free.

        While the checker's clearance-certified line check pays
        (:attr:`CollisionChecker.certified_lines_pay`), the lines not yet checked whole go to it
        in one call: it checks about a third of their points on the mesh Panda, and the
        points it skips are proven free, so the answer is that of checking every point."""
        self._exact_steps(lines)
        if certified_lines(self.checker, VERIFY_LEDGER):
            todo = [line for line in lines if line.free and (line.done < line.steps or not line.end_done)]
            if todo:
                first = self.checker.check_lines(np.array([line.a for line in todo]),
                                                 np.array([line.b for line in todo]),
                                                 np.array([line.steps for line in todo], dtype=np.int64),
                                                 ledger=VERIFY_LEDGER)
                for line, blocked in zip(todo, first >= 0, strict=True):
                    if blocked:
                        line.free = False
                    else:
                        line.done, line.end_done = line.steps, True
            return np.array([line.free for line in lines], dtype=bool)
        return self.extend(lines, [line.steps for line in lines], end=True)

    def _exact_steps(self, lines: list[_Line]) -> None:
        for line in lines:
            if not line.exact_steps:
                steps = self.space.steps(line.a, line.b)
                if steps != line.steps:
                    line.steps, line.done, line.end_done = steps, 1, False
                    line.free = True
                line.exact_steps = True

    def extend(self, lines: list[_Line], targets: list[int], end: bool = False) -> np.ndarray:
        """Check each free line's bisection points up to ``targets[k]`` (and the end point when
        ``end``) in one checker call; one line alone stops at its first collision."""
        todo, numbers = [], []
        for line, target in zip(lines, targets, strict=True):
            if line.free:
                stop, with_end = min(line.steps, target), end and not line.end_done
                if stop > line.done or with_end:
                    todo.append(line)
                    numbers.append((line.steps, line.done, stop, with_end))
        if len(todo) == 1:
            line = todo[0]
            points = _single_line_points(line.a, line.b, *numbers[0])
            if self.checker.first_invalid(points) >= 0:
                line.free = False
            else:
                line.done, line.end_done = max(line.done, numbers[0][2]), line.end_done or end
        elif todo:
            points, owner = _line_points(np.array([line.a for line in todo]), np.array([line.b for line in todo]),
                                         np.array(numbers, dtype=np.int64))
            blocked = set(owner[~self.checker.is_valid_batch(points)].tolist())
            for position, line in enumerate(todo):
                if position in blocked:
                    line.free = False
                else:
                    line.done, line.end_done = max(line.done, numbers[position][2]), line.end_done or end
        return np.array([line.free for line in lines], dtype=bool)


# ---------------------------------------------------------------------- the passes
class _Passes:
    """The passes over a path, and what each started from, so that a rerun starts again at the
    pass that accepted a line found blocked: pass 0 hops forward, pass 1 backward, passes 2..
    are rounds of corner cuts (until one gains less than ``round_gain`` of the length)."""

    def __init__(self, path: np.ndarray, lines: LineChecks, options: ShortcutOptions, termination: Termination):
        self.lines, self.options, self.termination = lines, options, termination
        self.starts: list[tuple[np.ndarray, list[bytes | None]]] = [(path, [None] * (len(path) - 1))]
        self.accepted_in: dict[bytes, int] = {}

    def run(self, restart: int, exact: bool) -> tuple[np.ndarray, list[bytes | None]]:
        """The passes from pass ``restart`` on: the shortened path and, per segment, the key of
        the accepted line it lies on (None: it lies on a segment of the input)."""
        del self.starts[restart + 1:]
        lines, options = self.lines, self.options
        path, origins = self.starts[restart]
        dense = None
        for number in range(restart, 2 + options.corner_rounds):
            if len(path) < 3 or self.termination:
                break
            if number == 0:
                result = _hops(path, origins, lines, options, self.termination, exact, backward=False)
            elif number == 1:
                reversed_path, reversed_origins = _hops(np.ascontiguousarray(path[::-1]), origins[::-1], lines,
                                                        options, self.termination, exact, backward=True)
                result = np.ascontiguousarray(reversed_path[::-1]), reversed_origins[::-1]
            else:
                dense = dense if dense is not None else _DensePath(lines.space, path)
                result = _corner_cuts(dense, origins, lines, options, exact)
                if result[0] is path:
                    break
            before = set(origins)
            self.accepted_in.update((key, number) for key in result[1] if key is not None and key not in before)
            path, origins = result
            if number >= 1:
                shorter = _DensePath(lines.space, path)
                small = dense is not None and dense.length - shorter.length < options.round_gain * dense.length
                dense = shorter
                if small:
                    break
            self.starts.append(result)
        return path, origins


class _DensePath:
    """A path densified at the resolution, its points made on demand: index 0 is the start,
    segment s holds the indices ``ends[s] - steps[s] + 1 .. ends[s]``, and ``ends[s]`` is
    waypoint s + 1 itself."""

    def __init__(self, space: ConfigurationSpace, path: np.ndarray):
        self.path = path
        self.lengths, self.steps, self.ends, self.before = _dense_layout(path, space.unit_weights, space.resolution)
        self.length = float(self.before[-1] + self.lengths[-1])

    def leaving(self, index: int) -> int:
        """The segment that leaves point ``index``."""
        return int(np.searchsorted(self.ends, index, side="right"))

    def along(self, index: int) -> float:
        segment = min(int(np.searchsorted(self.ends, index)), len(self.ends) - 1)
        inner = index - (self.ends[segment] - self.steps[segment])
        return float(self.before[segment] + inner / self.steps[segment] * self.lengths[segment])


def _accept(lines: LineChecks, candidates: list[_Line], options: ShortcutOptions, exact: bool) -> np.ndarray:
    if exact:
        return lines.verify(candidates)
    return lines.accept(candidates, options.accept_spacing, options.short_line)


def _hops(path, origins, lines: LineChecks, options: ShortcutOptions, termination: Termination, exact: bool,
          backward: bool):
    """Greedy hops to the farthest visible point (``backward``: ``path`` runs from the goal; the
    lines are checked in the forward direction, the one the result is validated in)."""
    space = lines.space
    dense = _DensePath(space, path)
    hops, hop_origins, i, here = [path[0]], [], 0, path[0]
    while True:
        own = dense.leaving(i)
        if own >= len(path) - 2 or termination:        # the rest of the path as it is
            hops.extend(path[own + 1:])
            hop_origins.extend(origins[own:])
            break
        candidates, ends = _hop_candidates(path, dense.ends, dense.steps, dense.before, dense.lengths, here,
                                           dense.along(i), own, options.hop_candidates, options.min_gain,
                                           space.unit_weights)
        start = here
        i, here, origin = int(dense.ends[own]), path[own + 1], origins[own]     # unless a hop is free
        if len(candidates):
            starts = np.repeat(start[None, :], len(ends), axis=0)
            a, b = (ends, starts) if backward else (starts, ends)
            free, steps = lines.probe(a, b, options.probe_points)
            for k in np.flatnonzero(free).tolist():        # the farthest first
                line = lines.candidate(a[k], b[k], int(steps[k]), options.probe_points)
                if _accept(lines, [line], options, exact)[0]:
                    i, here, origin = int(candidates[k]), ends[k], segment_key(a[k], b[k])
                    break
        hops.append(here)
        hop_origins.append(origin)
    return np.array(hops), hop_origins


def _corner_cuts(dense: _DensePath, origins, lines: LineChecks, options: ShortcutOptions, exact: bool):
    """One round of corner cuts; the new path (``dense.path`` itself if no cut was made) and
    its origins."""
    space, path = lines.space, dense.path
    corner, starts, ends = _corner_candidates(path, dense.ends, dense.steps, dense.before, dense.lengths,
                                              np.asarray(options.corner_fractions, dtype=float), options.min_gain,
                                              space.unit_weights)
    if not len(corner):
        return path, origins
    free, steps = lines.probe(starts, ends, options.probe_points)
    queues: dict[int, list[int]] = {}
    for k in np.flatnonzero(free).tolist():
        queues.setdefault(int(corner[k]), []).append(k)
    cuts: dict[int, _Line] = {}
    while queues:                # the best candidate of every corner still open, in one batch
        heads = {w: queue.pop(0) for w, queue in queues.items()}
        tried = [lines.candidate(starts[k], ends[k], int(steps[k]), options.probe_points) for k in heads.values()]
        for w, line, ok in zip(heads, tried, _accept(lines, tried, options, exact), strict=True):
            if ok:
                cuts[w] = line
        queues = {w: queue for w, queue in queues.items() if w not in cuts and queue}
    if not cuts:
        return path, origins
    points, new_origins = [path[0]], [origins[0]]
    for w in range(1, len(path) - 1):
        if w not in cuts:
            points.append(path[w])
            new_origins.append(origins[w])
            continue
        line = cuts[w]
        if w - 1 in cuts and np.array_equal(points[-1], line.a):   # two cuts meet mid-segment
            new_origins[-1] = segment_key(line.a, line.b)
        else:
            points.append(line.a)
            new_origins.append(segment_key(line.a, line.b))
        points.append(line.b)
        new_origins.append(origins[w])
    points.append(path[-1])
    return np.array(points), new_origins


def _without_repeats(path: np.ndarray) -> np.ndarray:
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(path[1:] != path[:-1], axis=1)
    return path[keep]
