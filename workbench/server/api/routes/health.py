"""``GET /api/health``: the server, its engine and store, the limits it enforces, and whether
the 3D GUI is up. Needs no token (container health checks)."""

from __future__ import annotations

import socket
from typing import Any

from fastapi import APIRouter, Request
from pydantic import BaseModel

from workbench.server.api.deps import EngineDep, SettingsDep
from workbench.server.api.errors import errors
from workbench.server.limits import Limits

router = APIRouter(prefix="/health", tags=["health"])


class StoreHealth(BaseModel):
    writable: bool
    error: str | None


class GuiHealth(BaseModel):
    host: str
    port: int
    running: bool
    ready: bool
    message: str | None


class HealthPublic(BaseModel):
    status: str
    engine: dict[str, Any]
    store: StoreHealth
    limits: Limits
    token_required: bool
    default_scene: str
    gui: GuiHealth


def _listening(host: str, port: int, timeout: float = 0.05) -> bool:
    try:
        with socket.create_connection((host, port), timeout=timeout):
            return True
    except OSError:
        return False


def _gui_message(gui, preparation: dict | None) -> str | None:
    if gui is None:
        return "not started (workbench serve --no-gui, or the API alone)"
    if gui.failure:
        return gui.failure
    if not gui.ready.is_set():
        return ("showing the scene; the panels open when the planner is ready: " + preparation["description"]
                if preparation else "opening the scene")
    return None


@router.get("", response_model=HealthPublic, responses=errors())
def read_health(engine: EngineDep, settings: SettingsDep, request: Request) -> dict:
    """``status`` is ``ok`` while the engine runs, has workers and its store can write, else
    ``degraded``; ``engine.preparation`` tells how far the compiled kernels are prepared (a
    machine's first start compiles them while the server already answers); ``gui.running``
    whether anything listens on the GUI's port, ``gui.ready`` whether its panels are open
    (``gui.message`` says why not)."""
    gui = request.app.state.gui
    status = engine.status()
    store = status.pop("store")
    limits = status.pop("limits")
    healthy = status["running"] and status["workers"] > 0 and store["writable"]
    return {
        "status": "ok" if healthy else "degraded",
        "engine": status,
        "store": store,
        "limits": limits,
        "token_required": settings.token is not None,
        "default_scene": settings.default_scene,
        "gui": {"host": settings.gui_host, "port": settings.gui_port,
                # this server's own GUI is asked, not connected to (a probe is a failed handshake in its log)
                "running": gui.server is not None if gui is not None else _listening(settings.gui_host, settings.gui_port),
                "ready": gui is not None and gui.ready.is_set(),
                "message": _gui_message(gui, status.get("preparation"))},
    }
