"""The REST API: ``create_app(settings)`` builds the FastAPI application (``workbench serve``
runs it). One router per resource in :mod:`workbench.server.api.routes`; all work goes through
:class:`workbench.server.engine.Engine`."""

from workbench.server.api.app import Settings, create_app

__all__ = ["Settings", "create_app"]
