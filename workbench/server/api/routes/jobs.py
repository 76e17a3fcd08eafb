"""``/api/jobs``: submit (202), list, read, cancel, results, artefacts and a live event stream.

The event stream (``GET /api/jobs/{id}/events``) is server-sent events: ``id`` is the event's
index, ``event`` its type (``state``, ``progress``, ``growth``, ...), ``data`` its JSON. It
resumes after ``?after=<index>`` or the ``Last-Event-ID`` header and ends after the job's
final ``state`` event.
"""

from __future__ import annotations

import asyncio
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Header, Query, Response, status
from fastapi.responses import FileResponse, StreamingResponse
from pydantic import BaseModel, ConfigDict, Field
from starlette.concurrency import run_in_threadpool

from workbench.server.api.deps import EngineDep
from workbench.server.api.sse import format_event
from workbench.server.engine import JOB_KINDS, JOB_STATES, Engine
from workbench.server.store import FINAL_STATES

router = APIRouter(prefix="/jobs", tags=["jobs"])

JobState = Literal["queued", "running", "succeeded", "failed", "cancelled", "interrupted"]
assert set(JobState.__args__) == set(JOB_STATES)
POLL_INTERVAL_S = 0.1
KEEPALIVE_S = 15.0


class JobCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    kind: str = Field(..., description=f"one of the engine's job kinds: {sorted(JOB_KINDS)}")
    scene: str | dict[str, Any] | None = Field(
        None, description="a scene id (GET /api/scenes) or a whole scene; default: the server's default scene")
    params: dict[str, Any] = Field(default_factory=dict, description="the kind's parameters")


class ArtefactPublic(BaseModel):
    name: str
    media_type: str
    size: int


class JobPublic(BaseModel):
    id: str
    kind: str
    scene: str | None
    state: JobState
    params: dict[str, Any]
    progress: dict[str, Any]
    summary: dict[str, Any]
    error: str | None
    created_at: str | None
    started_at: str | None
    finished_at: str | None
    duration_s: float | None
    event_count: int
    artefacts: list[ArtefactPublic] = []


class JobsPublic(BaseModel):
    data: list[JobPublic]
    count: int


class JobKindPublic(BaseModel):
    name: str
    description: str
    needs_scene: bool
    params: dict[str, Any]


@router.get("/kinds", response_model=list[JobKindPublic])
def list_job_kinds() -> list[JobKindPublic]:
    """The kinds this server runs, with the JSON Schema of their parameters."""
    return [JobKindPublic(name=k.name, description=k.description, needs_scene=k.needs_scene,
                          params=k.params.model_json_schema()) for k in JOB_KINDS.values()]


@router.post("", response_model=JobPublic, status_code=status.HTTP_202_ACCEPTED)
def create_job(job_in: JobCreate, engine: EngineDep, response: Response) -> dict:
    """Queue a job; poll ``GET /api/jobs/{id}`` or follow its events."""
    job = engine.submit(job_in.kind, job_in.params, job_in.scene)
    response.headers["Location"] = f"/api/jobs/{job['id']}"
    return job


@router.get("", response_model=JobsPublic)
def list_jobs(engine: EngineDep, state: JobState | None = None, kind: str | None = None,
              limit: Annotated[int, Query(ge=1, le=500)] = 50, offset: Annotated[int, Query(ge=0)] = 0) -> dict:
    """Newest first."""
    jobs = engine.jobs(limit=limit, offset=offset, state=state, kind=kind)
    return {"data": jobs, "count": len(jobs)}


@router.get("/{job_id}", response_model=JobPublic)
async def read_job(job_id: str, engine: EngineDep) -> dict:
    """The job's state, progress and summary. (``async``: two indexed SQLite reads of a few
    microseconds, which never wait for the writer in WAL mode; a thread-pool round trip would
    cost far more than the read under load.)"""
    return engine.job(job_id)


@router.post("/{job_id}/cancel", response_model=JobPublic, status_code=status.HTTP_202_ACCEPTED)
def cancel_job(job_id: str, engine: EngineDep) -> dict:
    """Ask a queued or running job to stop (409 if it has finished); it ends ``cancelled``."""
    return engine.cancel(job_id)


@router.get("/{job_id}/result")
def read_result(job_id: str, engine: EngineDep) -> dict:
    """The result of a finished job (409 while it is queued or running, or if it has none)."""
    return engine.result(job_id)


@router.get("/{job_id}/artefacts", response_model=list[ArtefactPublic])
def list_artefacts(job_id: str, engine: EngineDep) -> list[dict]:
    return engine.job(job_id)["artefacts"]


@router.get("/{job_id}/artefacts/{name}")
def read_artefact(job_id: str, name: str, engine: EngineDep) -> FileResponse:
    path, media_type = engine.store.artefact(job_id, name)
    return FileResponse(path, media_type=media_type, filename=name)


@router.get("/{job_id}/events", response_class=StreamingResponse,
            responses={200: {"content": {"text/event-stream": {}}, "description": "server-sent events"}})
def stream_events(job_id: str, engine: EngineDep, after: Annotated[int | None, Query(ge=-1)] = None,
                  last_event_id: Annotated[str | None, Header()] = None) -> StreamingResponse:
    """Events with an index greater than ``after`` (or ``Last-Event-ID``), then new ones as
    they come, until the job has ended."""
    engine.job(job_id)  # 404 before the stream starts
    start = after if after is not None else _parse_index(last_event_id)
    return StreamingResponse(_events(engine, job_id, start), media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})


def _parse_index(text: str | None) -> int:
    try:
        return max(-1, int(text)) if text is not None else -1
    except ValueError:
        return -1


async def _events(engine: Engine, job_id: str, after: int):
    yield "retry: 1000\n\n"
    quiet = 0.0
    while True:
        events, state, count = await run_in_threadpool(engine.store.events_since, job_id, after, 500)
        for event in events:
            after = event["index"]
            yield format_event(after, event["type"], event["data"])
            if event["type"] == "state" and event["data"].get("state") in FINAL_STATES:
                return
        if events:
            quiet = 0.0
            continue
        if state in FINAL_STATES and after >= count - 1:
            return
        await asyncio.sleep(POLL_INTERVAL_S)
        quiet += POLL_INTERVAL_S
        if quiet >= KEEPALIVE_S:
            quiet = 0.0
            yield ": keep-alive\n\n"
