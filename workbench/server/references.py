"""What a scene that arrives over the network may refer to, and how big it may be.

A scene sent to the server may name a built-in robot or a URDF file, and mesh files, by
path. Served over the network, such a path must stay inside the server's own folders (the
built-in robots and scenes): no absolute paths elsewhere, no ``..`` out of them. The errors
name the scene field, never a server path, and say nothing about files outside those folders.
"""

from __future__ import annotations

from pathlib import Path

from workbench.scenes.schema import Scene, SceneError
from workbench.server.limits import Limits


def _inside(path: Path, roots: list[Path]) -> bool:
    resolved = path.resolve()
    return any(resolved.is_relative_to(root.resolve()) for root in roots)


def _referenced_file(name: str, folder: Path, roots: list[Path], field: str) -> Path:
    path = Path(name)
    candidate = path if path.is_absolute() else folder / path
    if not _inside(candidate, roots):
        raise SceneError(f"{field}: {name!r} is outside the server's robot and scene folders; "
                         "a scene sent to the server may refer only to files inside them")
    if not candidate.is_file():
        raise SceneError(f"{field}: file {name!r} not found in the server's robot and scene folders")
    return candidate


def check_references(scene: Scene, roots: list[Path], robots: list[str], limits: Limits) -> None:
    """Raise :class:`SceneError` if the scene is larger than ``limits`` allow or refers to a
    robot that is neither built in (``robots``) nor a URDF file inside ``roots``, or to a mesh
    file outside ``roots`` or larger than ``limits.max_mesh_bytes``."""
    count = len(scene.obstacles) + len(scene.hidden_obstacles)
    if count > limits.max_obstacles:
        raise SceneError(f"obstacles: {count} obstacles exceed this server's limit max_obstacles={limits.max_obstacles}")
    urdf = scene.robot.urdf
    if urdf.endswith(".urdf"):
        _referenced_file(urdf, scene.folder, roots, "robot.urdf")
    elif urdf not in robots:
        raise SceneError(f"robot.urdf: unknown robot {urdf!r}; built-in robots: {robots}")
    for group, obstacles in (("obstacles", scene.obstacles), ("hidden_obstacles", scene.hidden_obstacles)):
        for index, obstacle in enumerate(obstacles):
            if obstacle.mesh is None:
                continue
            field = f"{group}.{index}.mesh"
            path = _referenced_file(obstacle.mesh, scene.folder, roots, field)
            size = path.stat().st_size
            if size > limits.max_mesh_bytes:
                raise SceneError(f"{field}: {size} bytes exceed this server's limit max_mesh_bytes={limits.max_mesh_bytes}")
