"""The users of a lab server: a name, a role and a token each (docs/security.md#users).

A server without users is one person's: its one token (``--token``, needed off loopback)
grants everything, as before. Once a user is added (``workbench users add NAME --role
planner``, which prints the user's token once), every request but ``/api/health`` needs a
token, on loopback too, and the token says who is asking:

* ``viewer``: reads what is shared (built-in and shared scenes) and opens them in the 3D
  workbench; changes nothing;
* ``planner``: also stores scenes and runs jobs, and reads and changes its own (jobs,
  their results and artefacts, scenes); shares a scene read-only with everybody;
* ``admin``: everything of everybody. The server's own token acts as the admin ``server``.

Tokens are random (24 bytes); the store keeps their SHA-256 only (a token of that much
randomness needs no slow hash), and a request's token is looked up by its hash.
"""

from __future__ import annotations

import hashlib
import re
import secrets
import threading
import time
from dataclasses import dataclass

from workbench.server.store import Store

ROLES = ("viewer", "planner", "admin")
USER_NAME = re.compile(r"^[a-z][a-z0-9_.-]{0,31}$")
SERVER_USER = "server"   # the server's own token, as an admin
_COUNT_TTL_S = 1.0        # how long "are there users?" is believed (users are added by another process)


@dataclass(frozen=True)
class User:
    name: str
    role: str

    @property
    def may_change(self) -> bool:
        return self.role != "viewer"

    @property
    def sees_everything(self) -> bool:
        return self.role == "admin"


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


class Users:
    """The users of one store."""

    def __init__(self, store: Store):
        self.store = store
        self._lock = threading.Lock()
        self._count: tuple[float, int] | None = None

    def exist(self) -> bool:
        """Whether the server has users (then every request names one by its token)."""
        with self._lock:
            if self._count is None or time.monotonic() - self._count[0] > _COUNT_TTL_S:
                self._count = (time.monotonic(), self.store.user_count())
            return self._count[1] > 0

    def identify(self, token: str | None) -> User | None:
        if not token:
            return None
        row = self.store.user_by_token_hash(hash_token(token))
        return None if row is None else User(row["name"], row["role"])

    def add(self, name: str, role: str = "planner") -> str:
        """Add a user; returns its token (shown once: only its hash is kept)."""
        _check(name, role)
        token = secrets.token_urlsafe(24)
        self.store.add_user(name, hash_token(token), role)
        self._count = None
        return token

    def new_token(self, name: str) -> str:
        token = secrets.token_urlsafe(24)
        self.store.set_user(name, token_hash=hash_token(token))
        return token

    def set_role(self, name: str, role: str) -> None:
        _check(name, role)
        self.store.set_user(name, role=role)

    def remove(self, name: str) -> None:
        self.store.remove_user(name)
        self._count = None

    def list(self) -> list[dict]:
        return self.store.list_users()


def _check(name: str, role: str) -> None:
    if not USER_NAME.match(name) or name == SERVER_USER:
        raise ValueError(f"user name {name!r}: 1-32 lower-case letters, digits, '_', '-' or '.', starting with a "
                         f"letter (not {SERVER_USER!r})")
    if role not in ROLES:
        raise ValueError(f"role {role!r}: one of {', '.join(ROLES)}")
