"""The README's screenshots of the 3D workbench: ``python -m workbench.gui.screenshots DIR``
writes ``gui_tree_growing.png`` (two RDT-connect trees growing on the blocked KR16 cell of
:mod:`workbench.gui.bench`) and ``gui_found_path.png`` (unidirectional RDT on
``kr16_cell_block``, the path half played back), through Debian's chromium."""

from __future__ import annotations

import contextlib
import sys
import tempfile
import time
from pathlib import Path

from workbench.gui.bench import BLOCKED, CHROMIUM, CHROMIUM_FLAGS, VIEWPORT, Bench


def main(argv: list[str] | None = None) -> int:
    from playwright.sync_api import sync_playwright

    out = Path((argv or sys.argv[1:] or ["docs/images"])[0])
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as data_dir, sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        with contextlib.redirect_stdout(sys.stderr):
            bench = Bench(Path(data_dir))
        try:
            bench.open(BLOCKED, None, "rdt-connect", 6.0)
            page = browser.new_page(viewport=dict(VIEWPORT))
            page.goto(bench.url)
            page.get_by_role("tab", name="Plan").wait_for(timeout=60_000)
            page.get_by_role("tab", name="Plan").click()
            page.get_by_role("button", name="Plan", exact=True).click()
            time.sleep(2.0)
            page.screenshot(path=str(out / "gui_tree_growing.png"))
            bench.engine.wait(bench.engine.jobs(limit=1)[0]["id"], 60)
            bench.open("kr16_cell_block", None, "rdt-classic", 5.0)
            bench.plan_panel.bidirectional.value = False
            page.reload()
            page.get_by_role("tab", name="Plan").wait_for(timeout=60_000)
            page.get_by_role("tab", name="Plan").click()
            page.get_by_role("button", name="Plan", exact=True).click()
            page.get_by_text("succeeded: success").first.wait_for(timeout=60_000)
            page.get_by_role("button", name="Play path").click()
            time.sleep(2.2)
            page.screenshot(path=str(out / "gui_found_path.png"))
            page.close()
        finally:
            bench.close()
            browser.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
