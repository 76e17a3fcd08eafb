"""What the command line prints, in one style: counts with thousands separators, durations
with their unit always written (ms below a second, s above), and progress bars on stderr
while long work runs (tqdm; nothing when the output is JSON or stderr is not watched)."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager


def count(value) -> str:
    """A whole number with separators: ``10,820``; a fractional one (a mean) with one decimal."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, float) and not value.is_integer():
        return f"{value:,.1f}"
    return f"{int(value):,}"


def duration(seconds) -> str:
    """``4.2 ms`` below a second, ``1.25 s`` up to a minute, ``3 min 20 s`` above."""
    if seconds is None or (isinstance(seconds, float) and math.isnan(seconds)):
        return "–"
    if seconds < 1.0:
        return f"{1000 * seconds:.1f} ms"
    if seconds < 60.0:
        return f"{seconds:.2f} s"
    minutes, rest = divmod(round(seconds), 60)
    return f"{minutes} min {rest} s"


def milliseconds(seconds) -> str:
    """A time in a column of milliseconds (the unit in the column's header): ``1,311.3``."""
    return "–" if seconds is None else f"{1000 * seconds:,.1f}"


def percent(fraction) -> str:
    return "–" if fraction is None else f"{100 * fraction:.1f} %"


@contextmanager
def progress_bar(total: int | None, description: str, unit: str = "step",
                 quiet: bool = False, every: bool = False) -> Iterator[Callable[..., None]]:
    """A progress bar on stderr for ``total`` units of work; yields ``report(done, total=None,
    note=None)``, which moves it to ``done`` (``note``: what runs now). ``quiet`` (JSON output)
    shows nothing; ``every`` redraws it at every report (for a few slow steps, such as scan
    poses or exploration iterations, each of which should be seen; otherwise at most ten times
    a second). The bar disappears when the work ends, so only the result stays."""
    if quiet:
        yield lambda done, total=None, note=None: None
        return
    from tqdm import tqdm

    bar = tqdm(total=total, desc=description, unit=unit, file=sys.stderr, leave=False, dynamic_ncols=True,
               **({"mininterval": 0.0, "miniters": 1} if every else {}))

    def report(done: int, new_total: int | None = None, note: str | None = None) -> None:
        if new_total is not None and new_total != bar.total:
            bar.total = new_total
        if note is not None:
            bar.set_description_str(f"{description}: {note}", refresh=False)
        step = max(0, int(done) - bar.n)
        if step:
            bar.update(step)
        elif every:
            bar.refresh()          # a new step began: show what runs now

    try:
        yield report
    finally:
        bar.close()


def steps(items: list, description: str, quiet: bool = False, name=str) -> Iterator:
    """The items one by one under a progress bar that names the one running."""
    with progress_bar(len(items), description, "step", quiet) as report:
        for done, item in enumerate(items):
            report(done, note=name(item))
            yield item
        report(len(items))

