"""The README's screenshots of the 3D workbench: ``python -m workbench.gui.screenshots DIR``
writes ``gui_tree_growing.png`` (two RDT-connect trees growing on the blocked KR16 cell of
:mod:`workbench.gui.bench`) and ``gui_found_path.png`` (unidirectional RDT on
``kr16_cell_block``, the path part-way played back), then ``gui_trajectory.png`` (its
trajectory a second into its real-time playback) and ``gui_trajectory_plots.png`` (the
trajectory's plots), through Debian's chromium; the browser's notices (software WebGL) are
closed first."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from workbench.gui.bench import BLOCKED, bench_with_browser, click_plan, open_page


def dismiss_notices(page) -> None:
    """Close the browser's notices (chromium here renders WebGL in software and says so)."""
    for button in page.locator(".mantine-Notification-root button").all():
        button.click()


def main(argv: list[str] | None = None) -> int:
    out = Path((argv or sys.argv[1:] or ["docs/images"])[0])
    out.mkdir(parents=True, exist_ok=True)
    with bench_with_browser() as (bench, browser):
        bench.open(BLOCKED, None, "rdt-connect", 6.0)
        page = open_page(browser, bench.url)
        dismiss_notices(page)
        click_plan(page)
        time.sleep(2.0)
        page.screenshot(path=str(out / "gui_tree_growing.png"))
        bench.engine.wait(bench.engine.jobs(limit=1)[0]["id"], 60)
        bench.open("kr16_cell_block", None, "rdt-classic", 5.0)
        bench.plan_panel.bidirectional.value = False
        page.reload()
        page.get_by_role("tab", name="Plan").wait_for(timeout=60_000)
        click_plan(page)
        page.get_by_text("found a path").first.wait_for(timeout=60_000)
        dismiss_notices(page)
        page.get_by_role("button", name="Play path").click()
        time.sleep(2.2)
        page.screenshot(path=str(out / "gui_found_path.png"))
        time.sleep(2.0)                                  # the path's playback has ended
        play = page.get_by_role("button", name="Play trajectory")
        play.scroll_into_view_if_needed()
        play.click()
        time.sleep(1.0)
        page.screenshot(path=str(out / "gui_trajectory.png"))
        page.locator(".js-plotly-plot").last.screenshot(path=str(out / "gui_trajectory_plots.png"))
        page.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
