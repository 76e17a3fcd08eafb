"""Work budgets of scans and explorations, derived from the numbers alone before anything is
allocated: every extreme of the hostile probes is refused naming the field and the limit."""

from __future__ import annotations

import resource

import pytest

from workbench.exploration.budgets import MAX_SCAN_POSES, MAX_VOXELS, BudgetError, check_voxels
from workbench.exploration.loop import ExploreOptions
from workbench.exploration.scan import scan_pose_count, scan_poses
from workbench.exploration.voxels import VoxelMap

LINE = {"from": [1.2, -1.0, 0.4], "to": [1.2, 1.0, 0.4]}


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


@pytest.mark.parametrize("trajectory, named", [
    ({"lines": [LINE], "poses_per_line": 30_000_000}, "max_scan_poses"),
    ({"lines": [LINE] * 20, "poses_per_line": MAX_SCAN_POSES}, "max_scan_poses"),
    ({"lines": [LINE], "poses_per_line": 1e10}, "poses_per_line"),
    ({"lines": [LINE], "poses_per_line": 0}, "poses_per_line"),
    ({"lines": [LINE], "poses_per_line": 1.5}, "poses_per_line"),
    ({"lines": [LINE], "poses_per_line": True}, "poses_per_line"),
    ({"lines": [{"from": [1.2, -1.0], "to": [1.2, 1.0]}], "poses_per_line": 5}, "lines[0].from"),
    ({"lines": [{"from": [1e300, 0, 0], "to": [1.2, 1.0, 0.4]}], "poses_per_line": 5}, "lines[0].from"),
    ({"lines": [], "poses_per_line": 5}, "lines"),
    ({"polyline": [[0, 0, 0], [1, 0, 0]], "spacing": 1e-309}, "spacing"),
    ({"polyline": [[0, 0, 0], [1000, 0, 0]], "spacing": 0.001}, "max_scan_poses"),
    ({"polyline": [[0, 0, 0], [1e300, 0, 0]]}, "polyline[1]"),
    ({"polyline": [[0, 0, 0]]}, "polyline"),
    ([1, 2, 3], "mapping"),
])
def test_a_trajectory_beyond_its_budget_or_malformed_is_refused(trajectory, named):
    before = peak_rss_mb()
    with pytest.raises(BudgetError, match=named.replace("[", r"\[").replace("]", r"\]")):
        scan_poses(trajectory)
    assert peak_rss_mb() - before < 100  # refused before anything was allocated


def test_a_server_may_set_a_lower_pose_limit():
    trajectory = {"lines": [LINE] * 3, "poses_per_line": 17}
    assert scan_pose_count(trajectory) == 51 and len(scan_poses(trajectory)) == 51
    with pytest.raises(BudgetError, match="max_scan_poses=50"):
        scan_pose_count(trajectory, max_poses=50)


def test_a_40_m_map_at_2_cm_is_refused_before_allocation():
    before = peak_rss_mb()
    with pytest.raises(BudgetError, match=f"max_voxels={MAX_VOXELS:,}"):
        VoxelMap.box([-20, -20, 0], [20, 20, 40], voxel_size=0.02)
    assert peak_rss_mb() - before < 100


@pytest.mark.parametrize("lower, upper", [([-1e300, 0, 0], [1, 1, 1]), ([0, 0, 0], [1, float("nan"), 1]),
                                          ([0, 0], [1, 1])])
def test_map_boxes_beyond_the_world_are_refused(lower, upper):
    with pytest.raises(ValueError, match="corner"):
        check_voxels(lower, upper, 0.05)


def test_filling_a_box_far_away_is_refused():
    grid = VoxelMap.box([0, 0, 0], [1, 1, 1], 0.1)
    with pytest.raises(ValueError, match="corner"):
        grid.fill_box([0, 0, 0], [1e300, 1, 1], 1)


@pytest.mark.parametrize("changes, named", [({"density": 1e308}, "density"), ({"density": float("inf")}, "density"),
                                            ({"voxel_size": 0.001}, "voxel_size"),
                                            ({"limit": float("nan")}, "limit"), ({"candidates": 10**7}, "candidates")])
def test_explore_options_beyond_their_range_are_refused(changes, named):
    with pytest.raises(BudgetError, match=named):
        ExploreOptions(**changes)
