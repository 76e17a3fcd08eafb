"""Start-up of the 3D workbench: a taken GUI port is an error that says so (viser itself
would move to another port without telling)."""

from __future__ import annotations

import socket
import subprocess
import sys

import pytest

from workbench.gui.app import GuiPortError, WorkbenchGui, port_taken_message


@pytest.fixture
def taken_port():
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        yield holder.getsockname()[1]


def test_a_taken_port_is_refused_with_a_clear_message(taken_port):
    message = port_taken_message("127.0.0.1", taken_port)
    assert message and f"127.0.0.1:{taken_port}" in message and "--gui-port" in message
    with pytest.raises(GuiPortError, match="cannot listen"):
        WorkbenchGui(engine=None, scene_id="kr16_cell_pillar", port=taken_port).start()


def test_serve_exits_with_the_message_when_the_gui_port_is_taken(taken_port, tmp_path):
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        api_port = probe.getsockname()[1]
    done = subprocess.run([sys.executable, "-m", "workbench.cli", "serve", "--port", str(api_port), "--gui-port",
                           str(taken_port), "--data-dir", str(tmp_path)], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 1
    assert f"the 3D workbench cannot listen on 127.0.0.1:{taken_port}" in done.stderr


def test_a_port_viser_moved_to_is_refused(monkeypatch):
    """The port was free when checked, but viser bound another one (taken meanwhile)."""
    stopped = []

    class MovedServer:
        def __init__(self, host, port, **_):
            self.port = port + 1

        def get_port(self):
            return self.port

        def stop(self):
            stopped.append(True)

    monkeypatch.setattr("workbench.gui.app.viser.ViserServer", MovedServer)
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    with pytest.raises(GuiPortError, match=f"asked for port {port} but viser took {port + 1}"):
        WorkbenchGui(engine=None, scene_id="kr16_cell_pillar", port=port).start()
    assert stopped == [True]
