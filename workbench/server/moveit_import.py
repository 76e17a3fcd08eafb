"""MoveIt planning scenes sent to the server as text: a ``moveit_msgs/PlanningScene`` as YAML
or JSON, or MoveIt's ``.scene`` format, and optionally a ``moveit_msgs/MotionPlanRequest``,
read by :mod:`workbench.scenes.moveit` into a scene document whose mesh parts become uploaded
meshes (``meshes/<name>.obj``). Every problem with the text is a :class:`SceneError` naming the
field; nothing here writes anything.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, Literal

import yaml

from workbench.scenes.moveit import (
    WORLD_FRAMES,
    ImportedScene,
    apply_request,
    conform_to_robot,
    scene_from_message,
    scene_from_text,
)
from workbench.scenes.schema import SceneError
from workbench.server.uploads import NAME

TextFormat = Literal["auto", "message", "scene_text"]


def looks_like_scene_text(text: str) -> bool:
    """MoveIt's ``.scene`` format: a name line, then ``* object`` lines, ending in ``.``."""
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return bool(lines) and (lines[-1] == "." or (len(lines) > 1 and lines[1].startswith("* ")))


def import_text(planning_scene: str, request: str | None, name: str, robot: str | None = None,
                root_link: str | None = None, text_format: TextFormat = "auto") -> ImportedScene:
    """The planning scene (and the request's start state and joint goals) as the scene ``name``."""
    frames = WORLD_FRAMES | ({root_link} if root_link else set())
    with _malformed("planning_scene"):
        if text_format == "scene_text" or (text_format == "auto" and looks_like_scene_text(planning_scene)):
            if not robot:
                raise SceneError("robot: MoveIt's .scene format names no robot; give the workbench robot")
            imported = scene_from_text(planning_scene, robot, mesh_prefix=name)
        else:
            message = _document(planning_scene, "planning_scene")
            robot = robot or message.get("robot_model_name") or None
            if not robot:
                raise SceneError("robot: the planning scene has no robot_model_name; give the workbench robot")
            imported = scene_from_message(message, str(robot), frames, name)
    if request is not None:
        with _malformed("motion_plan_request"):
            apply_request(imported, _document(request, "motion_plan_request"))
    conform_to_robot(imported)
    imported.scene["name"] = name
    return imported


def mesh_uploads(imported: ImportedScene, prefix: str, taken: Callable[[str], bool]) -> list[tuple[str, bytes]]:
    """(upload name, OBJ file) of each mesh part, named after the scene ``prefix`` and never
    an existing upload (``taken``); the scene's obstacles are pointed at ``meshes/<upload name>``."""
    import trimesh

    renamed: dict[str, str] = {}
    uploads = []
    for index, (file_name, (vertices, triangles)) in enumerate(imported.meshes.items()):
        stem = file_name.removesuffix(".obj") if NAME.match(file_name) else f"{prefix[:48]}_mesh{index}"
        upload, n = f"{stem}.obj", 2
        while taken(upload) or upload in renamed.values():
            upload, n = f"{stem[:56]}-{n}.obj", n + 1
        renamed[file_name] = upload
        data = trimesh.Trimesh(vertices=vertices, faces=triangles, process=False).export(file_type="obj")
        uploads.append((upload, data.encode()))
    for obstacle in imported.scene["obstacles"]:
        if obstacle.get("mesh") in renamed:
            obstacle["mesh"] = f"meshes/{renamed[obstacle['mesh']]}"
    return uploads


@contextmanager
def _malformed(field: str) -> Iterator[None]:
    """A message of the right shape with values of the wrong kind deep inside (a ragged vertex
    list, a string where a list belongs) as a :class:`SceneError` naming the field."""
    try:
        yield
    except SceneError:
        raise
    except (TypeError, ValueError, KeyError, IndexError, AttributeError) as error:
        raise SceneError(f"{field}: malformed message ({type(error).__name__}: {error})") from None


def _document(text: str, field: str) -> Any:
    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise SceneError(f"{field}: not YAML or JSON ({_first_line(error)})") from None
    if not isinstance(document, dict):
        raise SceneError(f"{field}: expected a YAML or JSON mapping (a moveit_msgs message), "
                         f"got {type(document).__name__}")
    return document


def _first_line(error: yaml.YAMLError) -> str:
    lines = str(error).strip().splitlines()
    return " ".join(line.strip() for line in lines[:3])
