"""The work one scan or exploration may ask for, checked before anything is allocated.

These are ceilings: whatever a scene file, a command-line flag or a request says, no scan has
more than :data:`MAX_SCAN_POSES` poses and no voxel map more than :data:`MAX_VOXELS` voxels, so
that one job stays under 1 GB (an exploration costs about 0.8 KB per voxel at its peak, over a
base of 0.3 GB: maps, planning worlds, ray casts and the lists its events carry; measured on
``kr16_explore_open``). A server may set lower limits
(``limits.max_scan_poses``, ``limits.max_voxels``; docs/security.md#work-budgets). Importing this
module loads nothing but the standard library.
"""

from __future__ import annotations

import math

MAX_SCAN_POSES = 20_000       # poses of one scan trajectory (each costs IK and a join: hours at this many)
MAX_VOXELS = 1_000_000        # voxels of one map (e.g. 2.5 m x 3 m x 2.5 m at 2.7 cm: 0.8 GB at its peak)
MIN_SPACING = 1e-3            # m between the poses of a polyline
MAX_COORDINATE = 1000.0       # m: corners of lines, polylines and map boxes (as scenes/schema.py)
MAX_DENSITY = 1e4             # MER's Poisson density, obstacle points per cubic metre


class BudgetError(ValueError):
    """A request for more work than a limit allows; the message names the field and the limit."""


def voxel_count(lower, upper, voxel_size: float) -> int:
    """How many voxels a map of the box ``lower``..``upper`` has (computed without allocating)."""
    count = 1
    for low, high in zip(lower, upper, strict=True):
        count *= max(1, math.ceil((float(high) - float(low)) / voxel_size - 1e-9))
    return count


def check_voxels(lower, upper, voxel_size: float, limit: int = MAX_VOXELS, field: str = "map") -> int:
    """The voxel count of the box, or a :class:`BudgetError` naming ``field`` and the limit."""
    check_box(lower, upper, field)
    if not (math.isfinite(voxel_size) and voxel_size > 0):
        raise BudgetError(f"{field}: voxel_size must be a positive length in metres, got {voxel_size!r}")
    count = voxel_count(lower, upper, voxel_size)
    limit = min(limit, MAX_VOXELS)
    if count > limit:
        raise BudgetError(f"{field}: the box at {voxel_size:g} m voxels has {count:,} voxels, more than the "
                          f"limit max_voxels={limit:,} (use larger voxels or a smaller box)")
    return count


def check_box(lower, upper, field: str = "box") -> None:
    """A :class:`BudgetError` naming ``field`` unless both corners are [x, y, z] of finite
    numbers within :data:`MAX_COORDINATE`."""
    for corner in (lower, upper):
        values = list(corner) if isinstance(corner, (list, tuple)) else None
        if values is None or len(values) != 3 or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                and abs(v) <= MAX_COORDINATE for v in values):
            raise BudgetError(f"{field}: corner {str(corner)[:80]} is not [x, y, z] of finite numbers within "
                              f"+-{MAX_COORDINATE:g} m")


def check_density(density: float, field: str = "density") -> float:
    if not (math.isfinite(density) and 0 < density <= MAX_DENSITY):
        raise BudgetError(f"{field}: {density!r} is not a Poisson density in (0, {MAX_DENSITY:g}] per cubic metre")
    return density
