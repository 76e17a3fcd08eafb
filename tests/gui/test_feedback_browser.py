"""Bad values typed into every numeric and JSON field of every tab, in a real browser against a
live ``workbench serve``: each gets a note with its reason right under the field, the stored
scene stays as it was, a button that would use the field refuses to start a job, and a good
value afterwards removes the note. One page, one editable copy of the KR16 cell."""

from __future__ import annotations

import re

import httpx
from playwright.sync_api import expect

from tests.gui.test_workbench_browser import WAIT_MS, choose, field, open_gui, scene_data, tab, type_into

COPY = "feedback_cell"

# (tab, field label, typed text, the reason shown): every numeric or JSON field of the panels
BAD_VALUES = [
    ("Plan", "Time limit (s)", "-1", "-1 is not more than 0 s"),
    ("Plan", "Time limit (s)", "1e9", "1000000000 is more than 600 s (the server's limit)"),
    ("Plan", "Seed", "abc", "'abc' is not a number"),
    ("Plan", "Planner options (JSON)", "{bad", "not JSON: Expecting property name enclosed in double quotes"),
    ("Plan", "Planner options (JSON)", '{"goal_bais": 0.1}', "planner 'rdt-connect' has no option(s) ['goal_bais']"),
    ("Plan", "Sampler parameters (JSON)", "[3]", 'expected a JSON object such as {"per_axis": 3}'),
    ("Plan", "Sampler parameters (JSON)", '{"per_axis": 3}', "sampler_options.per_axis: sampler 'uniform' has no such parameter"),
    ("Plan", "Max velocity scaling", "0", "0 is not more than 0"),
    ("Plan", "Max acceleration scaling", "1.5", "1.5 is more than 1"),
    ("Plan", "Max blend deviation (m)", "-0.1", "-0.1 is less than 0 m"),
    ("Scene", "Position (m)", "0.5, 0.2", "type 3 numbers (x, y, z), got 2"),
    ("Scene", "Rotation rpy (rad)", "0, 0, yaw", "yaw: 'yaw' is not a number"),
    ("Scene", "Radius (m)", "-0.1", "obstacle pillar: invalid scene after this edit: obstacles.2.radius: Input should be greater than 0"),
    ("Scene", "Length (m)", "abc", "'abc' is not a number"),
    ("Grasps", "Grasp seed", "-1", "-1 is less than 0"),
    ("Grasps", "Grasp time limit (s)", "0", "0 is not more than 0 s"),
    ("Grasps", "Goal qualities (JSON)", "[1, 2]", "2 qualities for 1 goal: give one per goal"),
    ("Grasps", "Goal qualities (JSON)", "[NaN]", "every quality must be a finite number"),
    ("Tasks", "Task seed", "1.5", "1.5 is not a whole number"),
    ("Tasks", "Task time limit (s)", "ten", "'ten' is not a number"),
    ("Roadmaps", "Roadmap samples", "0", "0 is less than 1"),
    ("Roadmaps", "Roadmap seed", "x", "'x' is not a number"),
    ("Roadmaps", "Build time limit (s)", "1e9", "1000000000 is more than 600 s (the server's limit)"),
    ("Explore", "Polyline (JSON, m)", "{bad", "not JSON: Expecting property name enclosed in double quotes"),
    ("Explore", "Polyline (JSON, m)", '{"x": 1}', "expected a JSON list such as [[1.2, 0.8, 1.6], [1.2, -0.8, 1.6]]"),
    ("Explore", "Pose spacing (m)", "0", "0 is less than"),
    ("Explore", "Iterations", "0", "0 is less than 1"),
    ("Explore", "Candidates", "lots", "'lots' is not a number"),
    ("Explore", "Visits per iteration", "1e9", "1000000000 is more than 1000"),
    ("Explore", "Seed", "-5", "-5 is less than 0"),
    ("Analyse", "Samples", "0", "0 is less than 1"),
    ("Analyse", "Runs per planner", "2.5", "2.5 is not a whole number"),
    ("Analyse", "Time limit per run (s)", "-1", "-1 is not more than 0 s"),
]
# the buttons that use a tab's fields: pressed while a field shows a refused value, they start nothing
RUN_BUTTONS = {"Plan": ("Plan", "not planned: "), "Grasps": ("Run rdtprm", "not run: "),
               "Explore": ("Run scan", "")}


def jobs(live_server) -> int:
    return len(httpx.get(f"{live_server.url}/api/jobs?limit=500", timeout=10).json()["data"])


def test_every_field_refuses_a_bad_value_with_its_reason_and_keeps_the_stored_state(browser, live_server, artefacts):
    data = scene_data(live_server, "kr16_cell_pillar")
    data["name"] = COPY
    data["goal_set"] = [data["goal"]]   # the Grasps tab's run needs a goal set
    httpx.post(f"{live_server.url}/api/scenes", json=data, timeout=10).raise_for_status()
    page = open_gui(browser, live_server)
    tab(page, "Scene")
    choose(page, "Scene", COPY)
    page.get_by_text("your scene: every edit is stored at once").first.wait_for(timeout=WAIT_MS)
    choose(page, "Obstacle", "pillar")
    position = field(page, "Position (m)")
    expect(position).not_to_have_value("")    # the pillar's position has arrived from the server
    type_into(position, position.input_value() + " ")  # a good edit: the copy as the workbench stores it
    page.get_by_text("changed pillar").first.wait_for(timeout=10_000)
    stored, submitted = scene_data(live_server, COPY), jobs(live_server)
    seen_tabs: set[str] = set()
    for number, (tab_name, label, text, reason) in enumerate(BAD_VALUES):
        tab(page, tab_name)
        box = field(page, label)
        before = box.input_value()
        type_into(box, text)
        note = page.get_by_text(re.compile("Not applied: " + re.escape(reason))).locator("visible=true")
        note.first.wait_for(timeout=10_000)
        below = note.first.bounding_box()["y"] - (box.bounding_box()["y"] + box.bounding_box()["height"])
        assert 0 <= below < 40, f"{label}: the note is {below:.0f} px from the field"
        assert box.input_value() == text, f"{label}: the typed text was changed to {box.input_value()!r}"
        assert f"still {before or 'empty'}" in note.first.inner_text(), (label, before, note.first.inner_text())
        if tab_name in RUN_BUTTONS and tab_name not in seen_tabs:
            seen_tabs.add(tab_name)
            button, refusal = RUN_BUTTONS[tab_name]
            page.get_by_role("button", name=button, exact=True).click()
            page.get_by_text(f"{refusal}{label}: {reason}").first.wait_for(timeout=10_000)
            page.screenshot(path=str(artefacts / f"20_refused_{number:02d}_{tab_name}.png"))
        type_into(box, before)   # the last good value again: the note goes
        note.first.wait_for(state="hidden", timeout=10_000)
    now = scene_data(live_server, COPY)
    assert now == stored, {key: (stored.get(key), now.get(key)) for key in stored | now if stored.get(key) != now.get(key)}
    assert jobs(live_server) == submitted, "a job was started with a refused value"

    # a joint value beyond its limit: refused with the limits, the slider back at the pose
    tab(page, "Robot")
    joint = field(page, "A1")
    shown = joint.input_value()
    type_into(joint, "99")
    note = page.get_by_text(f"Not applied: A1 99 is more than 3.2288591 rad (its limits are -3.229 to 3.229 rad); "
                            f"still {shown} rad").locator("visible=true").first
    note.wait_for(timeout=10_000)
    below = note.bounding_box()["y"] - (joint.bounding_box()["y"] + joint.bounding_box()["height"])
    assert 0 <= below < 40, f"the joint's note is {below:.0f} px from its slider"
    page.wait_for_function(f"() => [...document.querySelectorAll('input')].some(i => i.value === '{shown}')",
                           timeout=10_000)
    assert joint.input_value() == shown
    page.screenshot(path=str(artefacts / "20_refused_joint.png"))
    assert scene_data(live_server, COPY) == stored
    page.close()
