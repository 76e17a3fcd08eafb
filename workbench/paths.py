"""Where the workbench finds its built-in robots, scenes and static files."""

from __future__ import annotations

import os
import threading
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
ROBOTS_DIR = Path(os.environ.get("WORKBENCH_ROBOTS", REPO_ROOT / "robots"))
SCENES_DIR = Path(os.environ.get("WORKBENCH_SCENES", REPO_ROOT / "scenes"))
STATIC_DIR = REPO_ROOT / "static"
CACHE_DIR = Path(os.environ.get("WORKBENCH_CACHE", Path.home() / ".cache" / "workbench"))


def atomic_write(path: str | Path, data: str | bytes) -> None:
    """Write a file so that readers see either the old or the new content, never half, also
    after a crash: a temporary file in the same folder, flushed to disk, then renamed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    try:
        with open(tmp, "wb") as handle:
            handle.write(data.encode() if isinstance(data, str) else data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    directory = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(directory)  # the rename itself survives a power cut
    finally:
        os.close(directory)
