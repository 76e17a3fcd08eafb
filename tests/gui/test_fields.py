"""The panels' typed-in values (workbench/gui/fields.py): every refusal names its reason, keeps
the last good value, and a good edit after it clears the note; nothing is clamped."""

from __future__ import annotations

import pytest

from workbench.gui.fields import Field, Invalid, Json, Number, Vector, checked


class Handle:
    """A viser input or markdown handle as far as a field uses it."""

    def __init__(self, value="", visible=True):
        self.value, self.visible, self.disabled, self.content = value, visible, False, ""
        self.callbacks = []

    def on_update(self, callback):
        self.callbacks.append(callback)

    def type(self, text: str) -> None:
        """What a browser's edit does: viser sets the value, then calls back with its client."""
        self.value = text
        for callback in self.callbacks:
            callback(Event(self))


class Event:
    def __init__(self, target):
        self.target, self.client = target, object()


class Gui:
    def add_text(self, label, initial_value, hint=None):
        return Handle(initial_value)

    def add_markdown(self, content, visible=True):
        return Handle(visible=visible)


TIME_LIMIT = Number(above=0, maximum=600, unit="s", limit="the server's limit")


@pytest.mark.parametrize(("text", "reason"), [
    ("-1", "-1 is not more than 0 s"),
    ("0", "0 is not more than 0 s"),
    ("1e9", "1000000000 is more than 600 s (the server's limit)"),
    ("abc", "'abc' is not a number"),
    ("", "type a number"),
    ("nan", "'nan' is not a finite number"),
    ("inf", "'inf' is not a finite number"),
])
def test_a_refused_number_says_why_and_keeps_the_last_good_value(text, reason):
    field = Field(Gui(), "Time limit (s)", 5.0, TIME_LIMIT)
    field.input.type(text)
    assert field.error == reason
    assert field.value == 5.0
    assert field.note.visible and field.note.content == f"**Not applied:** {reason}; still 5 s"
    with pytest.raises(Invalid, match=r"Time limit \(s\): .* \(correct the field first\)"):
        field.checked()
    field.input.type("12.5")
    assert field.value == 12.5 and field.error is None and not field.note.visible
    assert checked(field) == [12.5]


def test_whole_numbers_are_exact_and_never_rounded():
    seed = Number(integer=True, minimum=0, maximum=2**63 - 1)
    assert seed.parse("9223372036854775807") == 2**63 - 1
    assert seed.parse("1e3") == 1000 and isinstance(seed.parse("7.0"), int)
    with pytest.raises(Invalid, match="2.5 is not a whole number"):
        seed.parse("2.5")
    with pytest.raises(Invalid, match="-1 is less than 0"):
        seed.parse("-1")
    with pytest.raises(Invalid, match="'abc' is not a number"):
        seed.parse("abc")


def test_a_vector_names_the_component_at_fault():
    position = Vector(("x", "y", "z"), Number(unit="m"))
    assert position.parse("0.7, -0.45 0.8") == [0.7, -0.45, 0.8]
    with pytest.raises(Invalid, match=r"type 3 numbers \(x, y, z\), got 2"):
        position.parse("0.7, -0.45")
    with pytest.raises(Invalid, match="y: 'a' is not a number"):
        position.parse("0.7, a, 0.8")
    assert position.show([0.7, -0.45, 0.8]) == "0.7, -0.45, 0.8"


def test_json_must_parse_and_be_of_the_kind_asked_for():
    options = Json(dict, '{"goal_bias": 0.1}')
    assert options.parse('{"goal_bias": 0.2}') == {"goal_bias": 0.2}
    assert options.parse("") == {}
    with pytest.raises(Invalid, match="not JSON: Expecting property name enclosed in double quotes at character 2"):
        options.parse("{bad")
    with pytest.raises(Invalid, match=r'expected a JSON object such as \{"goal_bias": 0.1\}'):
        options.parse("[1, 2]")


def test_a_refusal_of_the_panel_keeps_the_value_and_shows_the_panels_reason():
    applied = []

    def apply(value):
        if value[0] < 0:
            raise ValueError("obstacle wall: size.0: Input should be greater than 0")
        applied.append(value)

    field = Field(Gui(), "Size (m)", [0.05, 1.2, 1.0], Vector(("x", "y", "z"), Number(unit="m")), on_change=apply)
    field.input.type("-0.3, 1.2, 1")
    assert applied == [] and field.value == [0.05, 1.2, 1.0]
    assert field.note.content == ("**Not applied:** obstacle wall: size.0: Input should be greater than 0; "
                                  "still 0.05, 1.2, 1 m")
    field.input.type("0.3, 1.2, 1")
    assert applied == [[0.3, 1.2, 1.0]] and field.value == [0.3, 1.2, 1.0] and not field.note.visible


def test_the_server_setting_a_value_clears_the_note_but_leaves_a_text_that_means_it():
    field = Field(Gui(), "Seed", 3, Number(integer=True, minimum=0))
    field.input.type("x")
    field.set(4)
    assert field.input.value == "4" and field.error is None and not field.note.visible
    field.input.type("4.0")
    field.set(4)
    assert field.input.value == "4.0"  # the same number as typed: the browser's text stays


def test_recheck_follows_a_rule_that_depends_on_another_input():
    """The Plan tab's options depend on the chosen planner: a change of planner checks the shown
    text again; a value that no longer fits gets the note, and loses it when it fits again."""
    allowed = {"goal_bias"}

    def known_options(options: dict) -> dict:
        unknown = sorted(set(options) - allowed)
        if unknown:
            raise ValueError(f"no option(s) {unknown}")
        return options

    field = Field(Gui(), "Planner options (JSON)", {}, Json(dict, check=known_options))
    field.input.type('{"goal_bias": 0.2}')
    assert field.value == {"goal_bias": 0.2} and field.error is None
    allowed = {"connection_radius"}
    field.recheck()
    assert field.error == "no option(s) ['goal_bias']" and field.note.visible
    with pytest.raises(Invalid, match="goal_bias"):
        field.checked()
    allowed = {"goal_bias"}
    field.recheck()
    assert field.error is None and not field.note.visible and field.checked() == {"goal_bias": 0.2}
