"""The checks every request passes before a route sees it (an ASGI middleware):

0. its headers take at most :data:`MAX_HEADER_BYTES` (431);
1. the Host header names an allowed host (400), and the access token is presented (401): on a
   server with users, a user's token, which names the request's user (``request.state.user``;
   a viewer may not change anything, 403);
2. a state-changing request (POST, PUT, PATCH, DELETE) comes from this site: its ``Origin``,
   if any, is this server, the same host and port (403, :meth:`Access.refusal`), and a body it
   carries is JSON (415), so a form on another site cannot submit, cancel or delete anything;
3. the body is at most ``limits.max_body_bytes`` (413) and strict JSON: ``NaN``,
   ``Infinity``, ``-Infinity`` and numbers that overflow to infinity, which Python's parser
   accepts, are refused (422), and so are bodies nested deeper than :data:`MAX_JSON_DEPTH`
   (no request needs it, and everything that reads the body after this recurses into it).
"""

from __future__ import annotations

import json
import math
from http.cookies import SimpleCookie
from urllib.parse import parse_qs

from workbench.server.access import TOKEN_COOKIE, Access

STATE_CHANGING = frozenset({"POST", "PUT", "PATCH", "DELETE"})
MAX_JSON_DEPTH = 64  # arrays and objects within each other; a scene needs about 8
MAX_HEADER_BYTES = 32 * 1024  # all of a request's header lines (browsers send 1-2 KB)


class RequestRefused(Exception):
    def __init__(self, status: int, detail: str, headers: dict | None = None):
        super().__init__(detail)
        self.status, self.detail, self.headers = status, detail, headers or {}


def _reject_constant(name: str):
    raise ValueError(f"{name} is not a JSON number (numbers must be finite)")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):  # 1e999 overflows to infinity
        raise ValueError(f"{text} is out of range (numbers must be finite)")
    return value


def check_strict_json(body: bytes) -> None:
    """Raise :class:`RequestRefused` (422) unless ``body`` is strict JSON nested at most
    :data:`MAX_JSON_DEPTH` deep."""
    try:
        data = json.loads(body, parse_constant=_reject_constant, parse_float=_finite_float)
    except ValueError as error:
        raise RequestRefused(422, f"body: invalid JSON: {error}") from None
    except RecursionError:   # Python's parser gives up near 1,000 levels
        depth = MAX_JSON_DEPTH + 1
    else:
        depth = json_depth(data)
    if depth > MAX_JSON_DEPTH:
        raise RequestRefused(422, f"body: arrays and objects are nested more than {MAX_JSON_DEPTH} levels deep "
                                  f"(at most {MAX_JSON_DEPTH})")


def json_depth(data) -> int:
    """How deep arrays and objects nest in parsed JSON (without recursion)."""
    deepest, stack = 0, [(data, 1)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, dict):
            value = value.values()
        elif not isinstance(value, list):
            continue
        deepest = max(deepest, depth)
        if depth <= MAX_JSON_DEPTH:
            stack.extend((item, depth + 1) for item in value)
    return deepest


class RequestGuard:
    """ASGI middleware applying the checks above to HTTP requests."""

    def __init__(self, app, access: Access, max_body_bytes: int):
        self.app = app
        self.access = access
        self.max_body_bytes = max_body_bytes

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope["headers"]}
        try:
            size = sum(len(k) + len(v) + 4 for k, v in scope["headers"])
            if size > MAX_HEADER_BYTES:
                raise RequestRefused(431, f"the request's headers take {size:,} bytes; at most {MAX_HEADER_BYTES:,}")
            self._check_headers(scope, headers)
            if scope["method"] in STATE_CHANGING:
                receive = await self._checked_body(receive, headers)
        except RequestRefused as refused:
            return await _answer(send, refused)
        return await self.app(scope, receive, send)

    def _check_headers(self, scope, headers: dict) -> None:
        host_headers = [v.decode("latin-1") for k, v in scope["headers"] if k.lower() == b"host"]
        refusal = self.access.refusal(host_headers, None, changes_state=False)
        if refusal is not None:
            raise RequestRefused(*refusal)
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        cookies = SimpleCookie(headers.get("cookie", ""))
        cookie = cookies[TOKEN_COOKIE].value if TOKEN_COOKIE in cookies else None
        users = getattr(scope["app"].state, "users", None) if "app" in scope else None
        allowed, user = self.access.identify(scope["path"], headers.get("authorization"),
                                             (query.get("token") or [None])[0], cookie, users)
        if not allowed:
            raise RequestRefused(401, "this server needs a user's access token: send 'Authorization: Bearer <token>' "
                                 "(an admin makes one: workbench users add NAME)"
                                 if users is not None and users.exist() else
                                 "this server needs its access token: send 'Authorization: Bearer <token>'",
                                 {"WWW-Authenticate": "Bearer"})
        scope.setdefault("state", {})["user"] = user
        if scope["method"] in STATE_CHANGING and user is not None and not user.may_change:
            raise RequestRefused(403, f"user {user.name!r} is a viewer: viewers read and watch, they change nothing")
        if scope["method"] in STATE_CHANGING:
            refusal = self.access.refusal(host_headers, headers.get("origin"), changes_state=True)
            if refusal is not None:
                raise RequestRefused(*refusal)
            media_type = headers.get("content-type", "").split(";")[0].strip().lower()
            if media_type and media_type != "application/json":
                raise RequestRefused(415, f"content type {media_type!r} is not accepted: send JSON (application/json)")

    async def _checked_body(self, receive, headers: dict):
        """Read the whole body (bounded), check it, and hand it on to the app."""
        declared = headers.get("content-length")
        if declared is not None and declared.isdigit() and int(declared) > self.max_body_bytes:
            raise RequestRefused(413, f"the body is larger than this server's limit max_body_bytes={self.max_body_bytes}")
        chunks, size, more = [], 0, True
        while more:
            message = await receive()
            if message["type"] == "http.disconnect":
                raise RequestRefused(400, "the client disconnected")
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_body_bytes:
                raise RequestRefused(413, f"the body is larger than this server's limit max_body_bytes={self.max_body_bytes}")
            chunks.append(chunk)
            more = message.get("more_body", False)
        body = b"".join(chunks)
        if body.strip():
            if not headers.get("content-type"):
                raise RequestRefused(415, "a request body must be JSON: send 'Content-Type: application/json'")
            check_strict_json(body)
        delivered = False

        async def replay():
            nonlocal delivered
            if delivered:
                return await receive()
            delivered = True
            return {"type": "http.request", "body": body, "more_body": False}

        return replay


async def _answer(send, refused: RequestRefused) -> None:
    body = json.dumps({"detail": refused.detail}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    headers += [(k.lower().encode(), v.encode()) for k, v in refused.headers.items()]
    await send({"type": "http.response.start", "status": refused.status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
