"""The error body every route answers with, and the error statuses each route declares in the
OpenAPI document."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field


class ErrorPublic(BaseModel):
    detail: str = Field(..., description="what is wrong, naming the field or resource")
    errors: list[dict[str, Any]] | None = Field(None, description="422 of request validation: one entry per problem")


_DESCRIPTIONS = {
    400: "the Host header does not name this server",
    401: "the access token is missing or wrong",
    403: "a cross-site request, or a user who may not: a viewer, another user's shared scene",
    404: "no such robot, scene, job or artefact",
    409: "read-only, exists already, or the job is in the wrong state",
    413: "the body is larger than the server's limit",
    415: "the body is not JSON",
    422: "invalid input; the message names the field",
    431: "the request's headers are larger than the server's limit",
    503: "the job queue is full or the store cannot write; retry later",
}
ALWAYS = (400, 401, 431, 503)
CHANGES = (403, 413, 415, 422)


def errors(*statuses: int, changes: bool = False) -> dict:
    """The ``responses`` of a route: the statuses given, those every route can answer (400,
    401, 503) and, for a state-changing route, those of its body (403, 413, 415, 422)."""
    codes = sorted(set(statuses) | set(ALWAYS) | (set(CHANGES) if changes else set()))
    return {code: {"model": ErrorPublic, "description": _DESCRIPTIONS[code]} for code in codes}
