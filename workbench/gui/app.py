"""The 3D workbench: a viser server next to the HTTP API, on the same engine.

:class:`WorkbenchGui` starts viser on the GUI port (failing clearly when viser had to take
another one), opens a scene in the shared :class:`~workbench.gui.state.Workspace` and builds
the panels of :data:`workbench.gui.panels.PANELS`, one tab each. Everything the GUI shows is
server-side state, so every browser sees the same scene and a reload loses nothing.
"""

from __future__ import annotations

import logging
import socket

import viser

from workbench.gui.handshake import guarded_viser_server
from workbench.gui.panels import PANELS, Panel
from workbench.gui.state import Workspace
from workbench.server.access import Access
from workbench.server.engine import Engine

log = logging.getLogger("workbench.gui")


class GuiPortError(RuntimeError):
    """The GUI port is taken (viser would silently move to another one)."""


def port_taken_message(host: str, port: int) -> str | None:
    """Why the 3D workbench cannot listen on ``host:port``, or None when it can."""
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as viser's own listener: TIME_WAIT is no conflict
        try:
            probe.bind((host, port))
        except OSError as error:
            return (f"the 3D workbench cannot listen on {host}:{port}: {error.strerror or error} "
                    "(is another server running there? choose another --gui-port)")
    return None


class WorkbenchGui:
    """The viser app: ``WorkbenchGui(engine, scene_id="kr16_cell_pillar", port=8080).start()``.
    ``access``: the host names the GUI answers to (default: loopback's; the API passes its own),
    checked with the API's Host and Origin rule (:mod:`workbench.gui.handshake`)."""

    def __init__(self, engine: Engine, scene_id: str, host: str = "127.0.0.1", port: int = 8080,
                 api_url: str | None = None, access: Access | None = None):
        self.engine, self.scene_id, self.host, self.port, self.api_url = engine, scene_id, host, port, api_url
        self.access = Access(None, access.allowed_hosts) if access is not None else Access.for_bind(host, None)
        self.server: viser.ViserServer | None = None
        self.workspace: Workspace | None = None
        self.panels: list[Panel] = []

    def start(self) -> WorkbenchGui:
        taken = port_taken_message(self.host, self.port)
        if taken:
            raise GuiPortError(taken)
        server = guarded_viser_server(self.access, host=self.host, port=self.port, label="Planning Workbench",
                                      verbose=False)
        if server.get_port() != self.port:
            got = server.get_port()
            server.stop()
            raise GuiPortError(f"the 3D workbench asked for port {self.port} but viser took {got} "
                               "(the port was taken meanwhile); choose another --gui-port")
        self.server = server
        try:
            self.workspace = Workspace(self.engine, self.scene_id)
            self._build()
        except Exception:
            server.stop()
            raise
        log.info("3D workbench on http://%s:%d/", self.host, self.port)
        return self

    def _build(self) -> None:
        server = self.server
        server.scene.set_up_direction("+z")
        # shadows double the cost of every frame; a growing tree asks for ten frames a second
        server.scene.configure_default_lights(enabled=True, cast_shadow=False)
        # no environment map (image-based lighting samples a texture in every lit pixel: it
        # halved the frame rate of a software renderer, docs/gui.md); a sky/ground light and a
        # fill light from the camera's side light the cell about as it did
        server.scene.configure_environment_map(None)
        server.scene.add_light_hemisphere("/lights/sky", sky_color=(255, 255, 255), ground_color=(120, 120, 130),
                                          intensity=1.0)
        server.scene.add_light_directional("/lights/fill", intensity=1.2, position=(-2.5, -3.5, 3.0))
        self._aim_camera()
        self.workspace.on("opened", self._aim_camera)
        server.scene.add_grid("/floor", width=6.0, height=6.0, cell_size=0.25, section_size=1.0, shadow_opacity=0.0)
        server.gui.configure_theme(control_width="large", dark_mode=False)
        if self.api_url:
            server.gui.add_markdown(f"[API documentation]({self.api_url}/docs) · [server]({self.api_url}/)")
        tabs = server.gui.add_tab_group()
        for panel_class in PANELS:
            tab = tabs.add_tab(panel_class.title, icon=panel_class.icon)
            panel = panel_class(self, tab)
            with panel.in_tab():
                panel.build()
            self.panels.append(panel)

    def _aim_camera(self) -> None:
        """New browsers look at the robot from behind its left shoulder, over the cell."""
        world = self.workspace.world
        links = world.robot.fk(self.workspace.start[None, :], world.base_pose)[0, :, :3, 3]
        centre = links.mean(axis=0)
        self.server.initial_camera.look_at = tuple(centre)
        self.server.initial_camera.position = tuple(centre + (-2.4, -3.0, 1.9))

    def stop(self) -> None:
        for panel in self.panels:
            try:
                panel.close()
            except Exception:
                log.exception("closing panel %s", type(panel).__name__)
        if self.workspace is not None:
            self.workspace.close()
        if self.server is not None:
            self.server.stop()
            self.server = None
