"""The 3D workbench: a viser server next to the HTTP API, on the same engine.

:class:`WorkbenchGui` starts viser on the GUI port (failing clearly when viser had to take
another one), opens a scene in the shared :class:`~workbench.gui.state.Workspace` and builds
the panels of :data:`workbench.gui.panels.PANELS`, one tab each. Everything the GUI shows is
server-side state, so every browser sees the same scene and a reload loses nothing.

While the engine still prepares its compiled kernels (a machine's first start), the GUI shows
the scene at once (:mod:`workbench.gui.preview`) with the preparation's progress, and opens
the panels when it is done; ``start()`` never waits for it.
"""

from __future__ import annotations

import logging
import socket
import threading
from collections.abc import Callable

import viser

from workbench.gui.camera import obstacle_boxes, robot_points, view
from workbench.gui.handshake import guarded_viser_server
from workbench.gui.panels import PANELS, Panel
from workbench.gui.preview import ScenePreview
from workbench.gui.state import Workspace
from workbench.server.access import Access
from workbench.server.engine import Engine

log = logging.getLogger("workbench.gui")

GUI_STEPS = ("kinematics", "allowed collisions", "batch checks")
"""The preparation steps the workbench itself needs (poses, a scene's world, the collision
indicator); it opens its panels when they are done, while the rest are still being prepared."""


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
                 api_url: str | None = None, access: Access | None = None,
                 relay_only: Callable[[], bool] = lambda: False):
        """``relay_only()``: answer only the API's ``/gui`` relay (a lab server with users)."""
        self.engine, self.scene_id, self.host, self.port, self.api_url = engine, scene_id, host, port, api_url
        self.relay_only = relay_only
        self.access = Access(None, access.allowed_hosts) if access is not None else Access.for_bind(host, None)
        self.server: viser.ViserServer | None = None
        self.workspace: Workspace | None = None
        self.panels: list[Panel] = []
        self.ready = threading.Event()      # the panels are built
        self.failure: str | None = None      # why they could not be
        self._notice = None
        self._preview: ScenePreview | None = None
        self._stopped = False

    def start(self) -> WorkbenchGui:
        taken = port_taken_message(self.host, self.port)
        if taken:
            raise GuiPortError(taken)
        server = guarded_viser_server(self.access, host=self.host, port=self.port, api_url=self.api_url,
                                      relay_only=self.relay_only, label="Planning Workbench", verbose=False)
        if server.get_port() != self.port:
            got = server.get_port()
            server.stop()
            raise GuiPortError(f"the 3D workbench asked for port {self.port} but viser took {got} "
                               "(the port was taken meanwhile); choose another --gui-port")
        self.server = server
        try:
            self._set_up_scene()
            preparation = getattr(self.engine, "preparation", None)
            if preparation is None or preparation.finished:
                self._open()
            else:
                self._notice = server.gui.add_markdown(self._preparing_text(preparation.status()))
                self._preview = ScenePreview(server.scene, self.engine, self.scene_id)
                self._aim_camera_from(*self._preview.camera())
                preparation.on_change(self._preparation_changed)
                threading.Thread(target=self._open_when_prepared, args=(preparation,), name="gui-open",
                                 daemon=True).start()
        except Exception:
            server.stop()
            raise
        log.info("3D workbench on http://%s:%d/", self.host, self.port)
        return self

    @staticmethod
    def _preparing_text(status: dict) -> str:
        return (f"**{status['description'][0].upper()}{status['description'][1:]}.**  \n"
                "This happens once on a new machine (the compiled kernels are cached). The scene is shown "
                "meanwhile; the panels open when the planner is ready.")

    def _preparation_changed(self, status: dict) -> None:
        notice = self._notice
        if notice is None:
            return
        if status["state"] != "preparing":
            if self.ready.is_set():
                self._notice = None
                notice.remove()
            return
        notice.content = self._preparing_text(status) if not self.ready.is_set() else (
            f"*{status['description'][0].upper()}{status['description'][1:]}; jobs wait for it.*")

    def _open_when_prepared(self, preparation) -> None:
        preparation.wait(GUI_STEPS)
        if self._stopped:
            return
        try:
            import workbench

            workbench.prepare(GUI_STEPS)     # loads what the preparation compiled
            self._open()
        except Exception as error:   # shown in the page and logged; the API keeps running
            log.exception("the 3D workbench could not open scene %s", self.scene_id)
            self.failure = f"the 3D workbench could not open scene {self.scene_id!r}: {error}"
            if self._notice is not None:
                self._notice.content = f"**{self.failure}**"
            return
        if preparation.finished and self._notice is not None:
            self._notice.remove()
            self._notice = None
        else:
            self._preparation_changed(preparation.status())   # the rest of it, in one line

    def _set_up_scene(self) -> None:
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
        server.scene.add_grid("/floor", width=6.0, height=6.0, cell_size=0.25, section_size=1.0, shadow_opacity=0.0)
        server.gui.configure_theme(control_width="large", dark_mode=False)
        if self.api_url:   # relative: at /gui/ they are the API's, on the GUI's own port they lead there
            server.gui.add_markdown("[API documentation](/docs) · [server](/)")

    def _open(self) -> None:
        """Open the scene in the workspace and build the panels (the compiled kernels are ready)."""
        self.workspace = Workspace(self.engine, self.scene_id)
        if self._preview is not None:
            self._preview.remove()
            self._preview = None
        self._aim_camera()
        self.workspace.on("opened", self._aim_camera)
        tabs = self.server.gui.add_tab_group()
        for panel_class in PANELS:
            tab = tabs.add_tab(panel_class.title, icon=panel_class.icon)
            panel = panel_class(self, tab)
            with panel.in_tab():
                panel.build()
            self.panels.append(panel)
        self.ready.set()

    def _aim_camera(self) -> None:
        """Frame the opened scene in every browser, and for the browsers still to come."""
        workspace = self.workspace
        with workspace.lock:
            world, scene = workspace.world, workspace.scene
            points = robot_points(world.robot, workspace.start, world.base_pose)
            boxes = obstacle_boxes(scene, scene.folder)
        position, look_at = view(points, boxes)
        self._aim_camera_from(position, look_at)
        for client in self.server.get_clients().values():
            with client.atomic():
                client.camera.position = tuple(position)
                client.camera.look_at = tuple(look_at)  # after the position: a position alone moves both

    def _aim_camera_from(self, position, look_at) -> None:
        self.server.initial_camera.look_at = tuple(look_at)
        self.server.initial_camera.position = tuple(position)

    def stop(self) -> None:
        self._stopped = True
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
