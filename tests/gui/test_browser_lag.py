"""The growth throttle's measure of a browser's lag: a question each connected browser answers
through viser's public ``local_storage`` round trip. A real page answers at once; a client
that reads nothing (a stuck tab) makes the lag grow until the growth updates wait."""

from __future__ import annotations

import time

import pytest
import viser

from tests.gui.conftest import free_port
from tests.gui.viser_client import WireClient
from workbench.gui.growth import UPDATE_S, BrowserLag, client_backlog


@pytest.fixture
def server():
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    server.scene.add_box("/box", color=(120, 144, 168), dimensions=(0.2, 0.2, 0.2))
    yield server
    server.stop()


def wait_for_clients(server, count: int) -> None:
    deadline = time.monotonic() + 30
    while len(server.get_clients()) < count:
        assert time.monotonic() < deadline, "the client did not connect"
        time.sleep(0.05)


def test_without_browsers_nothing_lags_and_the_thread_stops(server):
    lag = BrowserLag(server, idle_s=0.3)
    assert lag.seconds() == 0.0
    time.sleep(1.0)
    assert lag._thread is None
    assert client_backlog(server) == 0


def test_a_loaded_page_answers_within_a_few_frames(server, browser):
    """A page answers on its next rendered frame; while it loads (its canvas waits seconds
    for assets under software rendering, offline) answers are rare, so the samples start
    after its tenth answer."""
    page = browser.new_page(viewport={"width": 400, "height": 300})
    page.goto(f"http://127.0.0.1:{server.get_port()}/")
    wait_for_clients(server, 1)
    lag = BrowserLag(server)
    deadline = time.monotonic() + 60
    while lag.answers < 10:
        lag.seconds()  # keeps it asking
        assert time.monotonic() < deadline, "the page never answered"
        time.sleep(0.02)
    samples = []
    for _ in range(40):
        samples.append(lag.seconds())
        time.sleep(0.05)
    page.close()
    assert max(samples) < 5 * UPDATE_S, samples


def test_a_client_that_reads_nothing_lags_until_it_is_gone(server):
    """A client speaking viser's protocol that never answers: the question stays open, so the
    lag grows past what ``client_backlog`` lets growth updates through."""
    client = WireClient(server.get_port())
    wait_for_clients(server, 1)
    assert client_backlog(server) == 0  # the first call starts asking
    time.sleep(1.2)
    assert client_backlog(server) >= 10
    client.close()
    deadline = time.monotonic() + 5
    while client_backlog(server) > 0:
        assert time.monotonic() < deadline, "the lag of a closed connection did not end"
        time.sleep(0.05)
