"""Scene edits that do not come from the page's own inputs, in a real browser (Debian's
chromium, software WebGL) against a live ``workbench serve``: a REST API edit appears in the
open page, a mesh obstacle comes from an uploaded STL, and the transform gizmos (an obstacle's
and the end effector's) move what they hold. The tests share one server and run in file order:
the mesh obstacle added by the upload test is the one the gizmo test moves."""

from __future__ import annotations

import io
import time

import httpx
import numpy as np
import pytest
import trimesh
import viser.transforms as vtf
from playwright.sync_api import expect

from tests.gui.test_workbench_browser import (
    canvas_pixels,
    choose,
    field,
    near,
    obstacle_blue,
    open_gui,
    row_inputs,
    scene_data,
    tab,
    wait_text,
)
from tests.gui.viser_client import WireClient
from workbench.gui.robot_view import tool_link
from workbench.model.robot import Robot
from workbench.scenes.schema import RobotSpec

COPY = "edits_cell"
SELECTED_GOLD = np.array([167, 128, 40])  # the selected obstacle's colour, as the software renderer shades it
GIZMO_BLUE = np.array([40, 130, 230])  # the transform gizmo's z arrow
JOINTS = ["A1", "A2", "A3", "A4", "A5", "A6"]


def obstacle(data: dict, name: str) -> dict:
    return next(o for o in data["obstacles"] if o["name"] == name)


def wait_until(predicate, timeout: float = 10.0, what: str = "the condition") -> float:
    started = time.monotonic()
    while not predicate():
        assert time.monotonic() - started < timeout, f"{what} did not happen within {timeout:g} s"
        time.sleep(0.05)
    return time.monotonic() - started


def gold(page, path) -> np.ndarray:
    """Where the canvas shows the selected obstacle."""
    return near(canvas_pixels(page, path), SELECTED_GOLD, 30)


def centre(mask: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean(), ys.mean()])


def stl_box(extents=(0.25, 0.15, 0.3)) -> bytes:
    buffer = io.BytesIO()
    trimesh.creation.box(extents=extents).export(buffer, file_type="stl")
    return buffer.getvalue()


@pytest.fixture(scope="module")
def page(browser, live_server):
    """One page with the editable copy open (the open scene is shared by every page)."""
    data = scene_data(live_server, "kr16_cell_pillar")
    data["name"] = COPY
    httpx.post(f"{live_server.url}/api/scenes", json=data, timeout=10).raise_for_status()
    page = open_gui(browser, live_server)  # wide enough that the obstacles are not behind the panel
    tab(page, "Scene")
    choose(page, "Scene", COPY)
    wait_text(page, "your scene: every edit is stored at once")
    yield page
    page.close()


def test_a_rest_api_edit_appears_in_the_open_page_within_a_second(page, live_server, artefacts):
    """The pillar, selected in the page, is moved by a PUT of the scene: its Position inputs
    (the GUI's server-side state, pushed to the page) and its place on the canvas follow."""
    choose(page, "Obstacle", "pillar")
    page.wait_for_timeout(1500)
    before = gold(page, artefacts / "10_before_rest_edit.png")
    data = scene_data(live_server, COPY)
    obstacle(data, "pillar")["position"] = [0.6, 0.9, 0.8]
    started = time.monotonic()
    httpx.put(f"{live_server.url}/api/scenes/{COPY}", json=data, timeout=10).raise_for_status()
    answered = time.monotonic()
    page.wait_for_function(
        "() => [...document.querySelectorAll('input')].some(i => i.value === '0.6, 0.9, 0.8')", timeout=5000)
    shown = time.monotonic()
    (artefacts / "10_rest_edit_timing.txt").write_text(
        f"PUT answered after {answered - started:.3f} s; the page showed the edit {shown - answered:.3f} s later\n")
    page.wait_for_timeout(1500)
    after = gold(page, artefacts / "10_after_rest_edit.png")
    assert shown - answered < 1.0, f"the page showed the API's edit {shown - answered:.2f} s after the PUT"
    assert before.sum() > 300 and after.sum() > 300, (before.sum(), after.sum())
    moved = np.linalg.norm(centre(after) - centre(before))
    assert moved > 30, f"the pillar moved {moved:.0f} px on the canvas"
    assert field(page, "Position (m)").input_value() == "0.6, 0.9, 0.8"


def test_an_uploaded_stl_becomes_a_mesh_obstacle(page, live_server, artefacts):
    tab(page, "Scene")
    choose(page, "Obstacle", "(none)")
    page.wait_for_timeout(1500)
    before = gold(page, artefacts / "11_before_mesh.png").sum()
    page.locator("input[type=file]").set_input_files(
        files=[{"name": "bracket.stl", "mimeType": "model/stl", "buffer": stl_box()}])
    wait_text(page, "added bracket_1 from bracket.stl")
    stored = obstacle(scene_data(live_server, COPY), "bracket_1")
    assert stored["shape"] == "mesh" and stored["mesh"].startswith("meshes/bracket_")
    assert stored["mesh"] in [m["reference"] for m in httpx.get(f"{live_server.url}/api/meshes", timeout=10).json()]
    page.wait_for_timeout(1500)
    after = gold(page, artefacts / "11_mesh_obstacle.png").sum()
    assert after > before + 300, f"the selected mesh shows {after - before} more pixels"


def test_a_bad_mesh_file_gives_a_message_and_changes_nothing(page, live_server, artefacts):
    saved = scene_data(live_server, COPY)
    page.locator("input[type=file]").set_input_files(
        files=[{"name": "broken.stl", "mimeType": "model/stl", "buffer": b"solid broken\nendsolid broken\n"}])
    wait_text(page, "mesh file 'broken.stl': holds no finite triangles")
    page.screenshot(path=str(artefacts / "12_bad_mesh.png"))
    assert scene_data(live_server, COPY) == saved


def test_dragging_an_obstacle_gizmo_moves_it_in_the_saved_scene(page, live_server, artefacts):
    """A drag as the browser reports it: a second client on viser's websocket sends the
    messages the page's transform gizmo sends (drag start, updates with the gizmo's pose, drag
    end; :class:`tests.gui.viser_client.WireClient`). Real mouse drags on the canvas are not
    used: under software rendering the gizmo is a few dozen pixels and the press often
    orbits the camera instead. What runs is everything on the server: viser's dispatch of
    the messages to the gizmo's ``on_update`` with its phase and client, the Scene panel's
    callback, the validated edit, the store; the page then shows the result."""
    choose(page, "Obstacle", "bracket_1")
    page.wait_for_timeout(1000)
    start = np.array(obstacle(scene_data(live_server, COPY), "bracket_1")["position"])
    end = start + [0.0, 0.35, 0.1]
    yaw = vtf.SO3.from_rpy_radians(0.0, 0.0, 0.5).wxyz
    poses = [((1.0, 0.0, 0.0, 0.0), tuple(start + t * (end - start))) for t in np.linspace(0.2, 0.8, 4)]
    poses.append((tuple(yaw), tuple(end)))
    client = WireClient(live_server.gui_port)
    try:
        client.drag("/obstacle_gizmo", poses)
        wait_until(lambda: obstacle(scene_data(live_server, COPY), "bracket_1")["position"]
                   == pytest.approx(end.tolist(), abs=1e-4), what="the saved bracket moving")
    finally:
        client.close()
    stored = obstacle(scene_data(live_server, COPY), "bracket_1")
    assert stored["rpy"] == pytest.approx([0.0, 0.0, 0.5], abs=1e-4)
    expect(field(page, "Position (m)")).to_have_value(", ".join(f"{round(v, 4):g}" for v in end), timeout=5000)
    page.wait_for_timeout(1500)
    page.screenshot(path=str(artefacts / "13_gizmo_moved_mesh.png"))


def shown_joints(page) -> np.ndarray:
    return np.array([float(row_inputs(page, name).first.input_value()) for name in JOINTS])


def test_dragging_the_end_effector_gizmo_moves_only_the_active_joints(page, live_server, artefacts):
    """The end-effector gizmo's drag, sent as the page sends it (see the obstacle gizmo's test):
    inverse kinematics over the joint subset follows it, the locked joints stay."""
    tab(page, "Joints")
    choose(page, "Preset", "positioning")
    wait_text(page, "3 of 6 joints move")
    tab(page, "Robot")
    page.wait_for_timeout(1000)
    q = shown_joints(page)
    robot = Robot.load("kr16")
    base = RobotSpec.model_validate(scene_data(live_server, COPY)["robot"]).base_pose()
    tool = robot.link_index[tool_link(robot)]
    pose = robot.fk(q[None, :], base)[0, tool]
    target = pose[:3, 3] + [0.0, 0.12, -0.1]
    wxyz = tuple(vtf.SO3.from_matrix(pose[:3, :3]).wxyz)
    path = [(wxyz, tuple(pose[:3, 3] + t * (target - pose[:3, 3]))) for t in np.linspace(0.25, 1.0, 4)]
    client = WireClient(live_server.gui_port)
    try:
        client.drag("/end_effector_gizmo", path)
        wait_until(lambda: np.abs(shown_joints(page) - q).max() > 1e-3, what="the joints following the gizmo")
        page.wait_for_timeout(1500)  # the last updates
    finally:
        client.close()
    moved = shown_joints(page)
    page.screenshot(path=str(artefacts / "14_ik_drag.png"))
    np.testing.assert_array_equal(moved[3:], q[3:])  # A4-A6 are locked
    reached = robot.fk(moved[None, :], base)[0, tool, :3, 3]
    assert np.linalg.norm(reached - target) < 0.25 * np.linalg.norm(target - pose[:3, 3]), (reached, target)


def test_a_mouse_drag_on_the_obstacle_gizmo_moves_the_obstacle_not_the_camera(page, live_server, artefacts):
    """The page's own gizmo, dragged with the mouse: pressed on the tip of its z arrow (found on
    the canvas by colour, near the selected obstacle), moved up, released. The obstacle rises
    in the saved scene and nothing else on the canvas moves (the camera did not orbit)."""
    tab(page, "Robot")
    page.get_by_label("End-effector gizmo (IK)").uncheck()  # one gizmo on the canvas: no mistaking its arrows
    tab(page, "Scene")
    choose(page, "Obstacle", "pillar")
    page.wait_for_timeout(1500)
    start = np.array(obstacle(scene_data(live_server, COPY), "pillar")["position"])
    pixels = canvas_pixels(page, artefacts / "15_before_mouse_drag.png")
    pillar = centre(near(pixels, SELECTED_GOLD, 30))
    arrow = near(pixels, GIZMO_BLUE, 45)
    ys, xs = np.nonzero(arrow)
    close = np.hypot(xs - pillar[0], ys - pillar[1]) < 250
    assert close.sum() > 100, f"no z arrow near the pillar at {pillar} ({close.sum()} blue pixels)"
    xs, ys = xs[close], ys[close]
    tip = ys < ys.min() + 12  # the arrow's cone, above the pillar
    press = np.array([xs[tip].mean(), ys[tip].mean() + 4])
    canvas = page.locator("canvas").first.bounding_box()
    x, y = canvas["x"] + press[0], canvas["y"] + press[1]
    page.mouse.move(x, y)
    page.mouse.down()
    for step in range(1, 11):
        page.mouse.move(x, y - 6 * step)
        page.wait_for_timeout(50)
    page.mouse.up()
    wait_until(lambda: obstacle(scene_data(live_server, COPY), "pillar")["position"][2] > start[2] + 0.05,
               what="the saved pillar rising")
    page.wait_for_timeout(1500)
    moved = np.array(obstacle(scene_data(live_server, COPY), "pillar")["position"])
    after = canvas_pixels(page, artefacts / "15_after_mouse_drag.png")
    np.testing.assert_allclose(moved[:2], start[:2], atol=1e-3)  # along the z arrow only
    # the floor and the wall, away from the pillar and its gizmo, stay where they were
    still = np.ones(pixels.shape[:2], dtype=bool)
    still[:, max(0, int(press[0]) - 200):int(press[0]) + 200] = False
    before_static, after_static = obstacle_blue(pixels) & still, obstacle_blue(after) & still
    overlap = (before_static & after_static).sum() / max(1, (before_static | after_static).sum())
    assert before_static.sum() > 5000 and overlap > 0.95, \
        f"the floor and wall moved on the canvas (overlap {overlap:.2f}): the camera orbited"
    expect(field(page, "Position (m)")).to_have_value(f"{moved[0]:g}, {moved[1]:g}, {moved[2]:g}")
