"""The options of every planner, without the geometry stack: scene files and job submissions
are checked against these in processes that never plan. Which planner has which options is
the catalogue's (:mod:`workbench.planning.catalog`)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class PlannerOptions:
    """Options every planner has.

    Parameters
    ----------
    observer_batch : growth additions (vertices plus edges) buffered before the observer is
        called; it is always called once more before ``solve`` returns.
    """

    observer_batch: int = 64


@dataclass
class RDTOptions(PlannerOptions):
    """Options of the RDT planners.

    Parameters
    ----------
    bidirectional : grow a second tree from the goal(s) and alternate.
    step_size : classic rule's step, metric units (default: 10 resolutions); for the connect
        rule, how far an extension goes at most (default: along the whole line, the study's
        rule; a bounded step checks less of lines toward far samples).
    goal_bias : probability of using a goal as the sample (unidirectional form only).
    sample_batch : samples drawn from the sampler per call.
    join : how the connect rule's other tree tries to reach a new vertex: ``"connect"`` (as
        far as the line is free, adding the vertex reached) or ``"visibility"`` (only if the
        whole line is free; checked in bisection order, a blocked line costs a few checks).
    """

    bidirectional: bool = True
    step_size: float | None = None
    goal_bias: float = 0.05
    sample_batch: int = 64
    join: str = "connect"

    def __post_init__(self) -> None:
        if self.join not in RDT_JOINS:
            raise ValueError(f"rdt join must be one of {list(RDT_JOINS)}, got {self.join!r}")
        if self.step_size is not None and not self.step_size > 0:
            raise ValueError(f"rdt step_size must be a positive number of metric units, got {self.step_size!r}")


RDT_JOINS = ("connect", "visibility")


@dataclass
class RDTPRMOptions(PlannerOptions):
    """Options of RDTPRM (one RDT-connect tree per goal and one at the start).

    Parameters
    ----------
    mode : ``"connect-break"`` stops at the first goal connected to the start;
        ``"connect-all"`` plans until every usable goal is connected (or the termination).
    qualities : one score per goal of the problem's goal set (higher is better); chooses the
        goal whose path is returned among the reached ones. Default: all equal, so the first
        goal reached (connect-break) or the one with the shortest path (connect-all).
    goal_sampling : probability that a goal tree grows toward a configuration drawn near its
        own goal (normal, per active joint) instead of the sampler's next sample: grasps sit
        in narrow pockets beside the object, which uniform samples seldom lead out of (on the
        study's grasp scenes 0.9 needs a fifth fewer checks than 0.5, and 0 mostly fails).
    goal_radius : standard deviation of those draws, as a fraction of each joint's range.
    sample_batch : samples drawn from the sampler per call.
    """

    mode: str = "connect-break"
    qualities: list[float] | None = None
    goal_sampling: float = 0.9
    goal_radius: float = 0.1
    sample_batch: int = 64

    def __post_init__(self) -> None:
        if self.mode not in RDTPRM_MODES:
            raise ValueError(f"rdtprm mode must be one of {list(RDTPRM_MODES)}, got {self.mode!r}")
        if not 0.0 <= self.goal_sampling <= 1.0:
            raise ValueError(f"rdtprm goal_sampling is a probability, got {self.goal_sampling!r}")


RDTPRM_MODES = ("connect-break", "connect-all")


@dataclass
class PRMOptions(PlannerOptions):
    """Options of the PRM planners.

    Parameters
    ----------
    max_samples : building is complete after this many samples drawn (free or not).
    stable_samples : building is complete once the component count has not changed for this
        many free samples. With neither set, the roadmap grows until the query is solved or
        the termination fires.
    radius : connection radius of PRM-classic, metric units (default: a quarter of the
        diagonal over the active joints).
    max_neighbors : PRM-classic tries at most this many neighbours per sample.
    sample_batch : samples drawn and collision-checked per batch.
    """

    max_samples: int | None = None
    stable_samples: int | None = None
    radius: float | None = None
    max_neighbors: int = 15
    sample_batch: int = 32


@dataclass
class PRMStarOptions(PRMOptions):
    """PRM* options: ``improve_samples`` more samples are drawn after the first solution
    (``None``: keep improving until the termination fires)."""

    improve_samples: int | None = 300


def check_option_kind(planner: str, key: str, default, value) -> None:
    """Reject a value of option ``key`` whose kind differs from the option's default (numbers
    stay numbers), a negative or non-finite number, and a probability above 1."""
    if value is None:
        return
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(default, float) or (default is None and key in _FLOAT_OPTIONS):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif default is None and key in _INT_OPTIONS:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(default, str):
        ok = isinstance(value, str)
    else:
        ok = True
    if not ok:
        raise ValueError(f"planner {planner!r} option {key!r}: {value!r} is not a {_kind_name(default, key)}")
    if isinstance(value, (int, float)) and not isinstance(value, bool) and value < 0:
        raise ValueError(f"planner {planner!r} option {key!r} must not be negative, got {value!r}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"planner {planner!r} option {key!r} must be a finite number, got {value!r}")
    if key in _PROBABILITY_OPTIONS and value > 1:
        raise ValueError(f"planner {planner!r} option {key!r} is a probability in [0, 1], got {value!r}")


_FLOAT_OPTIONS = frozenset({"step_size", "radius"})
_PROBABILITY_OPTIONS = frozenset({"goal_bias", "goal_sampling"})
_INT_OPTIONS = frozenset({"max_samples", "stable_samples", "improve_samples"})


def _kind_name(default, key: str) -> str:
    if isinstance(default, bool):
        return "boolean"
    if isinstance(default, int) or key in _INT_OPTIONS:
        return "whole number"
    if isinstance(default, str):
        return "string"
    return "number"
