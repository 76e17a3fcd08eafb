"""Who may talk to the server: the access token and the Host-header allow-list, shared by the
REST API, its event streams and the 3D workbench.

On a loopback address the server needs no token (only this machine can connect). Bound to any
other address it refuses to start without one (``--token`` or ``WORKBENCH_TOKEN``), and every
request must present it: ``Authorization: Bearer <token>``, the ``token`` query parameter
(for ``EventSource``, which cannot set headers), or the ``workbench_token`` cookie that
``/?token=<token>`` sets for the landing page. The Host header must name an allowed host
(DNS rebinding: a page from another site that resolves its own name to this server). A
request that can change something (a POST, PUT, PATCH or DELETE to the API; every websocket of
the 3D workbench) must come from this server's own pages: its ``Origin``, when the client sends
one (browsers always do), names the same host *and port* as its Host header.
:meth:`Access.refusal` is that one rule, applied by the API's guard and by the 3D workbench's
handshake alike (docs/security.md#who-may-connect).
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets
from dataclasses import dataclass, field
from urllib.parse import urlsplit

TOKEN_COOKIE = "workbench_token"
LOOPBACK_HOSTS = ("localhost", "127.0.0.1", "::1")
RELAY_HEADER = "X-Workbench-Relay"
RELAY_SECRET = secrets.token_urlsafe(24)
"""What the API's ``/gui`` relay shows the 3D workbench's loopback ports (this process's own
secret): on a server with users a workbench answers only the relay, so nobody on the machine
reaches another user's workbench, or one without a token, by its port."""


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def token_matches(expected: str | None, presented: str | None) -> bool:
    """Whether ``presented`` is the server's token (constant time); no token set: always."""
    if not expected:
        return True
    return presented is not None and hmac.compare_digest(expected.encode(), presented.encode())


def check_token_text(token: str) -> str:
    """``token`` unless it is too short or holds white space (HTTP trims it from headers, and a
    token of spaces guards nothing); raises ``ValueError`` naming the rule."""
    if len(token) < 16:
        raise ValueError(f"the access token has {len(token)} characters; it needs at least 16")
    if any(character.isspace() or not character.isprintable() for character in token):
        raise ValueError("the access token may not contain spaces or other white space or control characters")
    return token


def _port_of(netloc: str, scheme: str) -> int | None:
    """The port of ``host[:port]`` (the scheme's default when none is written); None if malformed."""
    netloc = netloc.strip().lower()
    tail = netloc[netloc.find("]") + 1:] if netloc.startswith("[") else (netloc if netloc.count(":") == 1 else "")
    if ":" not in tail:
        return {"http": 80, "ws": 80, "https": 443, "wss": 443}.get(scheme)
    port = tail.rsplit(":", 1)[1]
    return int(port) if port.isdigit() and len(port) <= 5 else None


def origin_matches(origin: str, host_header: str) -> bool:
    """Whether the page that sent ``Origin`` was served by the host *and port* the request
    addresses (``http://127.0.0.1:8080`` matches ``127.0.0.1:8080``, not ``127.0.0.1:9000``)."""
    if origin == "null":
        return False
    try:
        parts = urlsplit(origin)
    except ValueError:
        return False
    if parts.scheme not in ("http", "https") or not parts.netloc:
        return False
    origin_port = _port_of(parts.netloc, parts.scheme)
    return (origin_port is not None and host_of(parts.netloc) == host_of(host_header)
            and origin_port == _port_of(host_header, parts.scheme))


def host_of(header: str) -> str:
    """The host name of a Host header, without the port (``[::1]:8000`` -> ``::1``)."""
    header = header.strip().lower()
    if header.startswith("["):
        return header[1:header.find("]")] if "]" in header else header
    return header.rsplit(":", 1)[0] if header.count(":") == 1 else header


@dataclass(frozen=True)
class Access:
    """The token (``None``: none needed) and the host names a request may address."""

    token: str | None = None
    allowed_hosts: tuple[str, ...] = LOOPBACK_HOSTS
    exempt_paths: tuple[str, ...] = field(default=("/api/health",))

    @classmethod
    def for_bind(cls, bind_host: str, token: str | None, extra_hosts: tuple[str, ...] = ()) -> Access:
        """The access rules of a server bound to ``bind_host``; raises ``ValueError`` when a
        non-loopback bind has no token."""
        if token is not None:
            check_token_text(token)
        if not is_loopback(bind_host) and not token:
            raise ValueError(f"listening on {bind_host} (not loopback) needs an access token: "
                             "give --token or set WORKBENCH_TOKEN")
        hosts = set(LOOPBACK_HOSTS) | {h.lower() for h in extra_hosts}
        if bind_host not in ("0.0.0.0", "::"):
            hosts.add(bind_host.lower())
        return cls(token or None, tuple(sorted(hosts)))

    def host_allowed(self, header: str | None) -> bool:
        if header is None:
            return False
        host = host_of(header)
        return "*" in self.allowed_hosts or host in self.allowed_hosts

    def refusal(self, host_headers: list[str], origin: str | None, changes_state: bool) -> tuple[int, str] | None:
        """Why a request is refused as (status, message), or None: the Host header (exactly
        one) must name an allowed host (400); a request that ``changes_state`` must not come
        from another site: its ``Origin``, if any, must match the Host header (403)."""
        if len(host_headers) != 1 or not self.host_allowed(host_headers[0]):
            return 400, ("the Host header does not name this server (allowed: " + ", ".join(self.allowed_hosts)
                         + "; see --allow-host)")
        if changes_state and origin is not None and not origin_matches(origin, host_headers[0]):
            return 403, ("cross-site requests may not change anything on this server (Origin "
                         f"{origin[:100]!r} is not {host_headers[0][:100]!r})")
        return None

    def request_allowed(self, path: str, authorization: str | None, query_token: str | None,
                        cookie_token: str | None) -> bool:
        """Whether a request to ``path`` presents the token (or needs none)."""
        if not self.token or path in self.exempt_paths:
            return True
        return any(token_matches(self.token, candidate) for candidate in _candidates(authorization, query_token,
                                                                                     cookie_token))

    def identify(self, path: str, authorization: str | None, query_token: str | None, cookie_token: str | None,
                 users) -> tuple[bool, object | None]:
        """(allowed, user) of a request: with users (:class:`~workbench.server.users.Users`
        that exist), the user its token names (the server's own token: the admin ``server``)
        or not allowed; without them, :meth:`request_allowed` and no user (the one user)."""
        if path in self.exempt_paths:
            return True, None
        if users is None or not users.exist():
            return self.request_allowed(path, authorization, query_token, cookie_token), None
        from workbench.server.users import SERVER_USER, User

        for candidate in _candidates(authorization, query_token, cookie_token):
            if self.token and token_matches(self.token, candidate):
                return True, User(SERVER_USER, "admin")
            user = users.identify(candidate)
            if user is not None:
                return True, user
        return False, None


def _candidates(authorization: str | None, query_token: str | None, cookie_token: str | None) -> list[str]:
    bearer = authorization[7:] if authorization and authorization[:7].lower() == "bearer " else None
    return [candidate for candidate in (bearer, query_token, cookie_token) if candidate]
