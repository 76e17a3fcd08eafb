"""Argument types of the ``workbench`` command's numeric flags: each refuses what is not a
number in its range (``nan``, ``inf``, ``1e400``, a negative count) with a message naming the
range, before any work starts (argparse prints it and exits with status 2)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def number(low: float, high: float, *, above: bool = False) -> Callable[[str], float]:
    """A float flag in [low, high] (``above``: in (low, high])."""
    bound = f"{'(' if above else '['}{low:g}, {high:g}]"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not (math.isfinite(value) and (value > low if above else value >= low) and value <= high):
            raise argparse.ArgumentTypeError(f"{text!r} is not a finite number in {bound}")
        return value

    parse.__name__ = "number"
    return parse


def count(low: int, high: int) -> Callable[[str], int]:
    """A whole-number flag in [low, high]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value} is not in [{low:,}, {high:,}]")
        return value

    parse.__name__ = "count"
    return parse


SECONDS = number(0.0, 86400.0, above=True)  # a time limit: more than nothing, at most a day
SEED = count(0, 2**63 - 1)
