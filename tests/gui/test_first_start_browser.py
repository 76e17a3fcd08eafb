"""A machine's first ``workbench serve`` (an empty compile cache), in a real browser: the API
answers while the compiled kernels are prepared, the 3D workbench shows the scene and the
preparation's progress at once, a plan job submitted meanwhile says what it waits for and then
succeeds, and the panels open when the steps they need are prepared (docs/gui.md, "First start")."""

from __future__ import annotations

import os
import time

import httpx

from tests.gui.conftest import START_S, LiveServer
from tests.gui.test_workbench_browser import canvas_pixels, obstacle_blue, robot_orange
from tests.server.api_fixtures import parse_sse


def test_a_first_start_shows_the_scene_at_once_and_the_panels_when_the_planner_is_ready(browser, tmp_path, artefacts):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), WORKBENCH_CACHE=str(tmp_path / "cache"))
    server = LiveServer(tmp_path / "serve", env=env)
    try:
        health = server.wait_answering()
        assert health["engine"]["preparation"]["state"] == "preparing"     # a cold cache compiles for tens of s
        job = httpx.post(f"{server.url}/api/jobs", json={"kind": "plan", "scene": "kr16_cell_pillar"},
                         timeout=10).json()

        page = browser.new_page(viewport={"width": 1400, "height": 850})
        page.goto(server.gui_url + "/")
        page.get_by_text("Preparing the planner").first.wait_for(timeout=60_000)
        page.wait_for_timeout(2500)   # the first frames of the software renderer
        preparing = canvas_pixels(page, artefacts / "first_start_preparing.png")
        page.screenshot(path=str(artefacts / "first_start_preparing_page.png"))
        preparation = httpx.get(f"{server.url}/api/health", timeout=10).json()["engine"]["preparation"]
        if "batch checks" not in [step["name"] for step in preparation["reports"]]:
            assert page.get_by_role("tab", name="Scene").count() == 0    # no panels before the steps they need
        assert robot_orange(preparing).sum() > 2000 and obstacle_blue(preparing).sum() > 2000   # the scene, drawn

        page.get_by_role("tab", name="Scene").wait_for(timeout=START_S * 1000)
        # the panels open once their steps are done; the notice stays, one line, until all are
        page.get_by_text("Preparing the planner").first.wait_for(state="detached", timeout=START_S * 1000)
        page.wait_for_timeout(1500)
        page.screenshot(path=str(artefacts / "first_start_ready.png"))
        assert robot_orange(canvas_pixels(page, artefacts / "first_start_ready_canvas.png")).sum() > 2000

        deadline = time.monotonic() + START_S
        while httpx.get(f"{server.url}/api/jobs/{job['id']}", timeout=10).json()["state"] in ("queued", "running"):
            assert time.monotonic() < deadline, "the job queued during the preparation never finished"
            time.sleep(0.2)
        with httpx.stream("GET", f"{server.url}/api/jobs/{job['id']}/events", timeout=10) as stream:
            events = parse_sse(stream.iter_lines())
        reasons = [event["data"]["reason"] for event in events if event["event"] == "waiting"]
        assert reasons and reasons[0].startswith("waiting: preparing the planner")
        result = httpx.get(f"{server.url}/api/jobs/{job['id']}/result", timeout=10).json()
        assert result["status"] == "success" and result["planning_time_s"] < 1.0
        ready = httpx.get(f"{server.url}/api/health", timeout=10).json()
        assert ready["engine"]["preparation"]["state"] == "ready" and ready["engine"]["preparation"]["first_run"]
        assert ready["gui"]["ready"] and ready["gui"]["message"] is None
    finally:
        server.stop()
