"""Dependencies of the routes: the settings and the engine of the running app."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from workbench.server.api.config import Settings
from workbench.server.engine import Engine


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_engine(request: Request) -> Engine:
    return request.app.state.engine


SettingsDep = Annotated[Settings, Depends(get_settings)]
EngineDep = Annotated[Engine, Depends(get_engine)]
