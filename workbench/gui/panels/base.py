"""What every panel of the 3D workbench gets, and how it reports to the user."""

from __future__ import annotations

import abc
import contextlib
import threading
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from workbench.gui.app import WorkbenchGui


class Panel(abc.ABC):
    """One tab of the workbench's side panel.

    A subclass sets ``title`` and implements :meth:`build`, which adds GUI elements (they land
    in the panel's tab) and scene nodes (under ``/<panel name>/...`` by convention) and
    subscribes to the workspace's topics. ``self.workspace`` is the shared scene state,
    ``self.engine`` the only door to planning, ``self.server`` the viser server. Elements are
    server-wide, so every browser sees the same panel.
    """

    title = ""
    icon: str | None = None

    def __init__(self, gui: WorkbenchGui, tab):
        self.gui = gui
        self.workspace = gui.workspace
        self.engine = gui.engine
        self.server = gui.server
        self.tab = tab
        self._status = None
        self._tab_lock = threading.RLock()
        self._in_tab = False
        if self.workspace is not None:  # a message about the previous scene is no news about the next
            self.workspace.on("opened", lambda: self.report(""))

    @abc.abstractmethod
    def build(self) -> None:
        """Add the panel's elements to its tab."""

    @contextlib.contextmanager
    def in_tab(self):
        """Add GUI elements to this panel's tab (also from callbacks, after :meth:`build`)."""
        with self._tab_lock:
            if self._in_tab:
                yield
                return
            with self.tab:
                self._in_tab = True
                try:
                    yield
                finally:
                    self._in_tab = False

    def close(self) -> None:
        """Stop background work (the server is stopping)."""

    def add_status(self):
        """A markdown line in the panel for messages (errors name the field)."""
        self._status = self.server.gui.add_markdown("")
        return self._status

    def report(self, text: str, error: bool = False, event=None) -> None:
        """Show a message in the panel; errors also pop up in the browser that caused them. The
        line is emptied when another scene opens."""
        if self._status is not None:
            self._status.content = f"**Error:** {text}" if error else text
        if error and event is not None and getattr(event, "client", None) is not None:
            event.client.add_notification("Not applied", text, color="red", auto_close_seconds=8.0)
