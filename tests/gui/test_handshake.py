"""The 3D workbench's port refuses what the API refuses: a foreign Host (DNS rebinding) on any
request, a foreign Origin (another site's page, or this host on another port) on a websocket;
a page of another origin in a real browser cannot open the websocket, the GUI's own page can."""

from __future__ import annotations

import http.server
import threading

import httpx
import pytest
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from tests.gui.conftest import free_port
from workbench.gui.handshake import guarded_viser_server
from workbench.server.access import Access


@pytest.fixture(scope="module")
def gui_port():
    port = free_port()
    server = guarded_viser_server(Access.for_bind("127.0.0.1", None), "127.0.0.1", port, verbose=False)
    yield port
    server.stop()


def test_a_foreign_host_header_is_refused_on_loopback(gui_port):
    refused = httpx.get(f"http://127.0.0.1:{gui_port}/", headers={"Host": f"evil.com:{gui_port}"})
    assert refused.status_code == 400 and "Host header" in refused.text
    assert httpx.get(f"http://127.0.0.1:{gui_port}/").status_code == 200


@pytest.mark.parametrize("origin", ["http://evil.com", "null", "http://127.0.0.1:1", "http://localhost.evil.com"])
def test_a_websocket_from_a_foreign_origin_is_refused(gui_port, origin):
    with pytest.raises(InvalidStatus) as refused:
        connect(f"ws://127.0.0.1:{gui_port}/", origin=origin, open_timeout=10)
    assert refused.value.response.status_code == 403


def test_a_websocket_with_a_foreign_host_is_refused(gui_port):
    with pytest.raises(InvalidStatus) as refused:
        connect(f"ws://127.0.0.1:{gui_port}/", additional_headers={"Host": "evil.com"}, open_timeout=10)
    assert refused.value.response.status_code == 400


@pytest.mark.parametrize("origin", [None, "http://127.0.0.1:{port}"])
def test_a_websocket_from_the_gui_itself_opens(gui_port, origin):
    origin = None if origin is None else origin.format(port=gui_port)
    with connect(f"ws://127.0.0.1:{gui_port}/", origin=origin, subprotocols=["viser-v1"], open_timeout=10):
        pass


class _Page(http.server.BaseHTTPRequestHandler):
    html = b""

    def do_GET(self):
        self.send_response(200)
        self.send_header("Content-Type", "text/html")
        self.send_header("Content-Length", str(len(self.html)))
        self.end_headers()
        self.wfile.write(self.html)

    def log_message(self, *args):
        pass


_PROBE = """<script>
window.outcome = new Promise(resolve => {
  const socket = new WebSocket("ws://127.0.0.1:%d/", "viser-v1");
  socket.onopen = () => { resolve("open"); socket.close(); };
  socket.onerror = () => resolve("refused");
});
</script>"""


def test_a_page_of_another_origin_cannot_open_the_websocket_in_a_browser(gui_port, browser):
    page_port = free_port()
    _Page.html = (_PROBE % gui_port).encode()
    foreign = http.server.ThreadingHTTPServer(("127.0.0.1", page_port), _Page)
    threading.Thread(target=foreign.serve_forever, daemon=True).start()
    try:
        page = browser.new_page()
        page.goto(f"http://127.0.0.1:{page_port}/")  # same host, another port: another origin
        assert page.evaluate("window.outcome") == "refused"
        page.goto(f"http://127.0.0.1:{gui_port}/")  # the GUI's own page
        page.evaluate(_PROBE.removeprefix("<script>").removesuffix("</script>") % gui_port)
        assert page.evaluate("window.outcome") == "open"
        page.close()
    finally:
        foreign.shutdown()
