"""The FastAPI application: routers under ``/api``, the landing page at ``/``, the API's own
documentation at ``/docs`` (served from the ``swagger-ui-bundle`` package: it works offline),
JSON errors.

Every error answers :class:`~workbench.server.api.errors.ErrorPublic` ``{"detail": "<message
naming the field or resource>", "errors": [...] or null}``: 400 a Host header that does not
name this server; 401 a missing access token; 403 a cross-site change; 404 unknown robot,
scene, job or artefact; 409 a built-in (read-only) scene, a name that exists, or a job in the
wrong state; 413 a body over the limit; 415 a body that is not JSON; 422 invalid input; 503 a
full job queue or a store that cannot write. Messages never contain server paths.
"""

from __future__ import annotations

import logging
import sqlite3
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.concurrency import run_in_threadpool

from workbench.model.robot import RobotModelError
from workbench.paths import STATIC_DIR
from workbench.scenes.schema import Scene, SceneError
from workbench.server.access import TOKEN_COOKIE, Access
from workbench.server.api.config import Settings
from workbench.server.api.guard import RequestGuard
from workbench.server.api.gui_proxy import add_gui_proxy
from workbench.server.api.routes import health, jobs, meshes, robots, scenes
from workbench.server.engine import Engine
from workbench.server.jobs import JobKind, JobRequestError, JobStateError, NotAllowedError, QueueFullError
from workbench.server.kinds import builtin_kinds
from workbench.server.store import ConflictError, NotFoundError, Store, StoreUnavailableError
from workbench.server.user_view import UserEngine
from workbench.server.users import SERVER_USER, User, Users

__all__ = ["Settings", "create_app"]

log = logging.getLogger("workbench.server.api")


def create_app(settings: Settings | None = None, extra_kinds: list[JobKind] = (),
               gui_api_url: str | None = None) -> FastAPI:
    """The app; its engine (worker processes) starts and stops with the app's lifespan.
    ``extra_kinds``: job kinds to run besides the built-in ones. ``gui_api_url``: start the 3D
    workbench (viser, on ``settings.gui_port``) with the engine, linking back to this URL.
    Raises ``ValueError`` for a non-loopback ``settings.host`` without a token."""
    settings = settings or Settings()
    access = Access.for_bind(settings.host, settings.token, tuple(settings.allowed_hosts))

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        store = Store(settings.data_dir)
        engine = Engine(store, max_concurrent_jobs=settings.max_concurrent_jobs,
                        max_queued_jobs=settings.max_queued_jobs,
                        warmup_scene=settings.default_scene if settings.warmup else None,
                        default_scene=settings.default_scene, worker_niceness=settings.worker_niceness,
                        limits=settings.limits, backend=settings.backend, ray_address=settings.ray_address)
        for kind in extra_kinds:
            engine.register_kind(kind)
        engine.start()
        app.state.engine = engine
        app.state.users = Users(store)
        gui = hub = None
        try:
            if gui_api_url is not None:
                from workbench.gui.app import WorkbenchGui
                from workbench.gui.hub import GuiHub

                hub = app.state.gui_hub = GuiHub(engine, settings.default_scene, settings.gui_host, gui_api_url,
                                                 access)

                users = app.state.users      # with users, the one workbench answers only the relay (its admin's)
                gui = WorkbenchGui(UserEngine(engine, User(SERVER_USER, "admin")) if users.exist() else engine,
                                   settings.default_scene, settings.gui_host, settings.gui_port, gui_api_url,
                                   access=access, relay_only=users.exist)
                # GuiPortError: the port is taken; startup fails. It returns at once: while the engine
                # prepares its kernels the GUI shows the scene and opens its panels when they are ready
                await run_in_threadpool(gui.start)
                app.state.gui = gui
            yield
        finally:
            if hub is not None:
                await run_in_threadpool(hub.stop)
            if gui is not None:
                await run_in_threadpool(gui.stop)
            await run_in_threadpool(engine.stop)
            store.close()

    app = FastAPI(
        title="Planning Workbench",
        summary="Sampling-based motion planning: robots, scenes and jobs (plan, bench, analyse).",
        version=_version(),
        lifespan=lifespan,
        openapi_url="/api/openapi.json",
        docs_url=None,
        redoc_url=None,   # /docs is ours, offline (_add_pages); ReDoc would fetch its logo from a CDN
    )
    app.state.settings = settings
    app.state.access = access
    app.state.gui = None
    app.state.gui_hub = None
    app.state.users = None
    app.state.kinds = {**builtin_kinds(), **{k.name: k for k in extra_kinds}}
    for router in (health.router, robots.router, meshes.router, scenes.router, jobs.router):
        app.include_router(router, prefix="/api")
    if gui_api_url is not None:
        add_gui_proxy(app, settings.gui_host, settings.gui_port)
    _add_error_handlers(app)
    app.add_middleware(RequestGuard, access=access, max_body_bytes=settings.limits.max_body_bytes)
    _add_pages(app)
    original_openapi = app.openapi  # FastAPI's generator, before the scene schema is put in

    def openapi() -> dict:
        if app.openapi_schema is None:
            app.openapi_schema = _typed(original_openapi(), app.state.kinds)
        return app.openapi_schema

    app.openapi = openapi
    return app


def _typed(schema: dict, kinds: dict) -> dict:
    """The OpenAPI document with the scene schema for scene bodies (the routes take them as
    objects so that the engine's validation, with its messages, is the only one), the job
    kinds as an enumeration and their parameters as schemas (``PlanParams``, ... with the
    planner and sampler catalogue as enumerations), and our error model for every 422."""
    components = schema["components"]["schemas"]
    scene = Scene.model_json_schema(ref_template="#/components/schemas/{model}")
    components.update(scene.pop("$defs", {}))
    components["Scene"] = scene
    for kind in kinds.values():
        params = kind.params.model_json_schema(ref_template="#/components/schemas/{model}")
        components.update(params.pop("$defs", {}))
        components[kind.params.__name__] = params
    kind_names = list(kinds)
    reference = {"$ref": "#/components/schemas/Scene"}
    for path, method in (("/api/scenes", "post"), ("/api/scenes/{scene_id}", "put")):
        schema["paths"][path][method]["requestBody"]["content"]["application/json"]["schema"] = reference
    job = components["JobCreate"]["properties"]
    job["kind"]["enum"] = kind_names
    job["params"]["description"] += "; schemas: " + ", ".join(k.params.__name__ for k in kinds.values())
    job["scene"]["anyOf"] = [{"type": "string"}, reference, {"type": "null"}]
    # FastAPI documents request-validation errors with its own model; ours answer ErrorPublic
    error = {"application/json": {"schema": {"$ref": "#/components/schemas/ErrorPublic"}}}
    for operations in schema["paths"].values():
        for operation in operations.values():
            if "422" in operation.get("responses", {}):
                operation["responses"]["422"]["content"] = error
    for name in ("HTTPValidationError", "ValidationError"):
        components.pop(name, None)
    return schema


def _add_pages(app: FastAPI) -> None:
    if STATIC_DIR.is_dir():
        app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
    # Swagger UI 5, which reads OpenAPI 3.1 (FastAPI's), from a package: no CDN
    import fastapi_offline

    assets = Path(fastapi_offline.__file__).parent / "static"
    app.mount("/docs-assets", StaticFiles(directory=assets), name="docs-assets")

    @app.get("/favicon.ico", include_in_schema=False)
    def favicon() -> FileResponse:
        return FileResponse(assets / "favicon.png", media_type="image/png")

    @app.get("/", include_in_schema=False)
    def landing_page(request: Request):
        page = FileResponse(STATIC_DIR / "index.html")
        token = request.query_params.get("token")
        if token and (request.app.state.access.token or getattr(request.state, "user", None) is not None):
            # the guard checked it: remember it for the page's requests
            page.set_cookie(TOKEN_COOKIE, token, httponly=True, samesite="strict")
        return page

    @app.get("/docs", include_in_schema=False)
    def docs() -> HTMLResponse:
        return get_swagger_ui_html(openapi_url="/api/openapi.json", title="Planning Workbench API",
                                   swagger_js_url="/docs-assets/swagger-ui-bundle.js",
                                   swagger_css_url="/docs-assets/swagger-ui.css",
                                   swagger_favicon_url="/docs-assets/favicon.png")


def _error(status: int, detail: str, headers: dict | None = None) -> JSONResponse:
    return JSONResponse({"detail": detail, "errors": None}, status_code=status, headers=headers)


def _add_error_handlers(app: FastAPI) -> None:
    def handler(status: int, headers: dict | None = None):
        async def handle(request: Request, error: Exception) -> JSONResponse:
            return _error(status, str(error), headers)
        return handle

    app.add_exception_handler(NotFoundError, handler(404))
    app.add_exception_handler(NotAllowedError, handler(403))
    app.add_exception_handler(ConflictError, handler(409))
    app.add_exception_handler(JobStateError, handler(409))
    app.add_exception_handler(SceneError, handler(422))
    app.add_exception_handler(JobRequestError, handler(422))
    app.add_exception_handler(RobotModelError, handler(422))
    app.add_exception_handler(QueueFullError, handler(503, {"Retry-After": "1"}))
    app.add_exception_handler(StoreUnavailableError, handler(503, {"Retry-After": "5"}))

    @app.exception_handler(sqlite3.Error)
    async def store_failed(request: Request, error: sqlite3.Error) -> JSONResponse:
        log.error("store: %s", error)
        return _error(503, f"the server's database failed ({error}); see the server log", {"Retry-After": "5"})

    @app.exception_handler(RequestValidationError)
    async def invalid_request(request: Request, error: RequestValidationError) -> JSONResponse:
        parts = []
        for item in error.errors():
            where = ".".join(str(p) for p in item.get("loc", ()))
            parts.append(f"{where}: {item.get('msg', 'invalid')}")
        return JSONResponse({"detail": "; ".join(parts) or "invalid request",
                             "errors": _plain(error.errors())}, status_code=422)


def _plain(value):
    """Validation error details without the exception objects pydantic may put in ``ctx``
    (and without the submitted input, which can be large)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items() if k not in ("input", "url")}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value if isinstance(value, (str, int, float, bool, type(None))) else str(value)


def _version() -> str:
    from importlib import metadata

    try:
        return metadata.version("planning-workbench")
    except metadata.PackageNotFoundError:
        return "0.1.0"
