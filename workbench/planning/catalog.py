"""The catalogue of planners and samplers: each one the workbench builds by name is declared
here once, with its family, its options and what it needs. Every list of names (the CLI's
help and choices, the REST schema's enumerations, the GUI's dropdowns, the roadmap and
exploration code) is read from it, so a new planner or sampler is its module plus one line
below (docs/architecture.md, "The catalogue").

Importable without the geometry stack: an entry names its class as ``"module:Class"``, imported
only when something is built (a class object works too, e.g. in a test).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, fields
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, StrictBool, ValidationError, field_validator

from workbench.planning.options import (
    PlannerOptions,
    PRMOptions,
    PRMStarOptions,
    RDTOptions,
    RDTPRMOptions,
    check_option_kind,
)

Family = Literal["tree", "roadmap", "goal-set"]
FAMILIES: dict[str, str] = {
    "tree": "single-query trees from the start and the goal(s) (bidirectional option)",
    "roadmap": "multi-query roadmaps: can be built once, stored and queried (workbench roadmap)",
    "goal-set": "made for goal sets: one tree per goal (a grasp set), trees merge like roadmap components",
}


def _load(reference):
    """The object ``"module:name"`` refers to (imported now), or the object itself."""
    if not isinstance(reference, str):
        return reference
    module, _, name = reference.partition(":")
    return getattr(importlib.import_module(module), name)


@dataclass(frozen=True)
class PlannerEntry:
    """One planner: its name, family, options class and class (``"module:Class"``), and one line
    saying what it does."""

    name: str
    family: Family
    options: type[PlannerOptions]
    builds: str | type
    summary: str

    @property
    def bidirectional(self) -> bool:
        """Whether the planner has the ``bidirectional`` option (``--unidirectional``, ``NAME:uni``)."""
        return any(f.name == "bidirectional" for f in fields(self.options))

    def planner_class(self) -> type:
        return _load(self.builds)


# ---------------------------------------------------------------------- sampler parameters
class SamplerParameters(BaseModel):
    """Parameters of a sampler (none): a subclass per sampler that has some."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)

    def check_dimensions(self, dimensions: int) -> None:
        """Refuse what cannot be sampled over ``dimensions`` active joints (ValueError)."""


class HaltonParameters(SamplerParameters):
    scramble: StrictBool = Field(False, description="scipy's seeded Owen-type scrambling (still deterministic)")
    skip: int = Field(1, ge=0, le=10**9, description="elements of the sequence dropped first (the first is the "
                                                    "lower corner)")


MAX_GRID_POINTS = 10**7


class GridParameters(SamplerParameters):
    per_axis: int = Field(4, ge=1, le=1000, description="grid points per active joint: per_axis ** joints in all")
    shuffle: StrictBool = Field(False, description="visit the points in a seeded random order")
    max_samples: int = Field(10**6, ge=1, le=MAX_GRID_POINTS, description="refuse a grid with more points")

    def check_dimensions(self, dimensions: int) -> None:
        total = self.per_axis ** dimensions
        if total > self.max_samples:
            raise ValueError(f"per_axis: a grid of {self.per_axis} per axis over {dimensions} joints has "
                             f"{self.per_axis}**{dimensions} = {total:,} points, more than max_samples = "
                             f"{self.max_samples:,}")


class _Sourced(SamplerParameters):
    source: str = Field("uniform", description="the base sampler the candidates come from, with its default "
                                               "parameters (uniform, halton, grid)")

    @field_validator("source")
    @classmethod
    def _source_is_plain(cls, name: str) -> str:
        if name not in source_names():
            raise ValueError(f"source must be one of {list(source_names())}, not {name!r}")
        return name


class DispersionParameters(_Sourced):
    pool_size: int = Field(2000, ge=1, le=10**6, description="candidates per refill; each sample is the one "
                                                            "farthest from all before")


class _Filter(_Sourced):
    max_candidates_per_sample: int = Field(100, ge=1, le=10**6, description="candidates tried per sample asked for "
                                                                           "before a call returns fewer")


def _length(what: str):
    return Field(None, gt=0, le=1e6, description=f"{what}, metric units (default: 10 resolutions)")


class BridgeParameters(_Filter):
    length: float | None = _length("the distance between a bridge's two colliding ends")


class NearObstacleParameters(_Filter):
    distance: float | None = _length("how far the Gaussian neighbour lies")


class FarFromObstacleParameters(_Filter):
    clearance: float | None = _length("the free ball's radius around a sample")


@dataclass(frozen=True)
class SamplerEntry:
    """One sampler: its name, kind (``base``, or ``filter``: it keeps some of a base sampler's
    samples and needs the collision checker), its parameters and its class."""

    name: str
    kind: Literal["base", "filter"]
    parameters: type[SamplerParameters]
    builds: str | type
    summary: str

    def sampler_class(self) -> type:
        return _load(self.builds)


# ---------------------------------------------------------------------- the catalogue
_RDT = "workbench.planning.planners.rdt"
_PRM = "workbench.planning.planners.prm"
_SAMPLING = "workbench.planning.sampling"

PLANNERS: dict[str, PlannerEntry] = {entry.name: entry for entry in (
    PlannerEntry("rdt-classic", "tree", RDTOptions, f"{_RDT}:RDTClassic", "RDT, a fixed step toward each sample"),
    PlannerEntry("rdt-visibility", "tree", RDTOptions, f"{_RDT}:RDTVisibility",
                 "RDT, a sample joins only if the whole line is free"),
    PlannerEntry("rdt-connect", "tree", RDTOptions, f"{_RDT}:RDTConnect",
                 "RDT, as far along the line as it is free"),
    PlannerEntry("rdtprm", "goal-set", RDTPRMOptions, "workbench.planning.planners.rdtprm:RDTPRM",
                 "one RDT-connect tree per goal and one at the start, merged like PRM components"),
    PlannerEntry("prm-classic", "roadmap", PRMOptions, f"{_PRM}:PRMClassic", "PRM, connect within a radius"),
    PlannerEntry("prm-visibility", "roadmap", PRMOptions, f"{_PRM}:PRMVisibility",
                 "visibility PRM: guards and connectors only"),
    PlannerEntry("prm-star", "roadmap", PRMStarOptions, f"{_PRM}:PRMStar",
                 "PRM* (k-nearest), asymptotically optimal: keeps improving after the first solution"),
)}
"""Every planner, by name, in the order lists show them."""

SAMPLERS: dict[str, SamplerEntry] = {entry.name: entry for entry in (
    SamplerEntry("uniform", "base", SamplerParameters, f"{_SAMPLING}:UniformSampler", "uniform random (seeded)"),
    SamplerEntry("halton", "base", HaltonParameters, f"{_SAMPLING}:HaltonSampler",
                 "the Halton sequence (deterministic)"),
    SamplerEntry("grid", "base", GridParameters, f"{_SAMPLING}:GridSampler",
                 "the points of a regular grid (per_axis ** joints of them)"),
    SamplerEntry("dispersion", "base", DispersionParameters, f"{_SAMPLING}:DispersionSampler",
                 "farthest point: each sample as far from the others as a pool offers"),
    SamplerEntry("bridge", "filter", BridgeParameters, f"{_SAMPLING}:BridgeSampler",
                 "bridge test: free midpoints of colliding pairs (narrow passages)"),
    SamplerEntry("near-obstacle", "filter", NearObstacleParameters, f"{_SAMPLING}:NearObstacleSampler",
                 "Gaussian sampling: free samples near the boundary of the obstacles"),
    SamplerEntry("far-from-obstacle", "filter", FarFromObstacleParameters, f"{_SAMPLING}:FarFromObstacleSampler",
                 "free samples with a free ball around them"),
)}
"""Every sampler, by name, in the order lists show them."""


# ---------------------------------------------------------------------- reading it
def planner_names(family: str | None = None) -> tuple[str, ...]:
    """The planners' names (of one family), in catalogue order."""
    return tuple(name for name, entry in PLANNERS.items() if family is None or entry.family == family)


def bidirectional_planners() -> tuple[str, ...]:
    """The planners with a ``bidirectional`` option."""
    return tuple(name for name, entry in PLANNERS.items() if entry.bidirectional)


def sampler_names(kind: str | None = None) -> tuple[str, ...]:
    """The samplers' names (of one kind: ``base`` or ``filter``), in catalogue order."""
    return tuple(name for name, entry in SAMPLERS.items() if kind is None or entry.kind == kind)


def planner(name: str) -> PlannerEntry:
    """The catalogue entry of planner ``name``; a ValueError naming the known ones otherwise."""
    if name not in PLANNERS:
        raise ValueError(f"unknown planner {name!r}; known: {list(PLANNERS)}")
    return PLANNERS[name]


def sampler(name: str) -> SamplerEntry:
    """The catalogue entry of sampler ``name``; a ValueError naming the known ones otherwise."""
    if name not in SAMPLERS:
        raise ValueError(f"unknown sampler {name!r}; known: {list(SAMPLERS)}")
    return SAMPLERS[name]


def source_names() -> tuple[str, ...]:
    """The samplers a filter or the dispersion sampler can draw its candidates from: base
    samplers that do not draw from another themselves."""
    return tuple(name for name, entry in SAMPLERS.items()
                 if entry.kind == "base" and not issubclass(entry.parameters, _Sourced))


def check_planner_name(name: str, family: str | None = None) -> str:
    entry = planner(name)
    if family is not None and entry.family != family:
        raise ValueError(f"{name!r} is a {entry.family} planner; this needs a {family} planner: "
                         f"{list(planner_names(family))}")
    return name


def check_sampler_name(name: str) -> str:
    sampler(name)
    return name


def describe_planners(family: str | None = None) -> str:
    """``name (family)`` for each planner, for help texts."""
    return ", ".join(name if family else f"{name} ({PLANNERS[name].family})" for name in planner_names(family))


def describe_samplers() -> str:
    """``name`` and its parameters for each sampler, for help texts."""
    parts = []
    for name, entry in SAMPLERS.items():
        keys = list(entry.parameters.model_fields)
        parts.append(f"{name} ({', '.join(keys)})" if keys else name)
    return ", ".join(parts)


# ---------------------------------------------------------------------- options and choices
def options_from_dict(name: str, values: dict | None = None, **overrides) -> PlannerOptions:
    """The options of planner ``name`` from a mapping (a scene's ``planner.options``), with
    ``overrides`` on top (``None`` values are left out). An unknown option is an error naming
    it and the planner's options; a value of the wrong kind is an error naming the option."""
    cls = planner(name).options
    merged = {**(values or {}), **{k: v for k, v in overrides.items() if v is not None}}
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(merged) - set(known))
    if unknown:
        raise ValueError(f"planner {name!r} has no option(s) {unknown}; its options: {sorted(known)}")
    for key, value in merged.items():
        check_option_kind(name, key, known[key].default, value)
    return cls(**merged)


@dataclass(frozen=True)
class SamplerChoice:
    """A sampler by name with its validated parameters: what a planner builds its sampler from
    (:func:`workbench.planning.sampling.make_sampler`)."""

    name: str
    parameters: SamplerParameters

    @property
    def options(self) -> dict:
        """The parameters given (defaults left out), as a scene or a request writes them."""
        return self.parameters.model_dump(exclude_unset=True)

    def __str__(self) -> str:
        return self.name


def sampler_choice(name: str, options: dict | None = None) -> SamplerChoice:
    """Sampler ``name`` with ``options``, validated: an unknown sampler or parameter, or a value
    out of range, is a ValueError naming it (``sampler_options.per_axis: ...``)."""
    entry = sampler(name)
    try:
        parameters = entry.parameters.model_validate(options or {})
    except ValidationError as error:
        raise ValueError(_parameter_errors(name, entry, error)) from None
    return SamplerChoice(name, parameters)


def _parameter_errors(name: str, entry: SamplerEntry, error: ValidationError) -> str:
    known = list(entry.parameters.model_fields)
    parts = []
    for item in error.errors():
        where = ".".join(str(p) for p in item["loc"])
        message = item["msg"].removeprefix("Value error, ")
        if item["type"] == "extra_forbidden":
            message = f"sampler {name!r} has no such parameter; its parameters: {known or 'none'}"
        parts.append(f"sampler_options.{where}: {message}")
    return "; ".join(parts)
