"""The 3D workbench behind the API's own door: ``/gui/`` on the API's port.

viser serves its page and its websocket on a port of its own, on loopback (``--gui-port``),
with no access control of its own. Here the API app serves the same page at ``/gui/`` and
relays the page's websocket (``/gui``: viser's client connects to its page's own address) to
viser's port (on a server with users, to the user's own workbench: :mod:`workbench.gui.hub`),
so a remote browser reaches the workbench through one origin, with the API's token (the ``workbench_token`` cookie that ``/?token=`` or ``/gui/?token=`` sets, a bearer
header or a ``token`` query parameter), the same Host allow-list and the same Origin rule: no
token, no websocket (docs/security.md#who-may-connect). The relay passes every message on as
it comes, binary as binary (viser's messages are msgpack), in both directions.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from http.cookies import SimpleCookie
from pathlib import Path
from urllib.parse import parse_qs

import viser
import websockets
from fastapi import FastAPI, Request, WebSocket
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse, RedirectResponse
from starlette.websockets import WebSocketDisconnect

from workbench.server.access import RELAY_HEADER, RELAY_SECRET, TOKEN_COOKIE, Access

log = logging.getLogger("workbench.server.api.gui")

VISER_PAGE = Path(viser.__file__).resolve().parent / "client" / "build" / "index.html"
CONNECT_TIMEOUT_S = 5.0


def websocket_identity(access: Access, websocket: WebSocket, users) -> tuple[str | None, object | None]:
    """(why the workbench's websocket is refused (Host, Origin, token) or None, its user)."""
    headers = websocket.headers
    refusal = access.refusal(headers.getlist("host"), headers.get("origin"), changes_state=True)
    if refusal is not None:
        return refusal[1], None
    cookies = SimpleCookie(headers.get("cookie", ""))
    cookie = cookies[TOKEN_COOKIE].value if TOKEN_COOKIE in cookies else None
    query = parse_qs(websocket.scope.get("query_string", b"").decode("latin-1"))
    allowed, user = access.identify("/gui", headers.get("authorization"), (query.get("token") or [None])[0], cookie,
                                    users)
    if not allowed:
        return "this server needs an access token: open /?token=<token> or /gui/?token=<token> first", None
    return None, user


def add_gui_proxy(app: FastAPI, gui_host: str, gui_port: int) -> None:
    """Serve the workbench's page at ``/gui/`` and relay its websocket to viser: on a server
    with users to the user's own workbench (``app.state.gui_hub``), else to the one on
    ``gui_port``."""

    @app.get("/gui", include_in_schema=False)
    def gui_without_slash() -> RedirectResponse:
        return RedirectResponse("/gui/", status_code=307)

    @app.get("/gui/", include_in_schema=False)
    async def gui_page(request: Request) -> FileResponse:
        user = getattr(request.state, "user", None)
        scene = request.query_params.get("scene")
        if scene:                   # a shared link: open the scene in the workbench this browser sees
            if user is not None and request.app.state.gui_hub is not None:
                await run_in_threadpool(request.app.state.gui_hub.open_scene, user, scene)
            elif request.app.state.gui is not None and request.app.state.gui.ready.is_set():
                await run_in_threadpool(request.app.state.gui.workspace.open, scene)
        page = FileResponse(VISER_PAGE, media_type="text/html; charset=utf-8")
        token = request.query_params.get("token")
        if token and (request.app.state.access.token or user is not None):
            # the guard checked it: the websocket sends it back
            page.set_cookie(TOKEN_COOKIE, token, httponly=True, samesite="strict")
        return page

    @app.websocket("/gui")
    async def gui_socket(websocket: WebSocket) -> None:
        state = websocket.app.state
        refusal, user = websocket_identity(state.access, websocket, getattr(state, "users", None))
        if refusal is not None:
            log.info("workbench websocket refused: %s", refusal)
            await websocket.close(code=1008, reason=refusal[:120])   # before accepting: an HTTP 403
            return
        hub = getattr(state, "gui_hub", None) if user is not None else None
        port = gui_port
        if hub is not None:
            try:
                port = await run_in_threadpool(hub.port_for, user)
            except RuntimeError as error:         # every workbench in use
                await websocket.close(code=1013, reason=str(error)[:120])
                return
            hub.connected(user)
        try:
            try:
                upstream = await websockets.connect(
                    f"ws://{'[' + gui_host + ']' if ':' in gui_host else gui_host}:{port}/",
                    subprotocols=websocket.scope.get("subprotocols") or None, max_size=None, compression=None,
                    open_timeout=CONNECT_TIMEOUT_S, additional_headers={RELAY_HEADER: RELAY_SECRET})
            except (OSError, websockets.exceptions.WebSocketException, TimeoutError) as error:
                log.warning("the 3D workbench is not reachable on port %d: %s", port, error)
                await websocket.close(code=1011, reason="the 3D workbench is not running")
                return
            async with upstream:
                await websocket.accept(subprotocol=upstream.subprotocol)
                await _relay(websocket, upstream)
        finally:
            if hub is not None:
                hub.disconnected(user)


async def _relay(browser: WebSocket, upstream) -> None:
    """Pass messages both ways until either side closes; then close the other."""

    async def down() -> None:
        async for message in upstream:
            if isinstance(message, bytes):
                await browser.send_bytes(message)
            else:
                await browser.send_text(message)

    async def up() -> None:
        while True:
            message = await browser.receive()
            if message["type"] == "websocket.disconnect":
                return
            data = message.get("bytes")
            await upstream.send(data if data is not None else message.get("text", ""))

    tasks = [asyncio.create_task(down()), asyncio.create_task(up())]
    try:
        await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
    finally:
        for task in tasks:
            task.cancel()
        for task in tasks:
            with contextlib.suppress(asyncio.CancelledError, WebSocketDisconnect,
                                     websockets.exceptions.ConnectionClosed):
                await task
        with contextlib.suppress(RuntimeError, WebSocketDisconnect):
            await browser.close()
