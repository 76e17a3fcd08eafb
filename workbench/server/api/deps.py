"""Dependencies of the routes: the settings, the store and the engine of the running app."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from workbench.server.api.config import Settings
from workbench.server.engine import Engine
from workbench.server.store import Store


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_store(request: Request) -> Store:
    return request.app.state.store


def get_engine(request: Request) -> Engine:
    return request.app.state.engine


SettingsDep = Annotated[Settings, Depends(get_settings)]
StoreDep = Annotated[Store, Depends(get_store)]
EngineDep = Annotated[Engine, Depends(get_engine)]
