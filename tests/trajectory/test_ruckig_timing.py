"""Ruckig along one line: the joints stay on the segment, rest to rest, within velocity,
acceleration and jerk limits; with unlimited jerk it is the closed-form time-optimal profile."""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.trajectory.ruckig_timing import segment_motion

START, END = np.array([0.0, 1.0, -0.5]), np.array([1.5, 0.2, 0.5])
VELOCITY, ACCELERATION, JERK = np.array([1.0, 2.0, 0.5]), np.array([2.0, 1.0, 4.0]), np.array([10.0, 5.0, 20.0])


def test_the_joints_stay_on_the_segment_within_every_limit():
    motion = segment_motion(START, END, VELOCITY, ACCELERATION, JERK)
    times = np.linspace(0.0, motion.duration, 5001)
    q, dq, ddq = motion.state(times)
    fraction = (q - START) / (END - START)
    np.testing.assert_allclose(fraction, fraction[:, :1] * np.ones(3), atol=1e-12)
    assert np.all(fraction >= -1e-12) and np.all(fraction <= 1 + 1e-12)
    assert np.max(np.abs(dq) / VELOCITY) <= 1 + 1e-9 and np.max(np.abs(ddq) / ACCELERATION) <= 1 + 1e-9
    assert np.max(np.abs(np.diff(ddq, axis=0)) / (JERK * np.diff(times)[:, None])) <= 1 + 1e-6
    np.testing.assert_array_equal(q[-1], END)
    np.testing.assert_allclose(dq[[0, -1]], 0.0, atol=1e-12)


def test_without_a_jerk_limit_it_is_the_trapezoid():
    # the tightest joint through the segment's direction: p' <= min v/|Δ|, p'' <= min a/|Δ|
    reach = np.abs(END - START)
    v, a = np.min(VELOCITY / reach), np.min(ACCELERATION / reach)
    expected = 1 / v + v / a if v * v / a < 1 else 2 * math.sqrt(1 / a)
    motion = segment_motion(START, END, VELOCITY, ACCELERATION, np.full(3, math.inf))
    assert motion.duration == pytest.approx(expected, rel=1e-9)


def test_joints_that_do_not_move_are_left_out_of_the_limits():
    end = START.copy()
    end[0] += 1.0
    motion = segment_motion(START, end, VELOCITY, ACCELERATION, np.full(3, math.inf))
    assert motion.duration == pytest.approx(1 / 1.0 + 1.0 / 2.0, rel=1e-9)
