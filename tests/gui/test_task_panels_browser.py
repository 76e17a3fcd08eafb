"""The Grasps and Tasks tabs in a real browser: RDTPRM on the cylinder's grasp set with every
goal coloured by its fate, and task 4 of the workshop planned through its via with the
per-segment table. One live server (opened on the grasp scene; the task test opens the
workshop from the Scene tab)."""

from __future__ import annotations

import json
import time

import httpx
import numpy as np
import pytest
from playwright.sync_api import expect

from tests.gui.conftest import LiveServer
from tests.gui.test_workbench_browser import (
    PATH_RED,
    WAIT_MS,
    canvas_pixels,
    choose,
    field,
    near,
    open_gui,
    tab,
    type_into,
    wait_text,
)

NOT_REACHED_AMBER = np.array([240, 170, 0])
def lime(pixels: np.ndarray) -> np.ndarray:
    """Reached goals' lime (100, 220, 0), as the thin skeleton lines come out (about 196, 222,
    84): unlike every tree colour, the robot, the obstacles and the grid."""
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    return (g > 170) & (r > 90) & (g - r >= 15) & (g - b > 100)


FINAL = ("succeeded", "failed", "cancelled", "interrupted")


@pytest.fixture(scope="module")
def grasp_server(tmp_path_factory):
    server = LiveServer(tmp_path_factory.mktemp("serve-grasps"), scene="justin_grasp_cylinder")
    try:
        server.wait_ready()
        yield server
    finally:
        server.stop()


def finished_job(server, previous: str | None) -> dict:
    """The newest job once it is another than ``previous`` and has finished."""
    deadline = time.time() + WAIT_MS / 1000
    job = None
    while time.time() < deadline:
        jobs = httpx.get(f"{server.url}/api/jobs?limit=1", timeout=10).json()["data"]
        job = jobs[0] if jobs else None
        if job is not None and job["id"] != previous and job["state"] in FINAL:
            return job
        time.sleep(0.3)
    raise AssertionError(f"no new job finished in time: {job}")


def newest_id(server) -> str | None:
    jobs = httpx.get(f"{server.url}/api/jobs?limit=1", timeout=10).json()["data"]
    return jobs[0]["id"] if jobs else None


def result_of(server, job: dict) -> dict:
    return httpx.get(f"{server.url}/api/jobs/{job['id']}/result", timeout=10).json()


def test_rdtprm_colours_every_goal_by_its_fate(browser, grasp_server, artefacts):
    page = open_gui(browser, grasp_server)
    tab(page, "Grasps")
    wait_text(page, "15 goal(s) in scene justin_grasp_cylinder")
    before = canvas_pixels(page, artefacts / "20_grasps_ghosted.png")
    lime_before, red_before = lime(before).sum(), near(before, PATH_RED, 40).sum()
    amber_before = near(before, NOT_REACHED_AMBER, 30).sum()

    previous = newest_id(grasp_server)
    page.get_by_role("button", name="Run rdtprm").click()
    job = finished_job(grasp_server, previous)
    assert job["state"] == "succeeded" and job["params"]["planner"] == "rdtprm", job
    result = result_of(grasp_server, job)
    fates = [goal["fate"] for goal in result["details"]["goals"]]
    assert result["status"] == "success" and len(fates) == 15 and "reached" in fates
    counts = {fate: fates.count(fate) for fate in ("reached", "dropped", "not_reached")}
    wait_text(page, f"{counts['reached']} reached · {counts['dropped']} dropped · {counts['not_reached']} not reached")
    page.wait_for_timeout(1500)
    pixels = canvas_pixels(page, artefacts / "21_connect_break_fates.png")
    if counts["not_reached"]:  # the goals sit close together: the many amber ones hide the one reached
        assert near(pixels, NOT_REACHED_AMBER, 30).sum() > amber_before + 50, "goals not reached are not amber"
    assert near(pixels, PATH_RED, 40).sum() > red_before + 50, "no path to the chosen goal on the canvas"

    choose(page, "RDTPRM mode", "connect-all")
    qualities = [round(0.1 * ((7 * i) % 15), 1) for i in range(15)]   # distinct, not in the goals' order
    type_into(field(page, "Goal qualities (JSON)"), json.dumps(qualities))
    previous = job["id"]
    page.get_by_role("button", name="Run rdtprm").click()
    job = finished_job(grasp_server, previous)
    result = result_of(grasp_server, job)
    fates = [goal["fate"] for goal in result["details"]["goals"]]
    assert job["state"] == "succeeded" and result["details"]["mode"] == "connect-all", job
    assert job["params"]["options"]["qualities"] == qualities
    reached = [goal["index"] for goal in result["details"]["goals"] if goal["fate"] == "reached"]
    wait_text(page, f"{len(reached)} reached · {fates.count('dropped')} dropped")
    assert result["goal_index"] == max(reached, key=lambda index: qualities[index])  # the best reached goal
    expect(page.get_by_role("columnheader", name="quality")).to_be_visible()
    best = page.get_by_role("row").filter(has=page.get_by_role("cell", name=str(result["goal_index"]), exact=True))
    expect(best.first).to_contain_text(f"{qualities[result['goal_index']]:g}")
    other = next(index for index in reached if index != result["goal_index"])
    choose(page, "Grasp goal", f"goal {other}: reached")
    page.get_by_role("button", name="Play grasp path").click()
    page.wait_for_timeout(2500)
    pixels = canvas_pixels(page, artefacts / "22_connect_all_fates.png")
    page.screenshot(path=str(artefacts / "22_connect_all_panel.png"))
    page.close()
    assert lime(pixels).sum() > lime_before + 100, "reached goals are not lime"
    assert near(pixels, PATH_RED, 40).sum() > red_before + 50, "no path to the picked goal on the canvas"


def test_a_task_runs_through_its_via_with_a_segment_table(browser, grasp_server, artefacts):
    page = open_gui(browser, grasp_server)
    choose(page, "Scene", "justin_workshop")
    tab(page, "Tasks")
    choose(page, "Task", "4_shelf_box")
    wait_text(page, "1 intermediate configuration(s)")
    page.wait_for_timeout(1000)
    canvas_pixels(page, artefacts / "30_task_ghosts.png")

    previous = newest_id(grasp_server)
    page.get_by_role("button", name="Run task").click()
    job = finished_job(grasp_server, previous)
    result = result_of(grasp_server, job)
    assert job["state"] == "succeeded" and job["params"]["task"] == "4_shelf_box", job
    segments = result["details"]["segments"]
    assert result["status"] == "success" and [s["name"] for s in segments] == ["start → via 1", "via 1 → goal"]
    for segment in segments:
        wait_text(page, f"{1000 * segment['planning_time_s']:.1f}")
    wait_text(page, f"{segments[0]['collision_checks']}")
    page.wait_for_timeout(1000)
    page.screenshot(path=str(artefacts / "31_task_divided.png"))

    page.get_by_label("Divided at the vias").uncheck()
    page.get_by_role("button", name="Run task").click()
    job = finished_job(grasp_server, job["id"])
    result = result_of(grasp_server, job)
    assert job["state"] == "succeeded" and "segments" not in result["details"], result["details"]
    wait_text(page, "start → goal (undivided)")
    page.wait_for_timeout(1000)
    page.screenshot(path=str(artefacts / "32_task_undivided.png"))
    page.close()
