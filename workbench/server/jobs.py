"""What the store, the worker, the job kinds and the engine share: the job states, the engine's
errors, and the description of a job kind.

A job's state moves once, forward::

    queued -> running -> succeeded | failed | cancelled
    queued | running -> interrupted      (the server stopped first)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING

from pydantic import BaseModel, ConfigDict

if TYPE_CHECKING:
    from workbench.server.worker import JobContext


class JobState(StrEnum):
    QUEUED = "queued"
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELLED = "cancelled"
    INTERRUPTED = "interrupted"

    @property
    def finished(self) -> bool:
        return self in FINAL_STATES


FINAL_STATES = frozenset({JobState.SUCCEEDED, JobState.FAILED, JobState.CANCELLED, JobState.INTERRUPTED})
ACTIVE_STATES = frozenset({JobState.QUEUED, JobState.RUNNING})


class JobError(Exception):
    """Base of the engine's errors."""


class JobRequestError(JobError, ValueError):
    """A submission that cannot run: unknown kind, invalid parameters or scene (HTTP 422)."""


class JobStateError(JobError):
    """The job is not in a state that allows the request (HTTP 409)."""


class NotAllowedError(JobError):
    """The user may not do this: a viewer that changes something, a change of another user's
    shared scene (HTTP 403)."""


class QueueFullError(JobError):
    """Too many jobs are waiting, in all or from one client (HTTP 503: retry later)."""


class KindParams(BaseModel):
    """Base of a job kind's parameter model: unknown parameters are an error."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


@dataclass(frozen=True)
class JobKind:
    """A kind of job: a runner ``run(context) -> dict`` (importable at module level: workers
    receive it by reference), a model of its parameters, and an optional ``check(params,
    scene, limits)`` run at submission (raises :class:`JobRequestError`)."""

    name: str
    run: Callable[[JobContext], dict]
    params: type[KindParams]
    check: Callable | None = None
    needs_scene: bool = True
    cooperative_cancel: bool = True  # False: cancelling kills and replaces the worker
    # artefacts of earlier jobs the job reads, ``inputs(params) -> [(job_id, name)]``: the engine
    # refuses the submission when one is missing, the worker finds them with context.input_path
    inputs: Callable | None = None
    description: str = ""
