"""Global planners, by name.

``PLANNERS[name]`` is a planner class: ``planner = PLANNERS[name](space, checker, options)``
with ``options = PLANNERS[name].Options(...)``, then ``planner.solve(problem, termination)
-> PlanResult``, ``planner.graph() -> PlannerGraph`` and ``planner.clear()``; roadmap
planners also have ``construct(termination, ...)`` and ``clear_query()``. The RDT planners run
bidirectionally unless ``Options(bidirectional=False)``.
"""

from __future__ import annotations

from workbench.planning.planners.prm import PRMClassic, PRMOptions, PRMStar, PRMStarOptions, PRMVisibility
from workbench.planning.planners.rdt import RDTClassic, RDTConnect, RDTOptions, RDTVisibility

PLANNERS = {
    "rdt-classic": RDTClassic,
    "rdt-visibility": RDTVisibility,
    "rdt-connect": RDTConnect,
    "prm-classic": PRMClassic,
    "prm-visibility": PRMVisibility,
    "prm-star": PRMStar,
}

TREE_PLANNERS = frozenset({"rdt-classic", "rdt-visibility", "rdt-connect"})
"""Planners with a ``bidirectional`` option."""

__all__ = ["PLANNERS", "TREE_PLANNERS", "PRMClassic", "PRMOptions", "PRMStar", "PRMStarOptions", "PRMVisibility", "RDTClassic",
           "RDTConnect", "RDTOptions", "RDTVisibility"]
