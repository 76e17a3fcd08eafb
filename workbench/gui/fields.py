"""Typed-in values checked as they are typed: the one helper behind every numeric and JSON
input of the panels.

viser's number inputs filter keystrokes in the browser: letters never reach the server ("abc"
leaves the field blank), "1e9" becomes "19", and a field with a minimum or maximum clamps on
blur, so a bad value was changed or dropped without a word. The panels therefore take numbers
and JSON as text (:class:`Field`): each edit is parsed and checked on the server as it arrives
(a :class:`Number`, :class:`Vector` or :class:`Json` rule, then the panel's own ``on_change``,
e.g. the scene's validation). A refused edit is not applied: the reason appears under the
field ("Not applied: ..., still 5 s") and the last good value stays in use; the next good
edit removes the note. A button that starts work asks :meth:`Field.checked`, which refuses
while the field shows a refused value, so nothing runs with a value other than the one shown.
"""

from __future__ import annotations

import json
import math
import re
import threading
from collections.abc import Callable
from typing import Any


class Invalid(ValueError):
    """A typed value a rule refuses; the message says why in plain words."""


def show_number(value: float) -> str:
    """``5``, ``0.05``, ``1e-05``: at most 12 significant digits, no float noise."""
    if isinstance(value, bool):
        raise TypeError("not a number")
    if isinstance(value, int):
        return str(value)
    return format(float(value), ".12g")


class Number:
    """A whole or real number within bounds, in ``unit`` (for the messages: ``"s"``, ``"m"``).
    ``above``: an exclusive lower bound; ``limit``: what the maximum is, when it is a limit
    rather than a rule (``"the server's limit"``)."""

    def __init__(self, *, integer: bool = False, minimum: float | None = None, above: float | None = None,
                 maximum: float | None = None, unit: str = "", limit: str = ""):
        self.integer, self.minimum, self.above, self.maximum = integer, minimum, above, maximum
        self.unit, self.limit = unit, limit

    def _with_unit(self, value: float) -> str:
        return show_number(value) + (f" {self.unit}" if self.unit else "")

    def parse(self, text: str):
        text = text.strip()
        if not text:
            raise Invalid("type a number" if not self.integer else "type a whole number")
        try:
            value = float(text)
        except ValueError:
            raise Invalid(f"{text!r} is not a number") from None
        if not math.isfinite(value):
            raise Invalid(f"{text!r} is not a finite number")
        if self.integer:
            if not value.is_integer():
                raise Invalid(f"{text} is not a whole number")
            try:
                value = int(text)  # exact, also beyond a float's 53 bits
            except ValueError:
                value = int(value)  # "1e3", "5.0"
        return self.check(value)

    def check(self, value: float):
        """``value`` if it is within the bounds, else :class:`Invalid` saying which one."""
        if self.above is not None and not value > self.above:
            raise Invalid(f"{show_number(value)} is not more than {self._with_unit(self.above)}")
        if self.minimum is not None and value < self.minimum:
            raise Invalid(f"{show_number(value)} is less than {self._with_unit(self.minimum)}")
        if self.maximum is not None and value > self.maximum:
            raise Invalid(f"{show_number(value)} is more than {self._with_unit(self.maximum)}"
                          + (f" ({self.limit})" if self.limit else ""))
        return value

    def show(self, value) -> str:
        return show_number(value)


class Vector:
    """``count`` numbers typed as ``x, y, z`` (commas or spaces), each checked by ``element``;
    ``names`` say which one a message is about."""

    def __init__(self, names: tuple[str, ...], element: Number | None = None):
        self.names, self.element = names, element or Number()
        self.unit = self.element.unit

    def parse(self, text: str) -> list:
        parts = [part for part in re.split(r"[,\s]+", text.strip()) if part]
        if len(parts) != len(self.names):
            raise Invalid(f"type {len(self.names)} numbers ({', '.join(self.names)}), got {len(parts)}")
        values = []
        for name, part in zip(self.names, parts):
            try:
                values.append(self.element.parse(part))
            except Invalid as error:
                raise Invalid(f"{name}: {error}") from None
        return values

    def show(self, value) -> str:
        return ", ".join(show_number(v) for v in value)


class Json:
    """A JSON value of type ``kind`` (``dict`` or ``list``); ``example`` is shown when the type
    is wrong; ``check(value)`` may refuse more (raising :class:`Invalid` or ``ValueError``)."""

    unit = ""

    def __init__(self, kind: type = dict, example: str = "{}", check: Callable[[Any], Any] | None = None):
        self.kind, self.example, self.extra = kind, example, check

    def parse(self, text: str):
        try:
            value = json.loads(text or ("{}" if self.kind is dict else "null"))
        except json.JSONDecodeError as error:
            raise Invalid(f"not JSON: {error.msg} at character {error.pos + 1}") from None
        if not isinstance(value, self.kind):
            raise Invalid(f"expected a JSON {'object' if self.kind is dict else 'list'} such as {self.example}")
        return self.extra(value) if self.extra is not None else value

    def show(self, value) -> str:
        return json.dumps(value)


class Field:
    """A text input of the panel being built, with ``rule`` (:class:`Number`, :class:`Vector`,
    :class:`Json`) and a note under it for refused edits. ``value`` is the last good value;
    ``on_change(value)`` runs for every good edit from a browser and may refuse it by raising
    ``ValueError`` (then the value stays as it was). :meth:`set` shows a value from the server
    (a scene opened, an obstacle moved)."""

    def __init__(self, gui, label: str, value, rule, *, on_change: Callable[[Any], None] | None = None,
                 hint: str | None = None, text: str | None = None):
        """``text``: what the input shows at first instead of ``rule.show(value)``."""
        self.label, self.rule, self.on_change = label, rule, on_change
        self.value = value
        self.error: str | None = None
        self._lock = threading.RLock()
        self._text = rule.show(value) if text is None else text
        self.input = gui.add_text(label, self._text, hint=hint)
        self.note = gui.add_markdown("", visible=False)
        self.input.on_update(self._edited)

    # ------------------------------------------------------------------ what the panels use
    def checked(self):
        """The value to use; :class:`Invalid` naming the field while it shows a refused edit."""
        error = self.error
        if error is not None:
            raise Invalid(f"{self.label}: {error} (correct the field first)")
        return self.value

    def set(self, value, text: str | None = None) -> None:
        """Show ``value`` (from the server) as the field's good value; a note goes. The text is
        left alone when it already means ``value`` (a browser typing ``0.`` keeps its ``.``).
        Takes no lock: it is called from the panels' drawing, which an edit may be waiting for."""
        self.value, self.error = value, None
        self.note.visible = False
        if text is None:
            try:
                if self.rule.parse(self.input.value) == value:
                    return
            except ValueError:
                pass
            text = self.rule.show(value)
        self._text = text
        self.input.value = text

    def blank(self) -> None:
        """Show nothing (nothing to edit: no obstacle selected); the value stays as it was."""
        self.error, self._text = None, ""
        self.note.visible = False
        self.input.value = ""

    @property
    def disabled(self) -> bool:
        return self.input.disabled

    @disabled.setter
    def disabled(self, disabled: bool) -> None:
        self.input.disabled = disabled

    @property
    def visible(self) -> bool:
        return self.input.visible

    @visible.setter
    def visible(self, visible: bool) -> None:
        self.input.visible = visible
        self.note.visible = visible and self.error is not None

    # ------------------------------------------------------------------ edits
    def _edited(self, event) -> None:
        if event.client is None:
            return  # the server's own change (set)
        with self._lock:
            text = self.input.value  # the newest text: callbacks of fast keystrokes may run out of order
            if text == self._text:
                return
            self._text = text
            try:
                value = self.rule.parse(text)
                if self.on_change is not None:
                    self.on_change(value)
            except ValueError as error:
                self.refuse(str(error))
                return
            self.value, self.error = value, None
            self.note.visible = False

    def recheck(self) -> None:
        """Check the shown text again, when the rule depends on another input that changed (the
        planner whose options these are): a value that no longer fits gets the note, one that
        fits again loses it."""
        with self._lock:
            try:
                value = self.rule.parse(self._text)
            except ValueError as error:
                self.refuse(str(error))
                return
            self.value, self.error = value, None
            self.note.visible = False

    def refuse(self, reason: str) -> None:
        """Show why the typed value is not applied; the last good value stays."""
        with self._lock:
            self.error = reason
            unit = f" {self.rule.unit}" if self.rule.unit else ""
            shown = self.rule.show(self.value)
            still = f"{shown}{unit}" if shown else "empty"
            self.note.content = f"**Not applied:** {reason}; still {still}"
            self.note.visible = self.input.visible


def checked(*fields: Field) -> list:
    """The values of ``fields``, or :class:`Invalid` for the first that shows a refused edit."""
    return [field.checked() for field in fields]
