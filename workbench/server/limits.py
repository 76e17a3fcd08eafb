"""The limits the server enforces on every request and job, whoever sends it.

Configurable through :class:`workbench.server.api.config.Settings` (environment variables
``WORKBENCH_LIMITS__<NAME>``, e.g. ``WORKBENCH_LIMITS__MAX_TIME_LIMIT_S=60``) and reported by
``GET /api/health``. A request beyond a limit is refused with a message naming the limit; a
job that outgrows its memory budget fails with a message saying so, and its worker lives on.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from workbench.exploration.budgets import MAX_SCAN_POSES, MAX_VOXELS

MIB = 1 << 20


class Limits(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)

    max_body_bytes: int = Field(4 * MIB, ge=1024, description="size of a request body")
    max_obstacles: int = Field(5000, ge=1, description="obstacles (and hidden obstacles) of one scene")
    max_mesh_bytes: int = Field(32 * MIB, ge=1024, description="size of one mesh file a scene references")
    max_time_limit_s: float = Field(600.0, gt=0, le=86400,
                                    description="time limit of a plan, of one benchmark run, of a connectivity analysis")
    max_bench_runs: int = Field(200, ge=1, description="runs of one benchmark job (runs x planners)")
    max_job_memory_mb: int = Field(4096, ge=0, description="address space a job may add to its worker (0: no limit)")
    max_queued_per_client: int = Field(20, ge=1, description="jobs one client address may have waiting")
    max_page_size: int = Field(500, ge=1, description="items in one page of a list")
    max_scan_poses: int = Field(10_000, ge=1, le=MAX_SCAN_POSES, description="poses of one scan trajectory")
    max_voxels: int = Field(MAX_VOXELS, ge=1, le=MAX_VOXELS, description="voxels of one exploration map")
