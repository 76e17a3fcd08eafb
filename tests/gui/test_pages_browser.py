"""The server's own pages in a real browser, offline (no CDN is reachable here): ``/docs`` (Swagger
UI) renders the API's OpenAPI 3.1 document with its operations, and neither it nor the landing
page nor the 3D workbench logs a console error or fails to load a resource. (``/redoc`` is not offered: ReDoc fetches
its logo from a CDN.)"""

from __future__ import annotations

import pytest


def _collect_problems(page) -> list[str]:
    problems: list[str] = []
    page.on("console", lambda message: problems.append(f"console {message.type}: {message.text}")
            if message.type == "error" else None)
    page.on("requestfailed", lambda request: problems.append(f"failed: {request.url} {request.failure}"))
    page.on("response", lambda response: problems.append(f"{response.status}: {response.url}")
            if response.status >= 400 else None)
    return problems


@pytest.mark.parametrize("path, rendered", [
    ("/docs", ".opblock-summary-path"),         # one row per operation
    ("/", "#engine-status"),
    ("/gui/", "role=tab[name='Scene']"),      # the 3D workbench through the API's door
])
def test_a_page_renders_without_errors(browser, live_server, artefacts, path, rendered):
    page = browser.new_context().new_page()
    problems = _collect_problems(page)
    page.goto(live_server.url + path)
    page.locator(rendered).first.wait_for(timeout=60_000)
    page.wait_for_timeout(1500)
    page.screenshot(path=str(artefacts / f"page_{path.strip('/') or 'landing'}.png"))
    if path == "/docs":
        operations = page.locator(".opblock-summary-path").all_inner_texts()
        assert "/api/jobs" in operations and "/api/scenes/{scene_id}" in operations
        assert page.get_by_text("Unable to render this definition").count() == 0
    if path == "/":
        page.get_by_text("workers ready").first.wait_for(timeout=30_000)
    assert problems == []
