"""The 3D workbench's door: every HTTP request and websocket handshake on the viser port passes
the same Host and Origin rule as the REST API (:meth:`workbench.server.access.Access.refusal`),
on loopback too, so that neither a page of another site nor DNS rebinding can drive it.

viser offers no hook for this; it serves its page and its websocket through one
``websockets.asyncio.server.serve`` call with a ``process_request`` callback. While
:func:`guarded_viser_server` constructs the viser server, that call is wrapped so that our
check runs before viser's own callback; a start that does not go through it fails rather than
serve unguarded (docs/security.md#who-may-connect).
"""

from __future__ import annotations

import hmac
import threading
from collections.abc import Callable
from contextlib import contextmanager

import viser
import websockets.asyncio.server as websockets_server

from workbench.server.access import RELAY_HEADER, RELAY_SECRET, Access

_patch_lock = threading.Lock()  # one viser start at a time replaces the module's serve


class UnguardedGuiError(RuntimeError):
    """viser started without passing its handshake through the access check."""


def handshake_check(access: Access, api_url: str | None = None,
                    relay_only: Callable[[], bool] = lambda: False) -> Callable:
    """A ``process_request`` callback: refuse (400/403, plain text) a request whose Host or, for
    a websocket, Origin the access rules refuse, and while ``relay_only()`` any request that
    does not come from the API's ``/gui`` relay (a lab server with users); send a page's
    request for anything but the workbench's own page (its links: ``/docs``, ``/``) to the API
    at ``api_url``; else None (go on)."""

    def check(connection, request):
        headers = request.headers
        if relay_only() and not hmac.compare_digest(headers.get(RELAY_HEADER, ""), RELAY_SECRET):
            return connection.respond(403, "this 3D workbench is reached through the server's /gui/ "
                                           "with a user's token\n")
        websocket = any("websocket" in value.lower() for value in headers.get_all("Upgrade"))
        origins = headers.get_all("Origin")
        if len(origins) > 1:
            return connection.respond(403, "more than one Origin header\n")
        refusal = access.refusal(headers.get_all("Host"), origins[0] if origins else None, changes_state=websocket)
        if refusal is not None:
            status, detail = refusal
            return connection.respond(status, detail + "\n")
        path = request.path.partition("?")[0]
        if not websocket and api_url and path not in ("/", "/index.html"):
            response = connection.respond(307, "")
            response.headers["Location"] = api_url + request.path
            return response
        return None

    return check


def _chain(first: Callable, then: Callable | None) -> Callable:
    def process_request(connection, request):
        refused = first(connection, request)
        if refused is not None or then is None:
            return refused
        return then(connection, request)

    return process_request


@contextmanager
def _guarding_serve(access: Access, port: int, guarded: list[int], api_url: str | None,
                    relay_only: Callable[[], bool]):
    real_serve = websockets_server.serve

    def serve(handler, host, bound_port, *args, process_request=None, **kwargs):
        if bound_port == port:
            process_request = _chain(handshake_check(access, api_url, relay_only), process_request)
            guarded.append(bound_port)
        return real_serve(handler, host, bound_port, *args, process_request=process_request, **kwargs)

    with _patch_lock:
        websockets_server.serve = serve
        try:
            yield
        finally:
            websockets_server.serve = real_serve


def guarded_viser_server(access: Access, host: str, port: int, api_url: str | None = None,
                         relay_only: Callable[[], bool] = lambda: False, **options) -> viser.ViserServer:
    """``viser.ViserServer(host=host, port=port, **options)`` whose HTTP and websocket
    handshakes pass :func:`handshake_check` (other paths than its page go to ``api_url``);
    raises :class:`UnguardedGuiError` if they do not."""
    guarded: list[int] = []
    with _guarding_serve(access, port, guarded, api_url, relay_only):
        server = viser.ViserServer(host=host, port=port, **options)
    if server.get_port() == port and not guarded:
        server.stop()
        raise UnguardedGuiError("the 3D workbench could not put its access check in front of viser's server "
                                "(an incompatible viser version?); it does not start unguarded")
    return server
