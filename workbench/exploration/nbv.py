"""Next-best-view scores of view-point candidates.

Both scores look through the current map: a beam crosses unknown and free voxels and stops
in the first occupied one (:func:`~workbench.exploration.raycast.visible_voxels`); the point
model sees the one voxel at its centre of view.

- **MPV** (maximum physical volume): the unknown volume the sensor would see.
- **MER** (maximum expected entropy reduction in C): Yu & Gupta's C-space entropy ("C-space
  entropy: a measure for view planning and exploration for general robot-sensor systems in
  unknown environments", IJRR 2004) models unknown space as a Poisson point process of
  obstacle points with density ``lam`` per cubic metre, so a configuration ``q`` whose body
  covers the unknown volume ``A(q)`` is free with probability ``exp(-lam |A(q)|)``. Its
  approximate entropy-reduction density at a point x sums, over the unknown configurations
  whose body covers x, ``-lam log(1 - exp(-lam |A(q)|))``; a view's MER integrates the
  density over the unknown voxels it sees. Configurations come from a fixed random sample of
  C; bodies are sampled as points (:mod:`workbench.exploration.body`).
"""

from __future__ import annotations

import numpy as np

from workbench.exploration.body import covered_per_configuration
from workbench.exploration.raycast import visible_voxels
from workbench.exploration.sensors import Sensor, sensor_pose
from workbench.exploration.voxels import OCCUPIED, UNKNOWN, VoxelMap

SCORES = ("mpv", "mer")
DEFAULT_DENSITY = 10.0   # obstacle points per cubic metre of unknown space (lam)


def seen_unknown(grid: VoxelMap, sensor: Sensor, pose: np.ndarray) -> np.ndarray:
    """Flat indices of the unknown voxels the sensor at ``pose`` would see through the map."""
    if sensor.model == "point":
        index, inside = grid.voxel_of((pose[:3, 3] + sensor.point_distance * pose[:3, 0])[None, :])
        flat = np.ravel_multi_index(tuple(index[inside].T), grid.shape)
    else:
        origins, directions = sensor.rays(pose)
        seen = np.zeros(grid.states.size, dtype=np.uint8)
        visible_voxels(grid.origin, grid.voxel_size, np.array(grid.shape, dtype=np.int64), grid.states.reshape(-1),
                       origins, directions, sensor.max_range, OCCUPIED, seen)
        flat = np.flatnonzero(seen)
    return flat[grid.states.reshape(-1)[flat] == UNKNOWN]


def views(mapped, Q: np.ndarray, sensor: Sensor) -> list[np.ndarray]:
    """The unknown voxels seen from each configuration of Q."""
    robot, base = mapped.world.robot, mapped.world.base_pose
    return [seen_unknown(mapped.grid, sensor, sensor_pose(robot, base, q, sensor.link)) for q in Q]


def mpv_scores(seen: list[np.ndarray], voxel_volume: float) -> np.ndarray:
    return np.array([len(s) * voxel_volume for s in seen], dtype=float)


def entropy_density(grid: VoxelMap, configuration: np.ndarray, voxel: np.ndarray, samples: int,
                    density: float = DEFAULT_DENSITY) -> np.ndarray:
    """The entropy-reduction density per flat voxel (per cubic metre) from the (configuration,
    voxel) pairs of the bodies of ``samples`` configurations (see the module)."""
    if not density > 0:
        raise ValueError(f"Poisson density lam must be positive, got {density}")
    unknown = grid.states.reshape(-1)[voxel] == UNKNOWN
    configuration, voxel = configuration[unknown], voxel[unknown]
    volume = np.bincount(configuration, minlength=samples) * grid.voxel_volume
    weight = np.zeros(samples)
    some = volume > 0
    weight[some] = -density * np.log(-np.expm1(-density * volume[some]))
    return np.bincount(voxel, weights=weight[configuration], minlength=grid.states.size)


def mer_scores(seen: list[np.ndarray], rho: np.ndarray, voxel_volume: float) -> np.ndarray:
    return np.array([float(rho[s].sum()) * voxel_volume for s in seen], dtype=float)


def score_candidates(mapped, Q: np.ndarray, score: str, sensor: Sensor, samples: np.ndarray | None = None,
                     density: float = DEFAULT_DENSITY) -> np.ndarray:
    """MPV or MER of each configuration of Q; MER needs the C-space ``samples`` (S, dof)."""
    if score not in SCORES:
        raise ValueError(f"unknown view score {score!r}; known: {list(SCORES)}")
    seen = views(mapped, Q, sensor)
    if score == "mpv":
        return mpv_scores(seen, mapped.grid.voxel_volume)
    if samples is None or len(samples) == 0:
        raise ValueError("MER needs a sample of configurations")
    configuration, voxel = covered_per_configuration(mapped.grid, mapped.coarse_body.world(samples))
    rho = entropy_density(mapped.grid, configuration, voxel, len(samples), density)
    return mer_scores(seen, rho, mapped.grid.voxel_volume)


def scoring_sensor(sensor: Sensor, beams: tuple[int, int] | None) -> Sensor:
    """The sensor with fewer beams for scoring (same field of view and range)."""
    if beams is None or sensor.model != "bundle":
        return sensor
    return Sensor(sensor.model, sensor.max_range, sensor.fov, tuple(beams), sensor.point_distance, sensor.link)

