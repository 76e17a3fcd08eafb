"""``/api/scenes``: built-in scenes (read-only) and the user's, validated by the scene schema."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Body, Response, status
from pydantic import BaseModel

from workbench.server.api.deps import StoreDep
from workbench.scenes.schema import Scene, parse_scene, scene_json_schema
from workbench.scenes.world import check_scene

router = APIRouter(prefix="/scenes", tags=["scenes"])

SceneBody = Body(..., description="a scene (see GET /api/scenes/schema)",
                 examples=[{"version": 1, "name": "my_cell", "robot": {"urdf": "kr16"},
                            "obstacles": [{"name": "box", "shape": "box", "size": [0.2, 0.2, 0.2],
                                           "position": [0.8, 0.0, 0.3]}],
                            "start": "home", "goal": {"A1": 1.0}}])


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


def validated(data: Any) -> Scene:
    """Schema first (SceneError names the field), then what needs the robot."""
    scene = parse_scene(data, source="in the request body")
    check_scene(scene)
    return scene


@router.get("", response_model=list[SceneSummary])
def list_scenes(store: StoreDep) -> list[dict]:
    return store.list_scenes()


@router.get("/schema")
def read_scene_schema() -> dict:
    """The JSON Schema of scene files."""
    return scene_json_schema()


@router.get("/{scene_id}", response_model=SceneRecord)
def read_scene(scene_id: str, store: StoreDep) -> dict:
    return store.get_scene(scene_id)


@router.post("", response_model=SceneRecord, status_code=status.HTTP_201_CREATED)
def create_scene(store: StoreDep, response: Response, data: dict[str, Any] = SceneBody) -> dict:
    """Store a new user scene; its ``name`` becomes its id (409 if taken)."""
    record = store.create_scene(validated(data))
    response.headers["Location"] = f"/api/scenes/{record['id']}"
    return record


@router.put("/{scene_id}", response_model=SceneRecord)
def replace_scene(scene_id: str, store: StoreDep, response: Response, data: dict[str, Any] = SceneBody) -> dict:
    """Create or replace a user scene (201 when created); built-in scenes are read-only (409)."""
    record, created = store.put_scene(scene_id, validated(data))
    if created:
        response.status_code = status.HTTP_201_CREATED
    return record


@router.delete("/{scene_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_scene(scene_id: str, store: StoreDep) -> Response:
    store.delete_scene(scene_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)
