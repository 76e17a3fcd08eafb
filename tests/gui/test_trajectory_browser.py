"""The Plan tab's trajectory in a real browser (Debian's chromium, software WebGL) against a live
``workbench serve``: a plan with the velocity and acceleration scaled makes a trajectory whose
slider runs in seconds up to its duration, whose plots show position, velocity and acceleration
against the limits, and whose playback runs in real time."""

from __future__ import annotations

import time

import httpx
import pytest

from tests.gui.test_workbench_browser import WAIT_MS, open_gui, plan_and_wait, row_inputs, tab, type_into, wait_text


def slider(page, label: str):
    row = page.locator("div.mantine-Flex-root", has=page.locator(f"label:text-is('{label}')")).last
    return row.get_by_role("slider")


def seconds_shown(page) -> float:
    return float(slider(page, "Trajectory time (s)").get_attribute("aria-valuenow"))


@pytest.fixture(scope="module")
def planned(browser, live_server, artefacts):
    page = open_gui(browser, live_server)
    tab(page, "Plan")
    page.get_by_text("Trajectory", exact=True).first.scroll_into_view_if_needed()
    type_into(row_inputs(page, "Max velocity scaling").first, "0.1")
    type_into(row_inputs(page, "Max acceleration scaling").first, "0.1")
    page.wait_for_timeout(500)
    result = plan_and_wait(page, live_server)
    yield page, result
    page.close()


def test_a_plan_makes_a_trajectory_with_the_scaling_asked_for(planned, live_server):
    page, result = planned
    summary = result["trajectory"]
    assert summary["max_velocity_scaling_factor"] == 0.1 and summary["max_acceleration_scaling_factor"] == 0.1
    wait_text(page, f"{summary['duration_s']:.3f} s")
    served = httpx.get(f"{live_server.url}/api/jobs/{latest_id(live_server)}/trajectory", timeout=10).json()
    assert served["time_from_start"][-1] == pytest.approx(summary["duration_s"])


def latest_id(live_server) -> str:
    return httpx.get(f"{live_server.url}/api/jobs?limit=1", timeout=10).json()["data"][0]["id"]


def test_the_slider_is_in_seconds_up_to_the_duration(planned):
    page, result = planned
    duration = result["trajectory"]["duration_s"]
    time_slider = slider(page, "Trajectory time (s)")
    time_slider.wait_for(timeout=WAIT_MS)
    page.wait_for_function("() => [...document.querySelectorAll('[role=slider]')].some("
                           f"s => Math.abs(parseFloat(s.getAttribute('aria-valuemax')) - {duration}) < 0.011)",
                           timeout=WAIT_MS)
    assert float(time_slider.get_attribute("aria-valuemin")) == 0.0
    assert time_slider.get_attribute("aria-disabled") in (None, "false")


def test_the_plots_show_position_velocity_and_acceleration_against_the_limits(planned, artefacts):
    page, result = planned
    plot = page.locator(".js-plotly-plot").last
    plot.wait_for(timeout=WAIT_MS)
    plot.scroll_into_view_if_needed()
    page.wait_for_timeout(1000)
    titles = plot.locator(".annotation-text").all_text_contents()
    assert [title.split(" (")[0] for title in titles] == ["position", "velocity", "acceleration"], titles
    moving = sum(1 for j in range(6) if max(q[j] for q in result["path"]) > min(q[j] for q in result["path"]))
    assert plot.locator(".scatterlayer .trace").count() == 3 * moving
    assert plot.locator(".shapelayer path").count() >= 6            # the limit lines, two per plot
    plot.screenshot(path=str(artefacts / "trajectory_plots.png"))


def test_playback_runs_in_real_time(planned, artefacts):
    page, result = planned
    duration = result["trajectory"]["duration_s"]
    assert duration > 2.0, "a slow trajectory (limits scaled to a tenth), so that the test sees it half way"
    page.get_by_role("button", name="Play trajectory").click()
    clicked = time.monotonic()
    page.wait_for_timeout(1500)
    shown, elapsed = seconds_shown(page), time.monotonic() - clicked
    page.screenshot(path=str(artefacts / "trajectory_playback.png"))
    # the server's clock drives it; the page shows what arrived (a software frame or two late)
    assert 0.5 <= shown <= elapsed + 0.1, (shown, elapsed)
    page.wait_for_function("() => [...document.querySelectorAll('[role=slider]')].some("
                           f"s => Math.abs(parseFloat(s.getAttribute('aria-valuenow')) - {round(duration, 2)}) < 0.011)",
                           timeout=int((duration + 30) * 1000))
    assert time.monotonic() - clicked >= duration - 0.1
