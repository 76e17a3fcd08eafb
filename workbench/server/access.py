"""Who may talk to the server: the access token and the Host-header allow-list, shared by the
REST API, its event streams and the 3D workbench.

On a loopback address the server needs no token (only this machine can connect). Bound to any
other address it refuses to start without one (``--token`` or ``WORKBENCH_TOKEN``), and every
request must present it: ``Authorization: Bearer <token>``, the ``token`` query parameter
(for ``EventSource``, which cannot set headers), or the ``workbench_token`` cookie that
``/?token=<token>`` sets for the landing page. The Host header must name an allowed host
(DNS rebinding: a page from another site that resolves its own name to this server).
"""

from __future__ import annotations

import hmac
import ipaddress
from dataclasses import dataclass, field

TOKEN_COOKIE = "workbench_token"
LOOPBACK_HOSTS = ("localhost", "127.0.0.1", "::1")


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

    def request_allowed(self, path: str, authorization: str | None, query_token: str | None,
                        cookie_token: str | None) -> bool:
        """Whether a request to ``path`` presents the token (or needs none)."""
        if not self.token or path in self.exempt_paths:
            return True
        bearer = authorization[7:] if authorization and authorization[:7].lower() == "bearer " else None
        return any(token_matches(self.token, candidate) for candidate in (bearer, query_token, cookie_token)
                   if candidate is not None)
