"""Shortcutting: free under the independent python-fcl reference, never longer than its input,
the same end points bit for bit, deterministic; the segments it records as checked are free
lines; lazily accepted lines that turn out blocked are repaired by the reruns; the compiled
helpers make the points of ``space.line`` bit for bit."""

from itertools import pairwise

import numpy as np
import pytest

from workbench.bench.planners import random_boxes
from workbench.model.robot import Robot
from workbench.planning.local_planner import bisection_order
from workbench.planning.planners import RDTConnect
from workbench.planning.problem import Problem, Termination, path_length
from workbench.planning.shortcut import (
    VERIFY_LEDGER,
    CheckedSegments,
    LineChecks,
    ShortcutOptions,
    _bisection_prefix,
    _line_points,
    _probe_batch,
    _single_line_points,
    shortcut_path,
)
from workbench.planning.solve import _path_is_valid, solve

from .worlds import CheckedWorld


@pytest.fixture(scope="module")
def boxes() -> CheckedWorld:
    return CheckedWorld(Robot.load("kr16"), random_boxes(10, np.random.default_rng(3)))


def _problems(world: CheckedWorld, count: int) -> list[Problem]:
    rng = np.random.default_rng(11)
    problems = []
    while len(problems) < count:
        q = rng.uniform(world.space.lower, world.space.upper, (2, world.space.dof))
        if world.checker.is_valid_batch(q).all() and not world.local_planner.check_motion(q[0], q[1]):
            problems.append(Problem(q[0], q[1], seed=len(problems)))
    return problems


@pytest.fixture(scope="module")
def raw_paths(boxes) -> list[tuple[Problem, np.ndarray]]:
    found = []
    for problem in _problems(boxes, 8):
        result = RDTConnect(boxes.space, boxes.checker).solve(problem, Termination.time(5.0))
        if result.solved:
            found.append((problem, result.path))
    assert len(found) >= 6
    return found


def _assert_recorded_segments_free(world: CheckedWorld, path: np.ndarray, checked: CheckedSegments) -> None:
    """Every segment is recorded, and every point space.line makes on it is free under python-fcl."""
    for a, b in pairwise(path):
        assert (a, b) in checked
        assert world.reference.is_valid_batch(world.space.line(a, b)).all()


@pytest.mark.parametrize("options", [ShortcutOptions(), ShortcutOptions(accept_spacing=10**6, short_line=0),
                                     ShortcutOptions(reruns=0)], ids=["default", "accept-after-probe", "exact"])
def test_shortcut_paths_are_free_under_the_reference_and_never_longer(boxes, raw_paths, options):
    shorter = 0
    for _, raw in raw_paths:
        checked = CheckedSegments()
        short = shortcut_path(raw, boxes.local_planner, Termination.never(), options, checked)
        boxes.assert_free(short, raw[0], raw[-1])
        assert np.array_equal(short[0], raw[0]) and np.array_equal(short[-1], raw[-1])
        assert path_length(boxes.space, short) <= path_length(boxes.space, raw) + 1e-9
        shorter += path_length(boxes.space, short) < 0.9 * path_length(boxes.space, raw)
        if not np.array_equal(short, raw):
            _assert_recorded_segments_free(boxes, short, checked)
    assert shorter >= len(raw_paths) // 2


def test_lines_accepted_lazily_and_found_blocked_are_repaired(boxes, raw_paths):
    """Accepting after the probe alone lets blocked lines in; the final check finds them, the
    passes run again without them, and the result is free and still shorter than the input."""
    reruns = 0
    original = LineChecks.block

    def counting_block(self, key):
        nonlocal reruns
        reruns += 1
        original(self, key)

    LineChecks.block = counting_block
    try:
        for _, raw in raw_paths:
            short = shortcut_path(raw, boxes.local_planner, Termination.never(),
                                  ShortcutOptions(accept_spacing=10**6, short_line=0, reruns=8))
            boxes.assert_free(short, raw[0], raw[-1])
            assert path_length(boxes.space, short) < path_length(boxes.space, raw)
    finally:
        LineChecks.block = original
    assert reruns > 0


def test_shortcut_is_deterministic(boxes, raw_paths):
    for _, raw in raw_paths[:3]:
        runs = [shortcut_path(raw, boxes.local_planner, Termination.never()) for _ in range(2)]
        np.testing.assert_array_equal(runs[0], runs[1])


def test_a_fired_termination_returns_the_input_without_checks(boxes, raw_paths):
    raw = raw_paths[0][1]
    checks = boxes.checker.counter.configurations
    same = shortcut_path(raw, boxes.local_planner, Termination.time(0.0))
    assert np.array_equal(same, raw) and boxes.checker.counter.configurations == checks


def test_a_path_no_line_can_shorten_is_returned_unchecked(boxes):
    q = boxes.space.lower + 0.25 * (boxes.space.upper - boxes.space.lower)
    monotone = np.array([q, q + 0.1, q + 0.3])      # every joint moves one way: an L1 shortest path
    checks = boxes.checker.counter.configurations
    assert np.array_equal(shortcut_path(monotone, boxes.local_planner, Termination.never()), monotone)
    assert boxes.checker.counter.configurations == checks


def test_revalidation_skips_recorded_segments_and_agrees_with_a_full_one(boxes, raw_paths):
    for problem, raw in raw_paths:
        checked = CheckedSegments()
        short = shortcut_path(raw, boxes.local_planner, Termination.never(), None, checked)
        assert _path_is_valid(problem, boxes.local_planner, short, checked) == \
            _path_is_valid(problem, boxes.local_planner, short)


def test_a_shortcut_path_records_its_start_and_is_revalidated_without_a_check(boxes, raw_paths):
    """The final batch checks the start too and records it as the segment (start, start),
    whose space.line is the start alone; the re-validation then has nothing left to check."""
    assert np.array_equal(boxes.space.line(raw_paths[0][1][0], raw_paths[0][1][0]), raw_paths[0][1][:1])
    for problem, raw in raw_paths:
        checked = CheckedSegments()
        short = shortcut_path(raw, boxes.local_planner, Termination.never(), None, checked)
        assert not np.array_equal(short, raw)
        assert (short[0], short[0]) in checked
        checks = boxes.checker.counter.configurations
        assert _path_is_valid(problem, boxes.local_planner, short, checked)
        assert boxes.checker.counter.configurations == checks


def test_a_colliding_start_is_not_recorded_and_fails_the_revalidation(boxes, raw_paths):
    problem, raw = raw_paths[0]
    rng = np.random.default_rng(2)
    while True:
        q = rng.uniform(boxes.space.lower, boxes.space.upper)
        if not boxes.checker.is_valid(q):
            break
    path = np.concatenate([q[None, :], raw])        # a detour through a colliding start
    checked = CheckedSegments()
    checked.add(q, raw[0])                          # taken as free on entry: only the start is checked
    short = shortcut_path(path, boxes.local_planner, Termination.never(), None, checked)
    assert (q, q) not in checked
    assert not _path_is_valid(Problem(q, problem.goal), boxes.local_planner, short, checked)


def test_revalidation_with_checked_segments_still_finds_a_collision(boxes, raw_paths):
    """A segment not recorded as checked is re-checked: a blocked one fails the path."""
    problem, raw = raw_paths[0]
    blocked = np.array([problem.start, problem.goal])   # the straight line is blocked (see _problems)
    checked = CheckedSegments()
    checked.add(raw[0], raw[1])
    assert not _path_is_valid(problem, boxes.local_planner, blocked, checked)


def test_solve_returns_free_paths_no_longer_than_the_planners(boxes):
    for problem in _problems(boxes, 4):
        result = solve(boxes.space, boxes.checker, problem, "rdt-connect", time_limit=5.0)
        assert result.solved
        boxes.assert_path_free(result, problem)
        assert result.path_length <= result.details["raw_path_length"] + 1e-9


@pytest.mark.parametrize("bad", [{"corner_fractions": (0.75,)}, {"corner_fractions": (0.0,)},
                                 {"hop_candidates": 0}, {"probe_points": 0}, {"reruns": -1}])
def test_bad_options_are_refused_by_name(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        ShortcutOptions(**bad)


# ---------------------------------------------------------------------- compiled helpers
def test_bisection_prefix_is_the_local_planners_bisection_order():
    out = np.empty(1024, dtype=np.int64)
    for n in range(1, 400):
        assert _bisection_prefix(n, n, out) == n
        np.testing.assert_array_equal(out[:n], bisection_order(n))
        made = _bisection_prefix(n, 5, out)
        np.testing.assert_array_equal(out[:made], bisection_order(n)[:5])


def test_probe_and_line_points_are_the_points_of_space_line_bit_for_bit(boxes):
    rng = np.random.default_rng(5)
    space = boxes.space
    a = rng.uniform(space.lower, space.upper, (12, space.dof))
    b = rng.uniform(space.lower, space.upper, (12, space.dof))
    steps, probes, probe_owner = _probe_batch(a, b, space.unit_weights, space.resolution, 3)
    begin = np.full(12, 2)
    points, owner = _line_points(a, b, np.stack([steps, begin, np.minimum(steps, 40), np.ones(12, dtype=np.int64)], axis=1))
    for k in range(12):
        assert steps[k] == space.steps(a[k], b[k])
        line = space.line(a[k], b[k])
        order = bisection_order(len(line))
        np.testing.assert_array_equal(probes[probe_owner == k], line[order[1:4]])
        expected = line[np.concatenate([order[2:min(len(line), 40)], order[:1]])]
        np.testing.assert_array_equal(points[owner == k], expected)
        for begin, stop, with_end in ((2, min(steps[k], 40), True), (1, steps[k], False), (5, 3, True)):
            one = _single_line_points(a[k], b[k], int(steps[k]), begin, int(stop), with_end)
            many, _ = _line_points(a[k:k + 1], b[k:k + 1], np.array([[steps[k], begin, stop, with_end]]))
            np.testing.assert_array_equal(one, many)


def test_final_verification_on_certified_lines_agrees_with_every_point_under_the_reference(boxes):
    """The final check of a shortened path's lines goes to the clearance-certified line check
    while it pays; on free and blocked lines, partly checked or not, it gives the answer of
    python-fcl on every point, as the batch route does."""
    rng = np.random.default_rng(17)
    space, checker = boxes.space, boxes.checker
    a = rng.uniform(space.lower, space.upper, (30, space.dof))
    b = a + rng.uniform(-0.4, 0.4, a.shape)
    b = np.clip(b, space.lower, space.upper)
    valid = boxes.reference.is_valid_batch(a)
    a, b = a[valid], b[valid]
    expected = np.array([boxes.reference.is_valid_batch(space.line(p, q)).all() for p, q in zip(a, b, strict=True)])
    assert expected.any() and not expected.all()
    ledgers, saved = checker._line_ledgers, dict(checker._line_ledgers)
    answers = {}
    try:
        for route, counts in (("certified", [0, 0]), ("batch", [10**6, 10**6])):
            ledgers[VERIFY_LEDGER] = list(counts)     # (10**6, 10**6): the rule says it does not pay
            lines = LineChecks(space, checker)
            made = [lines.line(p, q) for p, q in zip(a, b, strict=True)]
            lines.accept(made[::2], spacing=3, short=0)           # some partly checked first
            answers[route] = lines.verify(made)
            assert (ledgers[VERIFY_LEDGER][1] > counts[1]) == (route == "certified")
    finally:
        ledgers.clear()
        ledgers.update(saved)
    np.testing.assert_array_equal(answers["certified"], expected)
    np.testing.assert_array_equal(answers["batch"], expected)
