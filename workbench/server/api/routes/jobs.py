"""``/api/jobs``: submit (202), list, read, cancel, results, artefacts and a live event stream.

The event stream (``GET /api/jobs/{id}/events``) is server-sent events: ``id`` is the event's
index, ``event`` its type (``state``, ``progress``, ``growth``, ...), ``data`` its JSON. It
resumes after ``?after=<index>`` or the ``Last-Event-ID`` header (recorded events are replayed
from the store, then new ones follow as the engine records them) and ends after the job's
final ``state`` event.
"""

from __future__ import annotations

import asyncio
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Header, Query, Request, Response, status
from fastapi.responses import FileResponse, StreamingResponse
from pydantic import BaseModel, ConfigDict, Field

from workbench.server.api.deps import EngineDep
from workbench.server.api.errors import errors
from workbench.server.api.sse import format_event
from workbench.server.engine import Engine
from workbench.server.jobs import FINAL_STATES, JobState
from workbench.trajectory.formats import FORMATS, MEDIA_TYPES

FORMAT_HELP = ("json (joint_names, time_from_start, positions, velocities, accelerations), csv (a row per sample), "
               "moveit (moveit_msgs/RobotTrajectory YAML), ros2 (trajectory_msgs/JointTrajectory YAML)")

router = APIRouter(prefix="/jobs", tags=["jobs"])

KEEPALIVE_S = 15.0
REPLAY_PAGE = 500
MAX_INDEX = 2**62


class JobCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    kind: str = Field(..., description="one of the engine's job kinds (GET /api/jobs/kinds)")
    scene: str | dict[str, Any] | None = Field(
        None, description="a scene id (GET /api/scenes) or a whole scene; default: the server's default scene")
    params: dict[str, Any] = Field(default_factory=dict, description="the kind's parameters (GET /api/jobs/kinds)")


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
    owner: str | None = Field(None, description="the user who submitted it (none: a server without users)")
    artefacts: list[ArtefactPublic] = []


class JobsPublic(BaseModel):
    data: list[JobPublic]
    count: int


class JobKindPublic(BaseModel):
    name: str
    description: str
    needs_scene: bool
    params: dict[str, Any]


@router.get("/kinds", response_model=list[JobKindPublic], responses=errors())
def list_job_kinds(engine: EngineDep) -> list[dict]:
    """The kinds this server runs, with the JSON Schema of their parameters."""
    return engine.kind_descriptions()


@router.post("", response_model=JobPublic, status_code=status.HTTP_202_ACCEPTED,
             responses=errors(404, changes=True))
def create_job(job_in: JobCreate, engine: EngineDep, request: Request, response: Response) -> dict:
    """Queue a job; poll ``GET /api/jobs/{id}`` or follow its events."""
    job = engine.submit(job_in.kind, job_in.params, job_in.scene, client=request.client.host if request.client else None)
    response.headers["Location"] = f"/api/jobs/{job['id']}"
    return job


@router.get("", response_model=JobsPublic, responses=errors(422))
def list_jobs(engine: EngineDep, state: JobState | None = None, kind: str | None = None,
              limit: Annotated[int, Query(ge=1, le=500)] = 50,
              offset: Annotated[int, Query(ge=0, le=MAX_INDEX)] = 0) -> dict:
    """Newest first; ``count`` is the number of jobs in this page."""
    jobs = engine.jobs(limit=limit, offset=offset, state=state, kind=kind)
    return {"data": jobs, "count": len(jobs)}


@router.get("/{job_id}", response_model=JobPublic, responses=errors(404))
async def read_job(job_id: str, engine: EngineDep) -> dict:
    """The job's state, progress and summary. (``async``: two indexed SQLite reads of a few
    microseconds, which never wait for the writer in WAL mode; a thread-pool round trip would
    cost far more than the read under load.)"""
    return engine.job(job_id)


@router.post("/{job_id}/cancel", response_model=JobPublic, status_code=status.HTTP_202_ACCEPTED,
             responses=errors(404, 409, changes=True))
def cancel_job(job_id: str, engine: EngineDep) -> dict:
    """Ask a queued or running job to stop (409 if it has finished); it ends ``cancelled``."""
    return engine.cancel(job_id)


@router.get("/{job_id}/result", response_model=dict[str, Any], responses=errors(404, 409))
def read_result(job_id: str, engine: EngineDep) -> dict:
    """The result of a finished job (409 while it is queued or running, or if it has none)."""
    return engine.result(job_id)


@router.get("/{job_id}/artefacts", response_model=list[ArtefactPublic], responses=errors(404))
def list_artefacts(job_id: str, engine: EngineDep) -> list[dict]:
    return engine.job(job_id)["artefacts"]


@router.get("/{job_id}/artefacts/{name}", response_class=FileResponse, responses={
    **errors(404), 200: {"content": {"application/octet-stream": {}}, "description": "the file"}})
def read_artefact(job_id: str, name: str, engine: EngineDep) -> FileResponse:
    path, media_type = engine.artefact(job_id, name)
    return FileResponse(path, media_type=media_type, filename=name)


@router.get("/{job_id}/trajectory", response_class=Response, responses={
    **errors(404, 409, 422), 200: {"content": {media: {} for media in sorted(set(MEDIA_TYPES.values()))},
                                   "description": "the trajectory in the format asked for"}})
def read_trajectory(job_id: str, engine: EngineDep,
                    format: Annotated[Literal[FORMATS], Query(description=FORMAT_HELP)] = "json") -> Response:
    """A finished plan job's time-parameterised trajectory (the job needs ``params.trajectory``;
    409 says why one has none)."""
    text, media_type = engine.trajectory(job_id, format)
    return Response(text, media_type=media_type)


@router.get("/{job_id}/events", response_class=StreamingResponse, responses={
    **errors(404, 422), 200: {"content": {"text/event-stream": {}}, "description": "server-sent events"}})
def stream_events(job_id: str, engine: EngineDep, after: Annotated[int | None, Query(ge=-1, le=MAX_INDEX)] = None,
                  last_event_id: Annotated[str | None, Header()] = None) -> StreamingResponse:
    """Events with an index greater than ``after`` (or ``Last-Event-ID``), then new ones as
    they come, until the job has ended."""
    engine.job(job_id)  # 404 before the stream starts
    start = after if after is not None else _parse_index(last_event_id)
    return StreamingResponse(_events(engine, job_id, start), media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})


def _parse_index(text: str | None) -> int:
    try:
        return min(max(-1, int(text)), MAX_INDEX) if text is not None else -1
    except ValueError:
        return -1


async def _events(engine: Engine, job_id: str, after: int):
    """Replay what the store has after ``after``, then forward what the engine publishes.
    Subscribing first and skipping indices already sent closes the gap between the two."""
    loop = asyncio.get_running_loop()
    live: asyncio.Queue = asyncio.Queue()

    def enqueue(event: dict) -> None:
        try:
            loop.call_soon_threadsafe(live.put_nowait, event)
        except RuntimeError:  # the event loop has closed: the stream is gone
            pass

    unsubscribe = engine.subscribe(enqueue, job_id)
    try:
        yield "retry: 1000\n\n"
        while True:
            events, state, _count = engine.events_since(job_id, after, REPLAY_PAGE)
            for event in events:
                after = event["index"]
                yield format_event(after, event["type"], event["data"])
                if _final(event):
                    return
            if len(events) < REPLAY_PAGE:
                break
        if state in FINAL_STATES:
            return  # ended before `after` (a resume past the end)
        while True:
            try:
                event = await asyncio.wait_for(live.get(), KEEPALIVE_S)
            except TimeoutError:
                yield ": keep-alive\n\n"
                continue
            if event["index"] > after:
                after = event["index"]
                yield format_event(after, event["type"], event["data"])
            if _final(event):
                return
    finally:
        unsubscribe()


def _final(event: dict) -> bool:
    return event["type"] == "state" and event["data"].get("state") in FINAL_STATES
