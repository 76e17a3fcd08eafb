"""The 3D workbench has no access control of its own, so it never listens beyond loopback."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from workbench.cli import main
from workbench.server.api.config import Settings


@pytest.mark.parametrize("host", ["127.0.0.1", "localhost", "::1"])
def test_loopback_gui_hosts_are_accepted(host):
    assert Settings(gui_host=host).gui_host == host


@pytest.mark.parametrize("host", ["0.0.0.0", "192.0.2.7", "::"])
def test_other_gui_hosts_are_refused_with_the_reason(host):
    with pytest.raises(ValidationError, match="only loopback"):
        Settings(gui_host=host)


def test_serve_refuses_a_gui_host_off_loopback_before_listening(monkeypatch, capsys, tmp_path):
    monkeypatch.setenv("WORKBENCH_GUI_HOST", "0.0.0.0")
    assert main(["serve", "--data-dir", str(tmp_path), "--port", "1"]) == 1
    assert "only loopback" in capsys.readouterr().err
