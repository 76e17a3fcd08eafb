"""C-space analysis: diagonal, free ratio with its Wilson interval, connectivity
(docs/algorithms.md#c-space-analysis)."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from workbench.analysis.cspace import connectivity_report, diagonal_report, free_ratio, wilson_interval
from workbench.scenes.files import load_scene
from workbench.scenes.world import build_world

# A point-like robot moving in the unit square: prismatic x and y carrying a 5 cm sphere.
PLANAR_URDF = """<?xml version="1.0"?>
<robot name="planar_point">
  <link name="world"/>
  <link name="slider_x"/>
  <link name="slider_y">
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="x" type="prismatic">
    <parent link="world"/><child link="slider_x"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="y" type="prismatic">
    <parent link="slider_x"/><child link="slider_y"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""

# A wall across the whole square, x in [0.2, 0.6]. Padding (half the resolution of 1 cm) grows
# its half-width by 0.005 m, the sphere adds 0.05 m: the blocked band of x is 0.51 wide, so
# exactly 49 % of the square is free.
WALL = "{name: wall, shape: box, size: [0.4, 3.0, 1.0], position: [0.4, 0.5, 0.0]}"
TRUE_FREE = 1.0 - (0.4 + 2 * (0.005 + 0.05))


def planar_world(tmp_path, obstacles: str = ""):
    (tmp_path / "planar.urdf").write_text(PLANAR_URDF)
    (tmp_path / "scene.yaml").write_text(textwrap.dedent(f"""\
        version: 1
        name: planar
        robot: {{urdf: planar.urdf}}
        obstacles: [{obstacles}]
        start: {{x: 0.05, y: 0.5}}
        """))
    return build_world(load_scene(tmp_path / "scene.yaml"))


def test_wilson_interval_known_values():
    # no success in 10 trials: the upper end is z^2 / (n + z^2)
    low, high = wilson_interval(0, 10)
    assert low == 0.0 and high == pytest.approx(1.959964**2 / (10 + 1.959964**2), rel=1e-6)
    low, high = wilson_interval(50, 100)
    assert (low, high) == pytest.approx((0.403832, 0.596168), abs=1e-6)
    assert wilson_interval(100, 100)[1] == 1.0
    with pytest.raises(ValueError):
        wilson_interval(11, 10)


def test_diagonal_of_the_unit_square(tmp_path):
    report = diagonal_report(planar_world(tmp_path))
    # prismatic joints weigh 1: 1 m + 1 m = 200 units of 1 cm, one check per unit
    assert report.diagonal == pytest.approx(200.0)
    assert report.checks_to_cross == 200
    assert report.to_dict()["diagonal_m"] == pytest.approx(2.0)
    assert "200.0 units" in report.format_table()


def test_free_ratio_interval_contains_the_analytic_answer(tmp_path):
    world = planar_world(tmp_path, WALL)
    report = free_ratio(world, samples=20_000, seed=3)
    assert report.ci_low <= TRUE_FREE <= report.ci_high
    z = 1.959964
    expected_width = 2 * z * math.sqrt(TRUE_FREE * (1 - TRUE_FREE) / 20_000)
    assert report.ci_high - report.ci_low == pytest.approx(expected_width, rel=0.02)
    assert report.to_dict()["interval"] == "Wilson score"


def test_free_ratio_interval_covers_the_truth_about_95_percent_of_the_time(tmp_path):
    world = planar_world(tmp_path, WALL)
    reports = [free_ratio(world, samples=1000, seed=seed) for seed in range(100)]
    covered = [r.ci_low <= TRUE_FREE <= r.ci_high for r in reports]
    assert 0.88 <= np.mean(covered) <= 1.0


def test_free_ratio_is_reproducible_with_a_seed(tmp_path):
    world = planar_world(tmp_path, WALL)
    a, b = free_ratio(world, samples=3000, seed=7), free_ratio(world, samples=3000, seed=7)
    assert a.free == b.free
    assert free_ratio(world, samples=3000, seed=8).free != a.free
    assert free_ratio(world, samples=3000, seed=7, with_obstacles=False).ratio == 1.0


def test_free_ratio_over_a_joint_subset_keeps_the_others(tmp_path):
    world = planar_world(tmp_path, WALL)
    # only y moves, x stays at the start's 0.05, left of the wall: all free
    assert free_ratio(world, active=["y"], samples=500).ratio == 1.0
    # only x moves: the same 49 %
    report = free_ratio(world, active=["x"], samples=5000)
    assert report.ci_low <= TRUE_FREE <= report.ci_high and report.dof == 1


def test_connectivity_of_an_open_square_is_one_component(tmp_path):
    report = connectivity_report(planar_world(tmp_path), samples=300, seed=1)
    assert report.components == 1 and report.guards == 1 and report.connectors == 0
    assert report.discarded_share == pytest.approx(1 - 1 / report.free_samples)
    assert any(f.startswith("well-connected") for f in report.findings)


def test_connectivity_finds_a_wall_that_splits_the_square(tmp_path):
    report = connectivity_report(planar_world(tmp_path, WALL), samples=400, seed=1)
    assert report.components == 2
    assert any("disconnected" in f for f in report.findings)
    data = report.to_dict()
    assert data["lifetimes"]["alive"] == 2 and data["curve"][-1]["samples"] == 400
    again = connectivity_report(planar_world(tmp_path, WALL), samples=400, seed=1)
    assert again.curve == report.curve


def test_justin_free_ratios_resemble_the_study():
    """Study (Table 4.2): 43 DoF 0.744 %, 7 DoF (right arm) 88.1 %; hands make the full space
    mostly self-colliding."""
    world = build_world(load_scene("justin_empty"))
    arm = free_ratio(world, "right_arm", samples=4000, with_obstacles=False)
    everything = free_ratio(world, "all", samples=4000, with_obstacles=False)
    assert 0.8 < arm.ratio < 0.95
    assert everything.ratio < 0.08


def _synthetic(lives, samples=1000, discarded=10, free=100):
    from workbench.analysis.cspace import ConnectivityReport, interpret

    report = ConnectivityReport(robot="r", active_joints=["x"], samples=samples, free_samples=free,
                                guards=len(lives), connectors=0, discarded=discarded,
                                components=sum(life.merged_at is None for life in lives), seed=0, seconds=0.0,
                                curve=[], lives=lives)
    return interpret(report)


def test_interpretation_rules():
    from workbench.analysis.cspace import ComponentLife as Life

    # two large components, merges still happening late: narrow passages
    lives = [Life(0, None, 5), Life(10, None, 4), Life(20, 900, 1)]
    assert any("narrow passages" in f for f in _synthetic(lives))
    # two components, nothing merged in the second half: disconnected
    lives = [Life(0, None, 5), Life(10, None, 4), Life(20, 100, 1)]
    assert any("disconnected" in f for f in _synthetic(lives))
    # one survivor; many lone guards born throughout and joined at once: ragged boundary
    lives = [Life(0, None, 13)] + [Life(b, b + 10, 1) for b in range(50, 1000, 80)]
    findings = _synthetic(lives)
    assert any(f.startswith("well-connected") for f in findings) and any("ragged" in f for f in findings)
