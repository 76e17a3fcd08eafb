"""A lab server in real browsers (workbench/gui/hub.py; docs/security.md#users): each user has
a 3D workbench of their own behind ``/gui/`` (their open scene is nobody else's), a shared
scene opens from its link read-only in another user's workbench, a viewer's Plan is refused
with a message, and the workbenches' loopback ports answer only the server's relay."""

from __future__ import annotations

import httpx
import pytest
import viser
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from tests.gui.conftest import LiveServer
from tests.gui.test_workbench_browser import choose, save_as, tab, wait_text
from workbench.server.store import Store
from workbench.server.users import Users

SERVER_TOKEN = "the-token-of-the-lab-test-server"


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    folder = tmp_path_factory.mktemp("lab")
    (folder / "data").mkdir()
    store = Store(folder / "data")
    users = Users(store)
    tokens = {name: users.add(name, role) for name, role in (("alice", "planner"), ("bob", "planner"),
                                                             ("vera", "viewer"))}
    store.close()
    server = LiveServer(folder, host="127.0.0.2", token=SERVER_TOKEN)
    try:
        server.wait_ready()
        yield server, tokens
    finally:
        server.stop()


def open_workbench(browser, server, token: str, path: str = "/gui/"):
    page = browser.new_context(viewport={"width": 1400, "height": 850}).new_page()
    page.goto(f"{server.url}{path}{'&' if '?' in path else '?'}token={token}")
    page.get_by_role("tab", name="Scene").wait_for(timeout=120_000)
    return page


def test_each_user_has_a_workbench_of_their_own(browser, lab, artefacts):
    server, tokens = lab
    alice = open_workbench(browser, server, tokens["alice"])
    bob = open_workbench(browser, server, tokens["bob"])
    choose(alice, "Scene", "lwr_boxes")
    wait_text(alice, "lwr_boxes (built-in")
    alice.screenshot(path=str(artefacts / "lab_alice.png"))
    bob.wait_for_timeout(1500)
    assert bob.get_by_text("kr16_cell_pillar (built-in").count() == 1     # bob's own open scene is unmoved
    assert bob.get_by_text("lwr_boxes (built-in").count() == 0
    bob.screenshot(path=str(artefacts / "lab_bob.png"))


def test_a_shared_scene_opens_from_its_link_read_only(browser, lab, artefacts):
    server, tokens = lab
    alice = open_workbench(browser, server, tokens["alice"])
    save_as(alice, "alice_cell")
    shared = httpx.put(f"{server.url}/api/scenes/alice_cell/sharing", json={"shared": True},
                       headers={"Authorization": f"Bearer {tokens['alice']}"}).json()
    bob = open_workbench(browser, server, tokens["bob"], shared["links"]["gui"])
    wait_text(bob, "shared by alice, read-only")
    assert bob.get_by_role("button", name="Save", exact=True).is_disabled()
    bob.screenshot(path=str(artefacts / "lab_bob_shared.png"))
    assert httpx.get(f"{server.url}/api/scenes/alice_cell", headers={"Authorization": f"Bearer {tokens['bob']}"}
                     ).json()["owner"] == "alice"


def test_a_viewers_plan_is_refused_with_a_message(browser, lab):
    server, tokens = lab
    vera = open_workbench(browser, server, tokens["vera"])
    tab(vera, "Plan")
    vera.get_by_role("button", name="Plan", exact=True).click()
    wait_text(vera, "is a viewer and may not run jobs")
    jobs = httpx.get(f"{server.url}/api/jobs", headers={"Authorization": f"Bearer {SERVER_TOKEN}"}).json()["data"]
    assert all(job["owner"] != "vera" for job in jobs)


def test_the_workbench_ports_answer_only_the_relay(lab):
    server, _ = lab
    with pytest.raises(InvalidStatus) as refused:
        connect(f"ws://127.0.0.1:{server.gui_port}/", subprotocols=[f"viser-v{viser.__version__}"])
    assert refused.value.response.status_code == 403
    assert httpx.get(server.gui_url + "/").status_code == 403
