"""The settings of one plan request, in one model: what ``workbench plan``'s flags, the REST
``plan`` job's parameters, the GUI's Plan tab and :func:`workbench.plan`'s arguments all
become. Each face validates its input here once (a bad value is an error naming the field),
and everything below trusts it (docs/architecture.md, "One settings model").

Settings left out (``None``) come from the scene's ``planner`` section, whose fields have the
same types (:class:`workbench.scenes.schema.PlannerSettings`). Pydantic only, like the schema.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field, StrictBool, ValidationError, ValidationInfo, field_validator

from workbench.scenes.schema import (
    Name,
    PlannerName,
    Resolution,
    SamplerName,
    SceneError,
    Seed,
    TimeLimit,
    _finite_everywhere,
    field_errors,
    fitting_options,
)


class PlanSettings(BaseModel):
    """A plan request's settings over the scene's (``None``: the scene's)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)

    planner: PlannerName | None = Field(None, description="a planner of the catalogue; default: the scene's")
    bidirectional: StrictBool | None = Field(None, description="tree planners: grow a second tree from the goal")
    sampler: SamplerName | None = Field(None, description="a sampler of the catalogue; default: the scene's")
    sampler_options: dict[str, Any] | None = Field(
        None, description="the sampler's parameters, merged over the scene's when it is the scene's sampler")
    options: dict[str, Any] | None = Field(
        None, description="planner options, merged over the scene's when it is the scene's planner")
    seed: Seed | None = Field(None, description="default: the scene's")
    time_limit: TimeLimit | None = Field(None, description="seconds; default: the scene's")
    task: Name | None = Field(None, description="one of the scene's named tasks")
    resolution: Resolution | None = Field(None, description="metric units; default: the scene's, else the robot's")
    use_via: StrictBool = Field(True, description="with task: plan it through its intermediate configurations, "
                                                  "segment by segment (false: undivided, as `workbench plan --no-via`)")

    _fit = field_validator("options", "sampler_options")(lambda value, info: fitting_options(value, info))
    _finite = field_validator("options", "sampler_options")(_finite_everywhere)

    @field_validator("use_via")
    @classmethod
    def _via_needs_a_task(cls, use_via: bool, info: ValidationInfo) -> bool:
        if not use_via and info.data.get("task") is None:
            raise ValueError("only a task has intermediate configurations (name the task)")
        return use_via

    @classmethod
    def checked(cls, **values) -> PlanSettings:
        """The settings of ``values`` (``None``: the scene's), or a :class:`SceneError` naming every
        bad field: the check of callers that are not pydantic models themselves (the library
        call, the command line)."""
        try:
            return cls.model_validate(values)
        except ValidationError as error:
            raise SceneError(field_errors(error)) from None


__all__ = ["PlanSettings"]
