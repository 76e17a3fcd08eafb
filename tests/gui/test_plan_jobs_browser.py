"""Plan jobs as the Plan tab shows them, in a real browser against a live ``workbench serve``
(one worker): a big tree that timed out is drawn within the drawing's budget and never sent
whole to a new page, Clear removes it, a plan queued behind a busy worker says what it waits
for, Cancel reads plainly and empties the progress bar, a timeout does not read "succeeded",
a path length carries its unit, and the path slider refuses a position beyond the goal."""

from __future__ import annotations

import time

import httpx
from playwright.sync_api import expect

from tests.gui.test_scene_change_browser import live_nodes
from tests.gui.test_workbench_browser import WAIT_MS, choose, field, latest_job, open_gui, tab, type_into, wait_text
from tests.gui.viser_client import WireClient
from workbench.gui.growth import EDGE_BUDGET

# one tree that never aims at the goal and joins it only from within 2 units (2 cm): it grows
# until the time limit (with the default step it can reach the goal by chance in a few dozen edges)
NO_GOAL_BIAS = '{"goal_bias": 0, "step_size": 2}'
EDGE_BYTES = 2 * 3 * 4              # a line segment: two float32 points
TREE_S = 6                          # tens of thousands of edges on a shared two-core machine


def finished_job(live_server, previous: str | None, timeout: float = WAIT_MS / 1000) -> dict:
    """The newest job once it is not ``previous`` and has ended."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        job = latest_job(live_server)
        if job is not None and job["id"] != previous and job["state"] in ("succeeded", "failed", "cancelled"):
            return job
        time.sleep(0.2)
    raise AssertionError(f"no job after {previous} ended within {timeout:g} s")


def wait_ended(live_server, job_id: str, timeout: float = 60.0) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        job = httpx.get(f"{live_server.url}/api/jobs/{job_id}", timeout=10).json()
        if job["state"] in ("succeeded", "failed", "cancelled"):
            return job
        time.sleep(0.2)
    raise AssertionError(f"job {job_id} did not end within {timeout:g} s")


def graph_sent_to_a_new_page(live_server) -> tuple[int, set[str], float]:
    """Line segments of the Plan tab's graph a new page is sent, its graph nodes, and how
    many seconds the whole replay took."""
    client = WireClient(live_server.gui_port)
    try:
        messages, seconds = client.replay()
    finally:
        client.close()
    nodes = {node for node in live_nodes(messages) if node.startswith("/plan/graph/")}
    segments = 0
    for message in messages:
        if message["type"] == "LineSegmentsMessage" and message["name"] in nodes:
            segments += message["props"]["points"]["nbytes"] // EDGE_BYTES
    return segments, nodes, seconds


def progress_value(page) -> float:
    """The visible tab's progress bar, in per cent (an empty bar has no size: found by its frame)."""
    bar = page.locator(".mantine-Progress-root:visible").first.get_by_role("progressbar")
    return float(bar.get_attribute("aria-valuenow"))


def test_big_trees_queues_cancels_and_outcomes_read_plainly(browser, live_server, artefacts):
    page = open_gui(browser, live_server)
    tab(page, "Plan")
    choose(page, "Planner", "rdt-classic")
    page.get_by_label("Bidirectional").uncheck()
    page.wait_for_timeout(80)   # viser's client: one 50 ms throttle for every input (see type_into)
    type_into(field(page, "Planner options (JSON)"), NO_GOAL_BIAS)
    type_into(field(page, "Time limit (s)"), str(TREE_S))
    page.get_by_label("Time-parameterise").uncheck()
    page.wait_for_timeout(80)

    # a big tree that timed out: told as a timeout, drawn within the budget
    previous = (latest_job(live_server) or {}).get("id")
    page.get_by_role("button", name="Plan", exact=True).click()
    job = finished_job(live_server, previous)
    assert job["params"]["options"] == {"goal_bias": 0, "step_size": 2} and not job["params"]["bidirectional"], \
        job["params"]   # typed just before Plan: still taken
    result = httpx.get(f"{live_server.url}/api/jobs/{job['id']}/result", timeout=10).json()
    assert result["status"] == "timeout" and result["graph_edges"] > 2 * EDGE_BUDGET, (result["status"],
                                                                                        result["graph_edges"])
    wait_text(page, f"plan {job['id'][:8]} timed out without a path after {TREE_S} s (the time limit)")
    wait_text(page, f"of {result['graph_edges']:,} edges")
    assert page.get_by_text("succeeded: timeout").count() == 0
    page.screenshot(path=str(artefacts / "40_big_tree_timeout.png"))
    segments, nodes, replay_s = graph_sent_to_a_new_page(live_server)
    assert 0 < segments <= EDGE_BUDGET < result["graph_edges"], (segments, result["graph_edges"])
    started = time.monotonic()
    second = open_gui(browser, live_server)   # a new page: how long until it answers a click
    opened = time.monotonic()
    tab(second, "Plan")
    wait_text(second, "timed out without a path")
    answered = time.monotonic()
    second.close()
    (artefacts / "40_new_page_after_big_tree.txt").write_text(
        f"tree: {result['graph_vertices']:,} vertices, {result['graph_edges']:,} edges; sent to a new page: "
        f"{segments:,} segments in {len(nodes)} graph nodes, replay {replay_s:.2f} s; page open "
        f"{opened - started:.2f} s, Plan tab answered {answered - opened:.2f} s later\n")

    # Clear: nothing of the tree is drawn or sent any more
    page.get_by_role("button", name="Clear trees and path").click()
    wait_text(page, "no plan yet")
    segments, nodes, _ = graph_sent_to_a_new_page(live_server)
    assert segments == 0 and not nodes, (segments, nodes)
    started = time.monotonic()
    second = open_gui(browser, live_server)   # the same without a tree: what the figures above compare with
    opened = time.monotonic()
    tab(second, "Plan")
    wait_text(second, "no plan yet")
    with (artefacts / "40_new_page_after_big_tree.txt").open("a") as figures:
        figures.write(f"after Clear: page open {opened - started:.2f} s, Plan tab answered "
                      f"{time.monotonic() - opened:.2f} s later\n")
    second.close()

    # queued behind a busy worker: the tab says what the plan waits for; Cancel reads plainly
    blocker = httpx.post(f"{live_server.url}/api/jobs", timeout=30, json={
        "kind": "plan", "params": {"planner": "rdt-classic", "bidirectional": False,
                                   "options": {"goal_bias": 0.0}, "time_limit": 30.0}}).json()
    try:
        page.get_by_role("button", name="Plan", exact=True).click()
        wait_text(page, "waiting for a free worker (1 of 1 busy)")
        page.screenshot(path=str(artefacts / "41_waiting_for_a_worker.png"))
        queued = latest_job(live_server)
        page.get_by_role("button", name="Cancel", exact=True).click()
        wait_text(page, f"plan {queued['id'][:8]} cancelled")
        assert page.get_by_text("result was discarded").count() == 0
        expect(page.get_by_role("button", name="Plan", exact=True)).to_be_enabled()
        assert progress_value(page) == 0.0
    finally:
        httpx.post(f"{live_server.url}/api/jobs/{blocker['id']}/cancel", timeout=10)
    assert wait_ended(live_server, blocker["id"])["state"] == "cancelled"

    # a plan that finds its path: the outcome in words, the length with its unit
    type_into(field(page, "Planner options (JSON)"), "{}")
    page.get_by_label("Bidirectional").check()
    choose(page, "Planner", "rdt-connect")
    previous = (latest_job(live_server) or {}).get("id")
    page.get_by_role("button", name="Plan", exact=True).click()
    job = finished_job(live_server, previous)
    assert job["state"] == "succeeded"
    wait_text(page, f"plan {job['id'][:8]} found a path in")
    expect(page.get_by_text("path length").first).to_contain_text("units of 1 cm over")
    assert progress_value(page) == 100.0
    position = field(page, "Path position")   # the playback slider's box: refused, never clamped
    shown = position.input_value()
    type_into(position, "5")
    wait_text(page, f"Not applied: Path position 5 is more than 1 (0 is the start, 1 the goal); still {shown}")
    expect(position).to_have_value(shown)
    page.screenshot(path=str(artefacts / "42_path_with_unit.png"))
    page.close()
