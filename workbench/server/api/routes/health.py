"""``GET /api/health``: the server, its engine, and whether the 3D GUI is up."""

from __future__ import annotations

import socket

from fastapi import APIRouter

from workbench.server.api.deps import EngineDep, SettingsDep

router = APIRouter(prefix="/health", tags=["health"])


def _listening(host: str, port: int, timeout: float = 0.05) -> bool:
    try:
        with socket.create_connection((host, port), timeout=timeout):
            return True
    except OSError:
        return False


@router.get("")
def read_health(engine: EngineDep, settings: SettingsDep) -> dict:
    """``status`` is ``ok`` while the engine runs and has workers; ``gui.running`` tells
    whether anything listens on the GUI's port."""
    status = engine.status()
    healthy = status["running"] and status["workers"] > 0
    return {
        "status": "ok" if healthy else "degraded",
        "engine": status,
        "data_dir": str(engine.store.data_dir),
        "default_scene": settings.default_scene,
        "gui": {"host": settings.gui_host, "port": settings.gui_port,
                "running": _listening(settings.gui_host, settings.gui_port)},
    }
