"""Another scene opens clean, in a real browser against a live ``workbench serve``: the Explore
tab's voxels, poses and sensor view of a scan in the KR16 cell are gone (from the open page and
from what a new page is sent), the obstacle inputs show the new scene's values, no status line
of the old scene stays, the camera frames the new scene (on ``justin_wall_0.5`` the robot is not
behind the wall), and an edited built-in scene says it has unsaved edits."""

from __future__ import annotations

import numpy as np
from playwright.sync_api import expect

from tests.gui.test_camera import links_and_boxes
from tests.gui.test_explore_browser import FREE_BLUE, LINE
from tests.gui.test_workbench_browser import (
    WAIT_MS,
    canvas_pixels,
    choose,
    field,
    near,
    open_gui,
    scene_data,
    tab,
    type_into,
    wait_text,
)
from tests.gui.viser_client import WireClient

NEW_SCENE = "justin_wall_0.5"


def live_nodes(messages: list[dict]) -> set[str]:
    """Scene nodes that exist after ``messages`` (created and not removed; not viser's virtual
    frames, the empty parents it adds for a node's path)."""
    nodes: set[str] = set()
    for message in messages:
        if message["type"] == "RemoveSceneNodeMessage":
            nodes.discard(message["name"])
        elif message["type"].endswith("Message") and "props" in message and "name" in message and not message.get("virtual"):
            nodes.add(message["name"])
    return nodes


def new_page_sees(live_server) -> tuple[set[str], dict]:
    """The scene nodes and the last camera position and look-at point a new page is sent."""
    client = WireClient(live_server.gui_port)
    try:
        messages, _ = client.replay()
    finally:
        client.close()
    camera = {}
    for message in messages:
        if message["type"] == "SetCameraPositionMessage":
            camera["position"] = np.array(message["position"])
        elif message["type"] == "SetCameraLookAtMessage":
            camera["look_at"] = np.array(message["look_at"])
    return live_nodes(messages), camera


def hidden_links(camera: np.ndarray, points: np.ndarray, boxes: np.ndarray) -> int:
    """How many of the links at ``points`` a box hides from ``camera`` (a slab test per box)."""
    hidden = 0
    for point in points:
        for low, high in boxes:
            direction = point - camera
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.stack([(low - camera) / direction, (high - camera) / direction])
            enter, leave = np.nanmax(t.min(axis=0)), np.nanmin(t.max(axis=0))
            if 0 < enter <= leave and enter < 1:
                hidden += 1
                break
    return hidden


def test_another_scene_opens_clean_and_framed(browser, live_server, artefacts):
    page = open_gui(browser, live_server)
    # the old scene's state: a scan drawn, a subset chosen, an obstacle selected
    tab(page, "Explore")
    type_into(field(page, "Polyline (JSON, m)"), LINE)
    type_into(field(page, "Pose spacing (m)"), "0.1")
    page.get_by_role("button", name="Run scan").click()
    wait_text(page, "scan done", timeout=4 * WAIT_MS)
    page.wait_for_timeout(1500)
    scanned = near(canvas_pixels(page, artefacts / "30_scan_in_kr16.png"), FREE_BLUE, 30).sum()
    drawn, _ = new_page_sees(live_server)
    assert {"/explore/voxels/free", "/explore/voxels/occupied", "/explore/poses", "/explore/frustum"} <= drawn
    assert scanned > 2000, f"{scanned} voxel pixels after the scan"
    tab(page, "Joints")
    choose(page, "Preset", "positioning")
    wait_text(page, "subset: 3 joints")
    tab(page, "Scene")
    choose(page, "Obstacle", "pillar")
    expect(field(page, "Position (m)")).not_to_have_value("")

    choose(page, "Scene", NEW_SCENE)
    wait_text(page, f"opened {NEW_SCENE}")
    page.wait_for_timeout(2500)
    nodes, camera = new_page_sees(live_server)
    stale = sorted(node for node in nodes if node.startswith("/explore/"))
    assert not stale, f"still drawn after {NEW_SCENE} opened: {stale}"
    pixels = canvas_pixels(page, artefacts / "31_justin_wall_framed.png")
    remaining = near(pixels, FREE_BLUE, 30).sum()   # Justin's light-blue arms have a few hundred
    assert remaining < scanned / 5, f"voxels of the KR16 scan are still on the canvas: {remaining} of {scanned} pixels"

    # the camera: looking at Justin, every link in sight (the wall is right behind the robot)
    points, boxes = links_and_boxes(NEW_SCENE)
    hidden = hidden_links(camera["position"], points, boxes)
    assert hidden == 0, f"the wall hides {hidden} of Justin's {len(points)} links from the camera at {camera['position']}"
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    assert np.linalg.norm(camera["look_at"] - centre) < 0.3, (camera["look_at"], centre)
    assert 2.0 < np.linalg.norm(camera["position"] - camera["look_at"]) < 12.0

    # the panels: nothing of the KR16 cell in the inputs and status lines
    new_scene = scene_data(live_server, NEW_SCENE)
    assert all(field(page, label).input_value() == "" for label in ("Position (m)", "Rotation rpy (rad)"))
    wall = new_scene["obstacles"][0]
    choose(page, "Obstacle", wall["name"])
    page.wait_for_function(
        "expected => [...document.querySelectorAll('input')].some(i => i.value === expected)",
        arg=", ".join(f"{v:g}" for v in wall["position"]), timeout=10_000)
    tab(page, "Joints")
    wait_text(page, "joints move")
    assert page.get_by_text("subset:").count() == 0, "the old scene's subset line is still shown"
    assert page.get_by_text("of 43 joints move").count() == 1
    tab(page, "Explore")
    assert page.get_by_text("scan done").count() == 0
    assert page.get_by_text("poses reached").count() == 0
    assert field(page, "Pose spacing (m)").input_value() == "0.125"

    # an edited built-in scene: marked as edited, no longer "read-only"
    tab(page, "Scene")
    assert page.get_by_text("built-in, read-only").count() == 1
    x, y, z = wall["position"]
    type_into(field(page, "Position (m)"), f"{x:g}, {y:g}, {z + 0.1:g}")
    wait_text(page, f"changed {wall['name']}")
    wait_text(page, "edited, not saved")
    assert page.get_by_text("read-only").count() == 0
    assert scene_data(live_server, NEW_SCENE) == new_scene   # a built-in file never changes
    page.screenshot(path=str(artefacts / "32_edited_builtin.png"))
    page.close()
