"""Robots and meshes uploaded through the API, kept under the data directory's ``uploads/``.

Scenes sent to the server resolve relative paths against that folder, so an uploaded mesh is
``mesh: meshes/<name>`` and an uploaded robot ``robot: {urdf: robots/<name>/<name>.urdf}``.
Everything is checked before it is kept: names are plain file names, each file is within
``limits.max_mesh_bytes``, a mesh must parse into finite triangles, a URDF must be plain XML
(no DOCTYPE, so no entity tricks), refer only to its own uploaded mesh files (relative paths
inside its folder) and load as a robot. A robot's folder appears complete or not at all
(written aside, then renamed). A write the file system refuses (read-only, full) raises
:class:`~workbench.server.store.StoreUnavailableError` (HTTP 503), as the database's do.
"""

from __future__ import annotations

import errno
import io
import logging
import re
import shutil
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path, PurePosixPath
from xml.etree import ElementTree

from workbench.paths import atomic_write
from workbench.scenes.schema import SceneError
from workbench.server.limits import Limits
from workbench.server.store import StoreUnavailableError

log = logging.getLogger("workbench.server.uploads")

NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")
MESH_TYPES = (".stl", ".obj", ".ply", ".off", ".glb", ".dae")


class UploadError(SceneError):
    """An upload that is refused; the message names the field (HTTP 422)."""


def _check_name(name: str, field: str) -> None:
    if not NAME.match(name) or ".." in name:
        raise UploadError(f"{field}: {name!r} is not a plain name (1-64 letters, digits, '_', '-', '.')")


def _check_mesh(name: str, data: bytes, limits: Limits, field: str) -> dict:
    """Parse a mesh file in memory; its number of vertices and faces."""
    import numpy as np
    import trimesh

    from workbench.collision.obstacles import MAX_WORLD_EXTENT

    if len(data) > limits.max_mesh_bytes:
        raise UploadError(f"{field}: {len(data)} bytes exceed this server's limit max_mesh_bytes={limits.max_mesh_bytes}")
    suffix = PurePosixPath(name).suffix.lower()
    if suffix not in MESH_TYPES:
        raise UploadError(f"{field}: {name!r} is not a mesh file ({', '.join(MESH_TYPES)})")
    try:
        mesh = trimesh.load(io.BytesIO(data), file_type=suffix[1:], force="mesh")
        vertices, faces = np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces)
    except Exception as error:  # noqa: BLE001 (trimesh raises many kinds of errors for bad files)
        raise UploadError(f"{field}: {name!r} does not parse as a {suffix[1:]} mesh ({type(error).__name__})") from None
    if len(faces) == 0 or not np.isfinite(vertices).all():
        raise UploadError(f"{field}: {name!r} holds no finite triangles")
    if np.abs(vertices).max() > MAX_WORLD_EXTENT:
        raise UploadError(f"{field}: {name!r} has a vertex beyond +-{MAX_WORLD_EXTENT:g} (in the file's units), "
                          "larger than any world the workbench checks")
    return {"vertices": len(vertices), "faces": len(faces)}


def _mesh_references(urdf: str, files: dict[str, bytes]) -> None:
    """Every mesh the URDF names is one of its uploaded files, by a relative path inside its folder."""
    if re.search(r"<!\s*(DOCTYPE|ENTITY)", urdf, re.IGNORECASE):
        raise UploadError("urdf: a DOCTYPE or ENTITY declaration is not accepted")
    try:
        root = ElementTree.fromstring(urdf)
    except ElementTree.ParseError as error:
        raise UploadError(f"urdf: malformed XML ({error})") from None
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename", "")
        relative = PurePosixPath(filename)
        if relative.is_absolute() or ".." in relative.parts or "://" in filename or str(relative) not in files:
            raise UploadError(f"urdf: mesh {filename!r} must be one of the uploaded files, by its relative path")


@contextmanager
def _writing(what: str) -> Iterator[None]:
    """Turn a write the file system refuses into :class:`StoreUnavailableError`."""
    try:
        yield
    except OSError as error:
        if error.errno not in (errno.EROFS, errno.ENOSPC, errno.EDQUOT, errno.EACCES, errno.EPERM, errno.EIO):
            raise
        message = f"the server cannot write its uploads folder ({error.strerror or error})"
        log.error("uploads: %s while writing %s", message, what)
        raise StoreUnavailableError(message + "; see the server log") from None


class Uploads:
    """The ``uploads/`` folder of a data directory."""

    def __init__(self, folder: Path, limits: Limits):
        self.folder = Path(folder)
        self.meshes_dir = self.folder / "meshes"
        self.robots_dir = self.folder / "robots"
        self.limits = limits

    def add_mesh(self, name: str, data: bytes) -> dict:
        """Keep a mesh file; returns ``{"name", "reference", "size", "vertices", "faces"}``."""
        _check_name(name, "name")
        counts = _check_mesh(name, data, self.limits, "data")
        with _writing(f"mesh {name!r}"):
            atomic_write(self.meshes_dir / name, data)
        return {"name": name, "reference": f"meshes/{name}", "size": len(data), **counts}

    def meshes(self) -> list[dict]:
        if not self.meshes_dir.is_dir():
            return []
        return [{"name": p.name, "reference": f"meshes/{p.name}", "size": p.stat().st_size}
                for p in sorted(self.meshes_dir.iterdir()) if p.is_file() and not p.name.startswith(".")]

    def add_robot(self, name: str, urdf: str, files: dict[str, bytes], builtin: list[str]) -> dict:
        """Keep a URDF with its mesh files (``files``: relative path -> content) and load it as
        a robot; returns ``{"name", "reference", "dof"}``."""
        from workbench.model.robot import Robot, RobotModelError

        _check_name(name, "name")
        if name in builtin:
            raise UploadError(f"name: {name!r} is a built-in robot; choose another name")
        for path, data in files.items():
            parts = PurePosixPath(path).parts
            if not parts or PurePosixPath(path).is_absolute() or any(not NAME.match(p) or ".." in p for p in parts):
                raise UploadError(f"files: {path!r} is not a relative path of plain names")
            _check_mesh(path, data, self.limits, f"files.{path}")
        if len(urdf.encode()) > self.limits.max_mesh_bytes:
            raise UploadError(f"urdf: larger than this server's limit max_mesh_bytes={self.limits.max_mesh_bytes}")
        _mesh_references(urdf, files)
        staging = self.robots_dir / f".{name}.{uuid.uuid4().hex[:8]}"
        try:
            with _writing(f"robot {name!r}"):
                for path, data in {f"{name}.urdf": urdf.encode(), **files}.items():
                    atomic_write(staging / path, data)
            try:
                robot = Robot.from_urdf(staging / f"{name}.urdf")
            except RobotModelError as error:
                raise UploadError(f"urdf: {str(error).replace(str(staging), name)}") from None
            target = self.robots_dir / name
            with _writing(f"robot {name!r}"):
                if target.exists():
                    shutil.rmtree(target)
                staging.rename(target)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
        return {"name": name, "reference": f"robots/{name}/{name}.urdf", "dof": robot.dof}

    def robots(self) -> list[str]:
        if not self.robots_dir.is_dir():
            return []
        return sorted(p.name for p in self.robots_dir.iterdir() if (p / f"{p.name}.urdf").is_file())

    def robot_path(self, name: str) -> Path | None:
        path = self.robots_dir / name / f"{name}.urdf"
        return path if NAME.match(name) and path.is_file() else None
