"""``/api/scenes``: built-in scenes (read-only) and the user's, validated by the scene schema
and the server's limits. Lists are paged (``limit``, ``offset``; the total is in the
``X-Total-Count`` header) and hold summaries, never whole scenes."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, Query, Response, status
from pydantic import BaseModel

from workbench.server.api.deps import EngineDep
from workbench.server.api.errors import errors

router = APIRouter(prefix="/scenes", tags=["scenes"])

EXAMPLE = {"version": 1, "name": "my_cell", "robot": {"urdf": "kr16"},
           "obstacles": [{"name": "box", "shape": "box", "size": [0.2, 0.2, 0.2], "position": [0.8, 0.0, 0.3]}],
           "start": "home", "goal": {"A1": 1.0}}
# validated by the engine, whose messages name the field; the OpenAPI document gives the body
# the scene schema (see app.py)
SceneBody = Annotated[dict[str, Any], Body(description="a scene (GET /api/scenes/schema)", examples=[EXAMPLE])]


class SceneSummary(BaseModel):
    id: str
    builtin: bool
    name: str
    description: str = ""
    robot: str | None = None
    obstacles: int = 0
    created_at: str | None = None
    updated_at: str | None = None
    error: str | None = None


class SceneRecord(BaseModel):
    id: str
    builtin: bool
    scene: dict[str, Any]
    created_at: str | None = None
    updated_at: str | None = None


@router.get("", response_model=list[SceneSummary], responses=errors())
def list_scenes(engine: EngineDep, response: Response, limit: Annotated[int, Query(ge=1, le=500)] = 100,
                offset: Annotated[int, Query(ge=0, le=2**62)] = 0) -> list[dict]:
    """Summaries (no bodies): built-in scenes first, then the user's by id."""
    page, total = engine.scenes(limit, offset)
    response.headers["X-Total-Count"] = str(total)
    return page


@router.get("/schema", responses=errors())
def read_scene_schema(engine: EngineDep) -> dict:
    """The JSON Schema of scene files."""
    return engine.scene_schema()


@router.get("/{scene_id}", response_model=SceneRecord, responses=errors(404))
def read_scene(scene_id: str, engine: EngineDep) -> dict:
    return engine.scene(scene_id)


@router.post("", response_model=SceneRecord, status_code=status.HTTP_201_CREATED,
             responses=errors(409, changes=True))
def create_scene(engine: EngineDep, response: Response, scene: SceneBody) -> dict:
    """Store a new user scene; its ``name`` becomes its id (409 if taken)."""
    record = engine.create_scene(scene)
    response.headers["Location"] = f"/api/scenes/{record['id']}"
    return record


@router.put("/{scene_id}", response_model=SceneRecord, responses={
    **errors(409, changes=True), 201: {"model": SceneRecord, "description": "created"}})
def replace_scene(scene_id: str, engine: EngineDep, response: Response, scene: SceneBody) -> dict:
    """Create or replace a user scene (201 when created); built-in scenes are read-only (409)."""
    record, created = engine.put_scene(scene_id, scene)
    if created:
        response.status_code = status.HTTP_201_CREATED
    return record


@router.delete("/{scene_id}", status_code=status.HTTP_204_NO_CONTENT, responses=errors(404, 409, changes=True))
def delete_scene(scene_id: str, engine: EngineDep) -> Response:
    engine.delete_scene(scene_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)
