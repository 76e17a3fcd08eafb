"""Server settings (pydantic-settings): arguments, else ``WORKBENCH_*`` environment variables."""

from __future__ import annotations

import os
from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from workbench.server.engine import DEFAULT_SCENE
from workbench.server.store import DEFAULT_DATA_DIR


class Settings(BaseSettings):
    """``Settings(data_dir="/tmp/wb")``, or ``WORKBENCH_DATA_DIR=/tmp/wb`` in the environment."""

    model_config = SettingsConfigDict(env_prefix="WORKBENCH_", extra="ignore")

    data_dir: Path = Field(DEFAULT_DATA_DIR, description="database and artefacts")
    max_concurrent_jobs: int = Field(default_factory=lambda: os.cpu_count() or 1, ge=1,
                                     description="worker processes (default: one per core)")
    max_queued_jobs: int = Field(100, ge=0, description="waiting jobs before submissions are refused")
    default_scene: str = Field(DEFAULT_SCENE, description="scene of jobs that name none; the GUI's first scene")
    gui_host: str = "127.0.0.1"
    gui_port: int = Field(8080, ge=1, le=65535, description="where the 3D GUI (viser) listens")
    warmup: bool = Field(True, description="workers plan the default scene once at start (loads compiled code)")
    worker_niceness: int = Field(19, ge=0, le=19, description="workers run at the lowest priority: planning takes "
                                 "the CPU time the API and GUI leave, so they stay responsive under load")
