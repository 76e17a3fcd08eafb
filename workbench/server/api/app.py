"""The FastAPI application: routers under ``/api``, the landing page at ``/``, JSON errors.

Every error answers ``{"detail": "<message naming the field or resource>"}``: 404 unknown
robot, scene, job or artefact; 409 a built-in (read-only) scene, a name that exists, or a job
in the wrong state (the result of an unfinished job); 422 invalid input (unknown job kind or
parameters, an invalid scene); 503 a full job queue.
"""

from __future__ import annotations

from contextlib import asynccontextmanager

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.concurrency import run_in_threadpool

from workbench.server.api.config import Settings
from workbench.server.api.routes import health, jobs, robots, scenes
from workbench.server.engine import Engine, JobRequestError, JobStateError, QueueFullError
from workbench.paths import STATIC_DIR
from workbench.model.robot import RobotModelError
from workbench.scenes.schema import SceneError
from workbench.server.store import ConflictError, NotFoundError, Store

__all__ = ["Settings", "create_app"]


def create_app(settings: Settings | None = None) -> FastAPI:
    """The app; its engine (worker processes) starts and stops with the app's lifespan."""
    settings = settings or Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        store = Store(settings.data_dir)
        engine = Engine(store, max_concurrent_jobs=settings.max_concurrent_jobs,
                        max_queued_jobs=settings.max_queued_jobs,
                        warmup_scene=settings.default_scene if settings.warmup else None,
                        default_scene=settings.default_scene, worker_niceness=settings.worker_niceness)
        engine.start()
        app.state.store, app.state.engine = store, engine
        try:
            yield
        finally:
            await run_in_threadpool(engine.stop)
            store.close()

    app = FastAPI(
        title="Planning Workbench",
        summary="Sampling-based motion planning: robots, scenes and jobs (plan, bench, analyse).",
        version=_version(),
        lifespan=lifespan,
        openapi_url="/api/openapi.json",
        docs_url="/docs",
    )
    app.state.settings = settings
    for router in (health.router, robots.router, scenes.router, jobs.router):
        app.include_router(router, prefix="/api")
    _add_error_handlers(app)

    if STATIC_DIR.is_dir():
        app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")

    @app.get("/", include_in_schema=False)
    def landing_page():
        return FileResponse(STATIC_DIR / "index.html")

    return app


def _error(status: int, detail: str, headers: dict | None = None) -> JSONResponse:
    return JSONResponse({"detail": detail}, status_code=status, headers=headers)


def _add_error_handlers(app: FastAPI) -> None:
    def handler(status: int, headers: dict | None = None):
        async def handle(request: Request, error: Exception) -> JSONResponse:
            return _error(status, str(error), headers)
        return handle

    app.add_exception_handler(NotFoundError, handler(404))
    app.add_exception_handler(ConflictError, handler(409))
    app.add_exception_handler(JobStateError, handler(409))
    app.add_exception_handler(SceneError, handler(422))
    app.add_exception_handler(JobRequestError, handler(422))
    app.add_exception_handler(RobotModelError, handler(422))
    app.add_exception_handler(QueueFullError, handler(503, {"Retry-After": "1"}))

    @app.exception_handler(RequestValidationError)
    async def invalid_request(request: Request, error: RequestValidationError) -> JSONResponse:
        parts = []
        for item in error.errors():
            where = ".".join(str(p) for p in item.get("loc", ()))
            parts.append(f"{where}: {item.get('msg', 'invalid')}")
        return JSONResponse({"detail": "; ".join(parts) or "invalid request",
                             "errors": _plain(error.errors())}, status_code=422)


def _plain(value):
    """Validation error details without the exception objects pydantic may put in ``ctx``."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value if isinstance(value, (str, int, float, bool, type(None))) else str(value)


def _version() -> str:
    try:
        from importlib import metadata

        return metadata.version("planning-workbench")
    except Exception:
        return "0.1.0"
