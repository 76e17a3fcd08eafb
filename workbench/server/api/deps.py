"""Dependencies of the routes: the settings, and the engine of the running app as the request's
user sees it (:class:`~workbench.server.user_view.UserEngine`)."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from workbench.server.api.config import Settings
from workbench.server.user_view import UserEngine


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_engine(request: Request) -> UserEngine:
    return UserEngine(request.app.state.engine, getattr(request.state, "user", None))


SettingsDep = Annotated[Settings, Depends(get_settings)]
EngineDep = Annotated[UserEngine, Depends(get_engine)]
