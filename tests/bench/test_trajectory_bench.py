"""The instruments of ``workbench bench trajectory``: the 1 kHz violation count finds samples
beyond limits that were tightened after the timing (and none otherwise), and TOPP-RA's
reference duration is the trajectory's within the target (5 %)."""

from __future__ import annotations

import dataclasses

import pytest

from workbench.bench.trajectory import _plan, format_report, toppra_reference, violations
from workbench.trajectory.parameterize import parameterize_plan
from workbench.trajectory.settings import TrajectorySettings


@pytest.fixture(scope="module")
def trajectory():
    world, result = _plan("kr16_cell_block", 0)
    return parameterize_plan(result, world, TrajectorySettings())


def test_a_timed_trajectory_has_no_violations(trajectory):
    counted = violations(trajectory)
    assert counted["velocity"] == counted["acceleration"] == 0
    assert counted["samples"] == pytest.approx(trajectory.duration * 1000, abs=2)


def test_limits_tightened_after_the_timing_are_found_violated(trajectory):
    limits = trajectory.limits
    tighter = dataclasses.replace(limits, velocity=0.9 * limits.velocity, acceleration=0.9 * limits.acceleration)
    counted = violations(dataclasses.replace(trajectory, limits=tighter))
    assert counted["velocity"] > 0 and counted["acceleration"] > 0


def test_the_reference_is_toppras_optimum_within_five_percent(trajectory):
    reference = toppra_reference(trajectory)
    assert reference <= trajectory.duration <= 1.05 * reference


def test_the_report_reads(trajectory):
    case = {"case": "c", "dof": 6, "moving": 6, "waypoints": 20, "corners": 18, "blends": 18, "blend_checks": 99,
            "median_ms": 5.0, "min_ms": 4.0, "max_ms": 9.0, "median_cpu_ms": 5.0, "sample_100hz_ms": 1.0,
            "samples": 300, "duration_s": 3.0, "toppra_optimal_s": 2.9, "over_optimal": 3.0 / 2.9 - 1}
    row = {"scene": "s", "mode": "toppra", "waypoints": 5, "stops": 2, "duration_s": 1.0, "over_optimal": 0.01,
           "samples": 1001, "velocity": 0, "acceleration": 0, "in_collision": 0}
    text = format_report({"runs": 3, "seed": 0, "numba_threads": "1", "load_average": 0.5, "cases": [case],
                          "scenes": [row]})
    assert "parameterisation 5.0 ms median" in text and "+3.45 %" in text and "total limit violations 0" in text
