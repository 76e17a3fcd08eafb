"""Global planners and the one factory that builds them.

``make_planner(name, space, checker, options=..., sampler=..., observer=...)`` returns a
planner following :class:`workbench.planning.planners.base.Planner`: ``solve(problem,
termination) -> PlanResult``, ``graph()``, ``clear()``, ``clear_query()``; roadmap planners
also have ``construct(termination, ...)``. The RDT planners run bidirectionally unless
``options`` say ``bidirectional=False``. Which names exist, and their classes and options, is
the catalogue's (:mod:`workbench.planning.catalog`).
"""

from __future__ import annotations

from workbench.planning import catalog
from workbench.planning.catalog import SamplerChoice, options_from_dict
from workbench.planning.local_planner import LocalPlanner
from workbench.planning.options import PlannerOptions, PRMOptions, PRMStarOptions, RDTOptions, RDTPRMOptions
from workbench.planning.planners.base import GrowthBatch, GrowthObserver, Planner
from workbench.planning.planners.prm import PRMClassic, PRMStar, PRMVisibility
from workbench.planning.planners.rdt import RDTClassic, RDTConnect, RDTVisibility
from workbench.planning.planners.rdtprm import RDTPRM


def make_planner(name: str, space, checker, *, options: PlannerOptions | dict | None = None, sampler="uniform",
                 observer: GrowthObserver | None = None, local_planner: LocalPlanner | None = None) -> Planner:
    """The planner ``name`` over ``space`` and ``checker``: the one place planners are built.

    Parameters
    ----------
    options : the planner's options object, or a mapping of option names to values (a
        scene's ``planner.options``; an unknown name or a value of the wrong kind is a
        ``ValueError`` naming it).
    sampler : a sampler's name in the catalogue, a :class:`SamplerChoice` (name and
        parameters), or a sampler object.
    observer : receives the planner's growth in batches (see ``base.GrowthBatch``).
    local_planner : default: a :class:`LocalPlanner` over ``space`` and ``checker``.
    """
    entry = catalog.planner(name)
    if isinstance(sampler, str):
        catalog.sampler(sampler)
    if options is None or isinstance(options, dict):
        options = options_from_dict(name, options)
    elif not isinstance(options, entry.options):
        raise ValueError(f"planner {name!r} takes {entry.options.__name__}, not {type(options).__name__}")
    return entry.planner_class()(space, checker, options, local_planner=local_planner, sampler=sampler,
                                 observer=observer)


__all__ = [
    "RDTPRM",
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
    "SamplerChoice",
    "make_planner",
]
