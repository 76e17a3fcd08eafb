"""Global planners, by name, and the one factory that builds them.

``make_planner(name, space, checker, options=..., sampler=..., observer=...)`` returns a
planner following :class:`workbench.planning.planners.base.Planner`: ``solve(problem,
termination) -> PlanResult``, ``graph()``, ``clear()``, ``clear_query()``; roadmap planners
also have ``construct(termination, ...)``. The RDT planners run bidirectionally unless
``options`` say ``bidirectional=False``.
"""

from __future__ import annotations

from workbench.planning.local_planner import LocalPlanner
from workbench.planning.options import (
    OPTIONS,
    ROADMAP_PLANNERS,
    TREE_PLANNERS,
    PlannerOptions,
    PRMOptions,
    PRMStarOptions,
    RDTOptions,
    RDTPRMOptions,
    check_planner_name,
    check_sampler_name,
    options_from_dict,
)
from workbench.planning.planners.base import GrowthBatch, GrowthObserver, Planner
from workbench.planning.planners.prm import PRMClassic, PRMStar, PRMVisibility
from workbench.planning.planners.rdt import RDTClassic, RDTConnect, RDTVisibility
from workbench.planning.planners.rdtprm import RDTPRM

PLANNERS = {
    "rdt-classic": RDTClassic,
    "rdt-visibility": RDTVisibility,
    "rdt-connect": RDTConnect,
    "rdtprm": RDTPRM,
    "prm-classic": PRMClassic,
    "prm-visibility": PRMVisibility,
    "prm-star": PRMStar,
}


def make_planner(name: str, space, checker, *, options: PlannerOptions | dict | None = None, sampler="uniform",
                 observer: GrowthObserver | None = None, local_planner: LocalPlanner | None = None) -> Planner:
    """The planner ``name`` over ``space`` and ``checker``: the one place planners are built.

    Parameters
    ----------
    options : the planner's options object, or a mapping of option names to values (a
        scene's ``planner.options``; an unknown name or a value of the wrong kind is a
        ``ValueError`` naming it).
    sampler : a name of :data:`workbench.planning.sampling.SAMPLERS` or a sampler object.
    observer : receives the planner's growth in batches (see ``base.GrowthBatch``).
    local_planner : default: a :class:`LocalPlanner` over ``space`` and ``checker``.
    """
    check_planner_name(name)
    if isinstance(sampler, str):
        check_sampler_name(sampler)
    if options is None or isinstance(options, dict):
        options = options_from_dict(name, options)
    elif not isinstance(options, OPTIONS[name]):
        raise ValueError(f"planner {name!r} takes {OPTIONS[name].__name__}, not {type(options).__name__}")
    return PLANNERS[name](space, checker, options, local_planner=local_planner, sampler=sampler, observer=observer)


__all__ = [
    "OPTIONS",
    "PLANNERS",
    "RDTPRM",
    "ROADMAP_PLANNERS",
    "TREE_PLANNERS",
    "GrowthBatch",
    "GrowthObserver",
    "PRMClassic",
    "PRMOptions",
    "PRMStar",
    "PRMStarOptions",
    "PRMVisibility",
    "Planner",
    "RDTClassic",
    "RDTConnect",
    "RDTOptions",
    "RDTPRMOptions",
    "RDTVisibility",
    "make_planner",
]
