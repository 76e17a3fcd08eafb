"""The built-in job kinds, one module each: ``plan``, ``bench``, ``analyse``, ``roadmap``,
``scan``, ``explore``. An engine runs the kinds it is given (:func:`builtin_kinds` unless told otherwise)."""

from __future__ import annotations

from workbench.server.jobs import JobKind
from workbench.server.kinds.analyse import ANALYSE
from workbench.server.kinds.bench import BENCH
from workbench.server.kinds.explore import EXPLORE
from workbench.server.kinds.plan import PLAN
from workbench.server.kinds.roadmap import ROADMAP
from workbench.server.kinds.scan import SCAN


def builtin_kinds() -> dict[str, JobKind]:
    return {kind.name: kind for kind in (PLAN, BENCH, ANALYSE, ROADMAP, SCAN, EXPLORE)}
