"""The Roadmaps tab in a real browser: build a roadmap of an editable copy of the KR16 cell,
plan the shown start and goal on it (path drawn, query time shown) and on its saved copy, move
a static obstacle, and see the stale roadmap refused, then re-validated with the dropped edges
named."""

from __future__ import annotations

import httpx
from playwright.sync_api import expect

from tests.gui.test_task_panels_browser import finished_job, newest_id, result_of
from tests.gui.test_workbench_browser import (
    PATH_RED,
    canvas_pixels,
    choose,
    field,
    near,
    open_gui,
    row_inputs,
    save_as,
    tab,
    type_into,
    wait_text,
)

COPY = "roadmap_cell"


def test_plan_on_a_roadmap_then_on_a_stale_one_re_validated(browser, live_server, artefacts):
    page = open_gui(browser, live_server)
    save_as(page, COPY)
    tab(page, "Roadmaps")
    before = canvas_pixels(page, artefacts / "40_roadmap_none.png")

    previous = newest_id(live_server)
    page.get_by_role("button", name="Build roadmap").click()
    built = finished_job(live_server, previous)
    assert built["state"] == "succeeded" and built["kind"] == "roadmap", built
    wait_text(page, f"roadmap {built['id'][:8]} built")

    page.get_by_role("button", name="Plan on this roadmap").click()
    job = finished_job(live_server, built["id"])
    result = result_of(live_server, job)
    assert job["state"] == "succeeded" and job["params"]["roadmap"] == built["id"], job
    assert result["status"] == "success", result["message"]
    wait_text(page, f"in {1000 * result['planning_time_s']:.1f} ms")
    wait_text(page, "no re-validation: the roadmap matched the scene")
    page.wait_for_timeout(1000)
    pixels = canvas_pixels(page, artefacts / "41_roadmap_path.png")
    assert near(pixels, PATH_RED, 40).sum() > near(before, PATH_RED, 40).sum() + 50, "no path on the canvas"
    page.get_by_role("button", name="Play roadmap path").click()

    type_into(row_inputs(page, "Save as (file name)").first, "cell")
    page.get_by_role("button", name="Save roadmap").click()
    wait_text(page, "saved as cell.npz")
    page.get_by_role("button", name="Plan on this roadmap").click()  # the saved copy stands for its job
    job = finished_job(live_server, job["id"])
    assert job["state"] == "succeeded" and job["params"]["roadmap"] == built["id"], job

    tab(page, "Scene")
    choose(page, "Obstacle", "pillar")
    position = field(page, "Position (m)")
    expect(position).not_to_have_value("")
    type_into(position, "0.8, " + position.input_value().split(", ", 1)[1])
    wait_text(page, "changed pillar")
    tab(page, "Roadmaps")
    page.get_by_role("button", name="Plan on this roadmap").click()
    stale = finished_job(live_server, job["id"])
    assert stale["state"] == "failed" and "is stale" in stale["error"], stale
    wait_text(page, "were added or moved")

    page.get_by_label("Re-validate a stale roadmap").check()
    page.get_by_role("button", name="Plan on this roadmap").click()
    job = finished_job(live_server, stale["id"])
    assert job["state"] == "succeeded" and job["params"]["revalidate"] is True, job
    result = result_of(live_server, job)
    note = next(n for n in result["details"]["roadmap"]["notes"] if n.startswith("re-validated"))
    assert "['pillar']" in note
    wait_text(page, note)
    page.wait_for_timeout(1000)
    page.screenshot(path=str(artefacts / "42_roadmap_revalidated.png"))
    page.close()
    assert httpx.get(f"{live_server.url}/api/scenes/{COPY}", timeout=10).json()["scene"]["obstacles"][2]["position"][0] == 0.8
