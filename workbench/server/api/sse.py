"""Server-sent events (the text/event-stream format) as the jobs API writes and reads them."""

from __future__ import annotations

import json
from typing import Any


def format_event(index: int, event_type: str, data: Any) -> str:
    """One event: its index (for resuming with Last-Event-ID), type and JSON data."""
    return f"id: {index}\nevent: {event_type}\ndata: {json.dumps(data)}\n\n"


class EventParser:
    """Reads an event stream line by line: :meth:`feed` returns ``{"id", "event", "data"}``
    when a line completes an event, else ``None`` (comments and retry hints are skipped)."""

    def __init__(self) -> None:
        self._event: dict = {}

    def feed(self, line: str) -> dict | None:
        if line.startswith("id: "):
            self._event["id"] = int(line[4:])
        elif line.startswith("event: "):
            self._event["event"] = line[7:]
        elif line.startswith("data: "):
            self._event["data"] = json.loads(line[6:])
        elif line == "" and "id" in self._event:
            event, self._event = self._event, {}
            return event
        return None
