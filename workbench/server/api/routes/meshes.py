"""``/api/meshes``: mesh files uploaded for scenes (``mesh: meshes/<name>``)."""

from __future__ import annotations

from fastapi import APIRouter, status
from pydantic import BaseModel, ConfigDict, Field

from workbench.server.api.deps import EngineDep
from workbench.server.api.errors import errors
from workbench.server.api.routes.robots import decoded

router = APIRouter(prefix="/meshes", tags=["meshes"])


class MeshUpload(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = Field(..., description="file name with its type: .stl, .obj, .ply, .off, .glb, .dae")
    data: str = Field(..., description="the file, base64-encoded")


class MeshPublic(BaseModel):
    name: str
    reference: str
    size: int
    vertices: int | None = None
    faces: int | None = None


@router.get("", response_model=list[MeshPublic], responses=errors())
def list_meshes(engine: EngineDep) -> list[dict]:
    return engine.meshes()


@router.post("", response_model=MeshPublic, status_code=status.HTTP_201_CREATED, responses=errors(changes=True))
def upload_mesh(mesh: MeshUpload, engine: EngineDep) -> dict:
    """Keep (or replace) a mesh file; scenes then name it by ``reference``."""
    return engine.upload_mesh(mesh.name, decoded(mesh.data, "data"))
