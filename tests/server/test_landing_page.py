"""The landing page in a real browser (Debian's chromium driven by Playwright): it shows the
server's state and the recent jobs with their results. (``browser``: tests/conftest.py.)"""

from __future__ import annotations

import httpx

from tests.server.api_fixtures import SCENE, WAIT_S, ThreadedServer, wait_for
from workbench.server.api import Settings, create_app


def test_landing_page_lists_jobs_and_their_results(browser, tmp_path):
    settings = Settings(data_dir=tmp_path / "data", max_concurrent_jobs=1, warmup=False, gui_port=1, worker_niceness=0)
    with ThreadedServer(create_app(settings)) as server, httpx.Client(base_url=server.url, timeout=10) as http:
        job = http.post("/api/jobs", json={"kind": "plan", "scene": SCENE, "params": {"time_limit": 2.0}}).json()
        wait_for(lambda: http.get(f"/api/jobs/{job['id']}").json()["state"] == "succeeded", timeout=WAIT_S)
        page = browser.new_page(viewport={"width": 1200, "height": 700})
        page.goto(server.url + "/")
        page.wait_for_selector("#jobs td.state-succeeded", timeout=15_000)
        row = page.inner_text("#jobs tr")
        assert "plan" in row and SCENE in row and "succeeded" in row and "success, length" in row
        page.wait_for_function("!document.getElementById('engine-status').textContent.includes('checking')")
        assert "workers ready" in page.inner_text("#engine-status")
        assert "not started" in page.inner_text("#gui-status")  # no 3D GUI on port 1
        assert page.get_attribute("a[href='/docs']", "href") == "/docs"
        page.screenshot(path=str(tmp_path / "landing.png"), full_page=True)
        assert (tmp_path / "landing.png").stat().st_size > 5_000
        page.close()
