"""``/api/scenes``: built-in scenes (read-only) and the user's, validated by the scene schema
and the server's limits. Lists are paged (``limit``, ``offset``; the total is in the
``X-Total-Count`` header) and hold summaries, never whole scenes."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Body, Query, Response, status
from pydantic import BaseModel, ConfigDict, Field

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
    owner: str | None = Field(None, description="the user who stored it (none: a built-in scene, or stored "
                                                "before the server had users)")
    shared: bool = Field(True, description="whether every user may read it (built-in scenes: always)")
    error: str | None = None


class SceneRecord(BaseModel):
    id: str
    builtin: bool
    scene: dict[str, Any]
    created_at: str | None = None
    updated_at: str | None = None
    owner: str | None = None
    shared: bool = True
    warnings: list[str] | None = Field(None, description="what was changed to store the scene (PUT: a name "
                                       "that differs from the id is set to the id)")


MOVEIT_EXAMPLE = """name: bench_scene
robot_model_name: kr16
world:
  collision_objects:
    - id: table
      header: {frame_id: world}
      pose: {position: {x: 0.9, y: 0.0, z: 0.4}, orientation: {x: 0, y: 0, z: 0, w: 1}}
      primitives: [{type: 1, dimensions: [0.6, 1.0, 0.05]}]
      primitive_poses: [{position: {x: 0, y: 0, z: 0}, orientation: {x: 0, y: 0, z: 0, w: 1}}]
"""


class MoveItImport(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = Field(..., pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$",
                      description="id of the new scene (a built-in or existing id is refused: 409)")
    planning_scene: str = Field(..., description="a moveit_msgs/PlanningScene as YAML or JSON text, or the text "
                                                 "of a MoveIt .scene file", examples=[MOVEIT_EXAMPLE])
    format: Literal["auto", "message", "scene_text"] = Field(
        "auto", description="message: YAML/JSON; scene_text: the .scene format; auto: decide from the text")
    motion_plan_request: str | None = Field(None, description="a moveit_msgs/MotionPlanRequest as YAML or JSON: "
                                                              "its start state and joint-goal constraints")
    robot: str | None = Field(None, description="the workbench robot (default: the message's robot_model_name; "
                                                "needed for the .scene format)")
    root_link: str | None = Field(None, description="a further name of the planning frame (besides world)")


class ImportedSceneRecord(SceneRecord):
    warnings: list[str] = Field(..., description="the parts of the source that were not imported, each named")
    meshes: list[str] = Field(..., description="mesh parts, kept as uploaded meshes (GET /api/meshes)")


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


@router.post("/import/moveit", response_model=ImportedSceneRecord, status_code=status.HTTP_201_CREATED,
             responses=errors(409, changes=True))
def import_moveit_scene(engine: EngineDep, response: Response, body: MoveItImport) -> dict:
    """Import a MoveIt planning scene (collision objects with primitives and meshes, their
    poses, the robot's start state) and optionally a motion-plan request (start state, joint
    goals) as a new user scene. Unsupported parts (attached objects, octomaps, planes, path
    constraints, ...) are listed in ``warnings``. Malformed text, an unknown robot or joint: 422,
    and nothing is kept."""
    record = engine.import_moveit_scene(body.name, body.planning_scene, body.motion_plan_request, body.robot,
                                        body.root_link, body.format)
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


class Sharing(BaseModel):
    model_config = ConfigDict(extra="forbid")

    shared: bool = Field(..., description="true: every user of the server may read the scene (not change it)")


class SharedSceneRecord(SceneRecord):
    links: dict[str, str] = Field(..., description="where other users open it: api (GET), gui (the 3D workbench)")


@router.put("/{scene_id}/sharing", response_model=SharedSceneRecord, responses=errors(404, 409, changes=True))
def share_scene(scene_id: str, body: Sharing, engine: EngineDep) -> dict:
    """Share a stored scene of yours read-only with every user of the server (or stop sharing
    it); the answer's ``links`` open it (403: not yours)."""
    record = engine.share_scene(scene_id, body.shared)
    return {**record, "links": {"api": f"/api/scenes/{scene_id}", "gui": f"/gui/?scene={scene_id}"}}


@router.delete("/{scene_id}", status_code=status.HTTP_204_NO_CONTENT, responses=errors(404, 409, changes=True))
def delete_scene(scene_id: str, engine: EngineDep) -> Response:
    engine.delete_scene(scene_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)
