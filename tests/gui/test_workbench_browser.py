"""The 3D workbench in a real browser: Debian's chromium (software WebGL) driven by Playwright
against a live ``workbench serve``. The tests share one server and run in file order: the
scene copy made by the obstacle test is used by the later ones."""

from __future__ import annotations

import io
import time

import httpx
import numpy as np
import pytest

SCENE = "kr16_cell_pillar"
COPY = "gui_test_cell"
WAIT_MS = 60_000
TREE_BLUE = np.array([40, 110, 230])
PATH_RED = np.array([220, 30, 30])


# ---------------------------------------------------------------------- driving viser's panel
def open_gui(browser, live_server, width: int = 1400, height: int = 850):
    page = browser.new_page(viewport={"width": width, "height": height})
    page.goto(live_server.gui_url + "/")
    page.get_by_role("tab", name="Scene").wait_for(timeout=WAIT_MS)
    page.wait_for_timeout(1500)  # the first frames of the software renderer
    return page


def tab(page, name: str) -> None:
    page.get_by_role("tab", name=name).click()
    page.wait_for_timeout(300)


def row_inputs(page, label: str):
    """The input fields in the panel row labelled ``label`` (three for a vector)."""
    row = page.locator("div.mantine-Flex-root", has=page.locator(f"label:text-is('{label}')")).last
    return row.locator("input:not([type=hidden])")


def field(page, label: str):
    """The visible text input labelled ``label`` (labels repeat across tabs: Seed)."""
    row = page.locator("div.mantine-Flex-root:visible", has=page.locator(f"label:text-is('{label}')")).last
    return row.locator("input:not([type=hidden])").first


def type_into(field, text: str) -> None:
    """Type ``text`` as a whole and press Enter, then let viser's client send it: it sends input
    updates through one 50 ms throttle that keeps only the newest message, so an edit of
    another field within 50 ms would drop this one (no person types that fast; a test does)."""
    field.fill(text)
    field.press("Enter")
    field.page.wait_for_timeout(80)


def choose(page, label: str, option: str) -> None:
    page.get_by_label(label, exact=True).click()
    page.get_by_role("option", name=option, exact=True).click()
    page.wait_for_timeout(80)   # let viser's client send it (see type_into)


def wait_text(page, text: str, timeout: int = WAIT_MS) -> None:
    page.get_by_text(text).first.wait_for(timeout=timeout)


def save_as(page, name: str) -> None:
    """Save the open scene as ``name`` from the Scene tab (it then is the open, editable one)."""
    tab(page, "Scene")
    type_into(row_inputs(page, "Save as name").first, name)
    page.get_by_role("button", name="Save as", exact=True).click()
    wait_text(page, f"saved as {name}")


def canvas_pixels(page, path) -> np.ndarray:
    from PIL import Image

    png = page.locator("canvas").first.screenshot(path=str(path))
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def near(pixels: np.ndarray, colour: np.ndarray, tolerance: int = 40) -> np.ndarray:
    return np.abs(pixels - colour).max(axis=2) <= tolerance


def robot_orange(pixels: np.ndarray) -> np.ndarray:
    """The KR16's orange, lit or shaded."""
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    return (r > 120) & (r - g > 50) & (g - b > 20)


def obstacle_blue(pixels: np.ndarray) -> np.ndarray:
    """The obstacles' blue-grey, lit or shaded (the floor grid and background are grey/white)."""
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    return (b - r > 25) & (b < 235) & (g < b)


def scene_data(live_server, scene_id: str) -> dict:
    return httpx.get(f"{live_server.url}/api/scenes/{scene_id}", timeout=10).json()["scene"]


def latest_job(live_server) -> dict | None:
    """The newest job, or None before the GUI's first submission has reached the engine."""
    jobs = httpx.get(f"{live_server.url}/api/jobs?limit=1", timeout=10).json()["data"]
    return jobs[0] if jobs else None


def plan_and_wait(page, live_server) -> dict:
    """Click Plan; the new job must succeed and its whole graph be drawn in the browser."""
    previous = (latest_job(live_server) or {}).get("id")
    tab(page, "Plan")
    page.get_by_role("button", name="Plan", exact=True).click()
    deadline = time.time() + WAIT_MS / 1000
    job = None
    while time.time() < deadline:
        job = latest_job(live_server)
        if job is not None and job["id"] != previous and job["state"] in ("succeeded", "failed", "cancelled", "interrupted"):
            break
        time.sleep(0.2)
    assert job is not None and job["id"] != previous and job["state"] == "succeeded", job
    result = httpx.get(f"{live_server.url}/api/jobs/{job['id']}/result", timeout=10).json()
    wait_text(page, f"drawn {result['graph_vertices']:,} vertices")
    return result


# ---------------------------------------------------------------------- tests
def test_canvas_renders_robot_and_obstacles(browser, live_server, artefacts):
    page = open_gui(browser, live_server)
    pixels = canvas_pixels(page, artefacts / "01_scene.png")
    robot, obstacles = robot_orange(pixels).sum(), obstacle_blue(pixels).sum()
    tab(page, "Robot")
    page.get_by_label("Show collision geometry").check()
    page.wait_for_timeout(1000)
    collision = canvas_pixels(page, artefacts / "01_collision_geometry.png")
    page.get_by_label("Show collision geometry").uncheck()
    page.close()
    blank = np.full_like(pixels, 255)
    assert not robot_orange(blank).any() and not obstacle_blue(blank).any()
    assert robot > 2000, f"only {robot} robot-coloured pixels"
    assert obstacles > 5000, f"only {obstacles} obstacle-coloured pixels"
    assert robot_orange(collision).sum() < robot / 4, "the collision view still shows the visual geometry"


def test_plan_grows_a_tree_and_shows_the_path(browser, live_server, artefacts):
    page = open_gui(browser, live_server)
    tab(page, "Plan")
    choose(page, "Planner", "rdt-classic")
    page.get_by_label("Bidirectional").uncheck()  # one tree, grown until it reaches the goal
    result = plan_and_wait(page, live_server)
    assert result["status"] == "success" and result["planner"] == "rdt-classic"
    assert 10 <= result["graph_vertices"] <= 2000
    wait_text(page, "found a path in")
    page.wait_for_timeout(1500)
    pixels = canvas_pixels(page, artefacts / "02_tree_and_path.png")
    assert near(pixels, TREE_BLUE, 50).sum() > 50, "no start-tree pixels on the canvas"
    assert near(pixels, PATH_RED, 40).sum() > 50, "no path pixels on the canvas"
    page.get_by_role("button", name="Play path").click()
    page.wait_for_timeout(2000)
    page.screenshot(path=str(artefacts / "02_playback.png"))
    page.close()


def test_moving_an_obstacle_is_saved_and_seen_by_a_second_page(browser, live_server, artefacts):
    page = open_gui(browser, live_server)
    save_as(page, COPY)
    assert scene_data(live_server, COPY)["name"] == COPY
    choose(page, "Obstacle", "pillar")
    second = open_gui(browser, live_server, width=800, height=500)  # already open when the edit happens
    tab(second, "Scene")
    position = field(page, "Position (m)")
    page.wait_for_function("() => [...document.querySelectorAll('input')].some(i => i.value.split(', ').length === 3)")
    z = position.input_value().split(", ")[2]
    type_into(position, f"0.95, -0.45, {z}")
    wait_text(page, "changed pillar")
    started = time.monotonic()
    type_into(position, f"0.7, -0.45, {z}")
    second.wait_for_function(
        "expected => [...document.querySelectorAll('input')].some(i => i.value === expected)",
        arg=f"0.7, -0.45, {z}", timeout=20000)
    propagated = time.monotonic() - started
    pillar = next(o for o in scene_data(live_server, COPY)["obstacles"] if o["name"] == "pillar")
    assert pillar["position"][:2] == pytest.approx([0.7, -0.45])
    second.screenshot(path=str(artefacts / "03_second_page.png"))
    page.screenshot(path=str(artefacts / "03_moved_pillar.png"))
    # how long it took is a figure (an artefact, and docs/gui.md), not an assertion: this
    # machine is shared, and a software-rendered page can be a frame or two behind
    (artefacts / "03_propagation_s.txt").write_text(f"{propagated:.3f}\n")
    second.close()
    page.close()


def test_a_bad_size_gives_a_message_and_changes_nothing(browser, live_server, artefacts):
    page = open_gui(browser, live_server)
    saved = scene_data(live_server, COPY)
    tab(page, "Scene")
    choose(page, "Obstacle", "wall_front")
    size = field(page, "Size (m)")
    page.wait_for_function("() => [...document.querySelectorAll('input')].some(i => i.value.startsWith('0.05, '))")
    shown = size.input_value()
    type_into(size, "-0.3, " + shown.split(", ", 1)[1])
    wait_text(page, "size.0: Input should be greater than 0")
    page.screenshot(path=str(artefacts / "04_bad_size.png"))
    assert scene_data(live_server, COPY) == saved
    assert shown.startswith("0.05, ")
    page.get_by_text(f"still {shown} m").first.wait_for(timeout=WAIT_MS)
    page.close()


def test_the_joint_subset_decides_which_joints_the_next_path_moves(browser, live_server, artefacts):
    page = open_gui(browser, live_server)
    names = ["A1", "A2", "A3", "A4", "A5", "A6"]

    def moved(result) -> set[str]:
        path = np.asarray(result["path"])
        return {names[j] for j in np.flatnonzero(np.ptp(path, axis=0) > 1e-9)}

    tab(page, "Joints")
    choose(page, "Preset", "positioning")
    wait_text(page, "3 of 6 joints move")
    first = plan_and_wait(page, live_server)
    assert "A1" in moved(first) and moved(first) <= {"A1", "A2", "A3"}
    tab(page, "Joints")
    page.get_by_label("move A2").uncheck()
    page.get_by_label("move A5").check()
    wait_text(page, "3 of 6 joints move")
    second = plan_and_wait(page, live_server)
    assert "A1" in moved(second) and moved(second) <= {"A1", "A3", "A5"}
    assert scene_data(live_server, COPY)["active_joints"] == ["A1", "A3", "A5"]
    page.screenshot(path=str(artefacts / "05_subset_plan.png"))
    page.close()
