"""The 3D workbenches of a lab server's users: one each, behind the API's ``/gui`` relay
(docs/security.md#users).

The workbench keeps its state on the server and shows every browser the same, which is right
for one person and wrong for a lab: two users would move each other's obstacles. So on a
server with users each user gets a workbench of their own, as JupyterHub gives each user a
notebook server: a :class:`~workbench.gui.app.WorkbenchGui` on a loopback port of its own,
with its own open scene, that sees the engine as that user does
(:class:`~workbench.server.user_view.UserEngine`: their jobs, their and the shared scenes; a
viewer's Plan and Save are refused with a message). It is made when the user first opens
``/gui/``, and closed when none of their browsers has been connected for ``idle_s``.
"""

from __future__ import annotations

import logging
import socket
import threading
import time

from workbench.gui.app import WorkbenchGui
from workbench.server.access import Access
from workbench.server.engine import Engine
from workbench.server.user_view import UserEngine
from workbench.server.users import User

log = logging.getLogger("workbench.gui.hub")

IDLE_S = 1800.0          # a workbench nobody has looked at for half an hour is closed
MAX_WORKBENCHES = 32     # at once; beyond, the one idle longest is closed first
REAP_EVERY_S = 30.0


class TooManyWorkbenchesError(RuntimeError):
    """Every workbench is in use and there may be no more."""


def _free_port(host: str) -> int:
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as probe:
        probe.bind((host, 0))
        return probe.getsockname()[1]


class _Seat:
    def __init__(self, gui: WorkbenchGui):
        self.gui, self.browsers, self.idle_since = gui, 0, time.monotonic()


class GuiHub:
    """``port_for(user)``: the loopback port of ``user``'s workbench (made if need be)."""

    def __init__(self, engine: Engine, scene_id: str, host: str, api_url: str, access: Access,
                 idle_s: float = IDLE_S, most: int = MAX_WORKBENCHES):
        self.engine, self.scene_id, self.host, self.api_url, self.access = engine, scene_id, host, api_url, access
        self.idle_s, self.most = idle_s, most
        self._seats: dict[str, _Seat] = {}
        self._lock = threading.Lock()
        self._stopped = threading.Event()
        threading.Thread(target=self._reap, name="gui-hub-reaper", daemon=True).start()

    def _seat(self, user: User) -> _Seat:
        with self._lock:
            seat = self._seats.get(user.name)
            if seat is None:
                if len(self._seats) >= self.most:
                    self._close_idlest()
                gui = WorkbenchGui(UserEngine(self.engine, user), self.scene_id, self.host, _free_port(self.host),
                                   self.api_url, access=self.access, relay_only=lambda: True)
                gui.start()
                seat = self._seats[user.name] = _Seat(gui)
                log.info("3D workbench of %s on port %d", user.name, gui.port)
            return seat

    def port_for(self, user: User) -> int:
        return self._seat(user).gui.port

    def connected(self, user: User) -> None:
        with self._lock:
            seat = self._seats.get(user.name)
            if seat is not None:
                seat.browsers += 1

    def disconnected(self, user: User) -> None:
        with self._lock:
            seat = self._seats.get(user.name)
            if seat is not None:
                seat.browsers = max(0, seat.browsers - 1)
                if seat.browsers == 0:
                    seat.idle_since = time.monotonic()

    def open_scene(self, user: User, scene_id: str) -> None:
        """Open ``scene_id`` in the user's workbench (a shared link); NotFoundError if the
        user may not read it."""
        seat = self._seat(user)
        seat.gui.ready.wait(600.0)
        seat.gui.workspace.open(scene_id)

    def workbenches(self) -> dict[str, int]:
        """The users with a workbench, and how many browsers each has connected."""
        with self._lock:
            return {name: seat.browsers for name, seat in self._seats.items()}

    def _close_idlest(self) -> None:
        idle = [(seat.idle_since, name) for name, seat in self._seats.items() if seat.browsers == 0]
        if not idle:
            raise TooManyWorkbenchesError(f"all {self.most} workbenches are in use; try again later")
        _, name = min(idle)
        self._seats.pop(name).gui.stop()

    def _reap(self) -> None:
        while not self._stopped.wait(REAP_EVERY_S):
            with self._lock:
                stale = [name for name, seat in self._seats.items()
                         if seat.browsers == 0 and time.monotonic() - seat.idle_since > self.idle_s]
                closing = [self._seats.pop(name) for name in stale]
            for seat in closing:
                seat.gui.stop()

    def stop(self) -> None:
        self._stopped.set()
        with self._lock:
            seats, self._seats = list(self._seats.values()), {}
        for seat in seats:
            seat.gui.stop()
