"""The Explore tab in a real browser: a scan along a polyline typed into the panel, run as an
engine job, and the sensed voxels appearing on the canvas while it runs."""

from __future__ import annotations

import time

import httpx
import numpy as np

from tests.gui.test_workbench_browser import (
    WAIT_MS,
    canvas_pixels,
    latest_job,
    near,
    open_gui,
    row_inputs,
    tab,
    type_into,
)

FREE_BLUE = np.array([120, 190, 255])
LINE = "[[1.2, 0.8, 1.6], [1.2, -0.8, 1.6], [1.2, -0.8, 1.3], [1.2, 0.8, 1.3]]"   # ~70 poses at 5 cm


def test_voxels_appear_during_a_scan(browser, live_server, artefacts):
    page = open_gui(browser, live_server)
    tab(page, "Explore")
    before = near(canvas_pixels(page, artefacts / "10_before_scan.png"), FREE_BLUE, 30).sum()
    type_into(row_inputs(page, "Polyline (JSON, m)").first, LINE)
    type_into(row_inputs(page, "Pose spacing (m)").first, "0.05")
    page.get_by_role("button", name="Run scan").click()
    seen_during, deadline, job = [], time.time() + WAIT_MS / 1000 * 4, None
    while time.time() < deadline:
        job = latest_job(live_server)
        if job is not None and job["kind"] == "scan":
            pixels = canvas_pixels(page, artefacts / f"10_during_{len(seen_during):02d}.png")
            seen_during.append((job["state"], int(near(pixels, FREE_BLUE, 30).sum())))
            if job["state"] in ("succeeded", "failed", "cancelled", "interrupted"):
                break
        time.sleep(0.5)
    assert job is not None and job["kind"] == "scan" and job["state"] == "succeeded", job
    result = httpx.get(f"{live_server.url}/api/jobs/{job['id']}/result", timeout=10).json()
    assert result["reached"] >= 5
    page.get_by_text("scan done").first.wait_for(timeout=WAIT_MS)
    page.wait_for_timeout(1500)
    after = near(canvas_pixels(page, artefacts / "10_after_scan.png"), FREE_BLUE, 30).sum()
    page.close()
    assert after > before + 2000, f"free voxels did not appear: {before} -> {after} pixels"
    running = [count for state, count in seen_during if state == "running"]
    assert any(before + 500 < count < after - 500 for count in running), \
        f"no voxels drawn while the scan ran: {seen_during}"
