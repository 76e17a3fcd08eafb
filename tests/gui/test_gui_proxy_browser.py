"""The 3D workbench behind the API's door (``/gui/``, workbench/server/api/gui_proxy.py), from a
"remote" address: the API bound to 127.0.0.2 (an address of the loopback device that the
server treats like any other) with a token, the GUI's own viser port on 127.0.0.1. A browser
without the token gets neither the page nor the websocket; with ``/gui/?token=`` it plans
through the one origin; a page of another origin cannot open the websocket."""

from __future__ import annotations

import http.server
import threading

import httpx
import pytest
import viser
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from tests.gui.conftest import LiveServer

TOKEN = "token-of-the-gui-proxy-test"


@pytest.fixture(scope="module")
def remote_server(tmp_path_factory):
    server = LiveServer(tmp_path_factory.mktemp("proxy"), host="127.0.0.2", token=TOKEN)
    try:
        server.wait_ready()
        yield server
    finally:
        server.stop()


def socket_url(server) -> str:
    return server.url.replace("http://", "ws://") + "/gui"


def test_no_token_no_page_and_no_websocket(remote_server):
    assert httpx.get(remote_server.url + "/gui/").status_code == 401
    with pytest.raises(InvalidStatus) as refused:
        connect(socket_url(remote_server), subprotocols=[f"viser-v{viser.__version__}"])
    assert refused.value.response.status_code == 403
    # with the token the relay opens, and viser answers through it
    with connect(socket_url(remote_server) + f"?token={TOKEN}", subprotocols=[f"viser-v{viser.__version__}"],
                 max_size=None) as socket:
        assert isinstance(socket.recv(timeout=10), bytes)


def test_a_foreign_origin_cannot_open_the_websocket(remote_server):
    with pytest.raises(InvalidStatus) as refused:
        connect(socket_url(remote_server) + f"?token={TOKEN}", subprotocols=[f"viser-v{viser.__version__}"],
                additional_headers={"Origin": "http://127.0.0.2:9"})
    assert refused.value.response.status_code == 403


def test_a_remote_browser_plans_through_the_one_origin(browser, remote_server, artefacts):
    page = browser.new_context(viewport={"width": 1400, "height": 850}).new_page()
    page.goto(f"{remote_server.url}/gui/?token={TOKEN}")
    page.get_by_role("tab", name="Scene").wait_for(timeout=60_000)
    page.get_by_role("tab", name="Plan").click()
    page.get_by_role("button", name="Plan", exact=True).click()
    page.get_by_text("found a path in").first.wait_for(timeout=60_000)
    page.screenshot(path=str(artefacts / "gui_through_the_api_port.png"))
    # the page's links lead to this server, through the same door
    docs = page.get_by_role("link", name="API documentation")
    assert docs.get_attribute("href") == "/docs"
    # a second tab of the same browser has the cookie; a new browser context has not
    again = page.context.new_page()
    again.goto(f"{remote_server.url}/gui/")
    again.get_by_role("tab", name="Scene").wait_for(timeout=60_000)
    stranger = browser.new_context().new_page()
    stranger.goto(f"{remote_server.url}/gui/")
    assert "access token" in stranger.content()


def test_the_gui_port_sends_other_paths_to_the_api(remote_server):
    moved = httpx.get(remote_server.gui_url + "/docs", follow_redirects=False)
    assert moved.status_code == 307 and moved.headers["location"] == remote_server.url + "/docs"


class _ForeignPage(http.server.BaseHTTPRequestHandler):
    target = ""

    def do_GET(self):
        body = (f"<script>const s = new WebSocket('{self.target}', ['viser-v{viser.__version__}']);"
                "s.onopen = () => document.title = 'open'; s.onerror = () => document.title = 'refused';"
                "</script>").encode()
        self.send_response(200)
        self.send_header("Content-Type", "text/html")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


def test_a_page_of_another_site_cannot_reach_the_relay_even_with_the_cookie(browser, remote_server):
    page = browser.new_context().new_page()
    page.goto(f"{remote_server.url}/gui/?token={TOKEN}")     # the browser now holds the cookie
    _ForeignPage.target = socket_url(remote_server)
    foreign = http.server.HTTPServer(("127.0.0.1", 0), _ForeignPage)
    threading.Thread(target=foreign.serve_forever, daemon=True).start()
    try:
        other = page.context.new_page()
        other.goto(f"http://127.0.0.1:{foreign.server_port}/")
        other.wait_for_function("document.title !== ''", timeout=20_000)
        assert other.title() == "refused"
    finally:
        foreign.shutdown()
