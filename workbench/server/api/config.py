"""Server settings (pydantic-settings): arguments, else ``WORKBENCH_*`` environment variables
(limits: ``WORKBENCH_LIMITS__<NAME>``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from workbench.server.access import check_token_text, is_loopback
from workbench.server.engine import DEFAULT_SCENE
from workbench.server.limits import Limits
from workbench.server.store import DEFAULT_DATA_DIR


class Settings(BaseSettings):
    """``Settings(data_dir="/tmp/wb")``, or ``WORKBENCH_DATA_DIR=/tmp/wb`` in the environment."""

    model_config = SettingsConfigDict(env_prefix="WORKBENCH_", env_nested_delimiter="__", extra="ignore")

    data_dir: Path = Field(DEFAULT_DATA_DIR, description="database and artefacts")
    host: str = Field("127.0.0.1", description="the address the server listens on (any but loopback needs a token)")
    token: str | None = Field(None, min_length=16, description="access token; required unless host is loopback")
    allowed_hosts: list[str] = Field(default_factory=list,
                                     description="host names clients may use besides loopback ('*': any)")
    max_concurrent_jobs: int = Field(default_factory=lambda: os.cpu_count() or 1, ge=1,
                                     description="worker processes (default: one per core)")
    max_queued_jobs: int = Field(100, ge=0, description="waiting jobs before submissions are refused")
    backend: Literal["processes", "ray"] = Field("processes", description="where jobs run: this machine's worker "
                                                 "processes, or Ray actors (pip install 'planning-workbench[ray]')")
    ray_address: str | None = Field(None, description="with backend ray: the cluster (auto, HOST:6379, "
                                    "ray://HOST:10001); none: a new local Ray instance")
    limits: Limits = Field(default_factory=Limits)
    default_scene: str = Field(DEFAULT_SCENE, description="scene of jobs that name none; the GUI's first scene")
    gui_host: str = Field("127.0.0.1", description="where the 3D GUI listens: loopback only, since viser has no "
                          "access control of its own (from elsewhere: the API's /gui/, behind its token)")
    gui_port: int = Field(8080, ge=1, le=65535, description="where the 3D GUI (viser) listens")
    warmup: bool = Field(True, description="workers plan the default scene once at start (loads compiled code)")

    @field_validator("token")
    @classmethod
    def _token_of_text(cls, token: str | None) -> str | None:
        return None if token is None else check_token_text(token)

    @field_validator("gui_host")
    @classmethod
    def _gui_on_loopback(cls, host: str) -> str:
        if not is_loopback(host):
            raise ValueError(f"the 3D workbench serves only loopback addresses, not {host!r}: it has no access "
                             "control; forward its port through an SSH tunnel to use it from another machine")
        return host

    worker_niceness: int = Field(19, ge=0, le=19, description="workers run at the lowest priority: planning takes "
                                 "the CPU time the API and GUI leave, so they stay responsive under load")
