"""Where the workbench finds its built-in robots, scenes and static files; the one atomic file
writer; the reader of an ``.npz`` archive's layout (each array's shape and type from its
header, before anything is loaded: a small crafted file can declare gigabytes)."""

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


MAX_NPZ_MEMBERS = 64


def npz_layout(path: str | Path) -> dict[str, tuple[tuple[int, ...], str, int]]:
    """``{name: (shape, dtype, bytes)}`` of every array of the ``.npz`` at ``path``, read from
    the arrays' headers only; raises ``ValueError`` for a file that is no such archive, holds
    more than :data:`MAX_NPZ_MEMBERS` members or arrays of Python objects."""
    import zipfile

    import numpy as np

    layout = {}
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
            if len(members) > MAX_NPZ_MEMBERS:
                raise ValueError(f"{len(members)} members, more than {MAX_NPZ_MEMBERS}")
            for info in members:
                with archive.open(info) as member:
                    version = np.lib.format.read_magic(member)
                    read_header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                                   else np.lib.format.read_array_header_2_0)
                    shape, _, dtype = read_header(member)
                if dtype.hasobject:
                    raise ValueError(f"array {info.filename!r} holds Python objects")
                count = 1
                for extent in shape:
                    count *= int(extent)
                layout[info.filename.removesuffix(".npy")] = (tuple(int(e) for e in shape), dtype.str,
                                                              count * dtype.itemsize)
    except zipfile.BadZipFile as error:
        raise ValueError(f"not an .npz archive ({error})") from None
    return layout


def write_rows(stem: str, data: dict, rows: list[dict]) -> list[str]:
    """``STEM.json`` (``data``) and ``STEM.csv`` (``rows``, one line each; lists joined by
    spaces), each written atomically; the paths written."""
    import csv
    import io
    import json

    columns = list(dict.fromkeys(key for row in rows for key in row))
    text = io.StringIO()
    writer = csv.DictWriter(text, columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({key: " ".join(map(str, value)) if isinstance(value, list) else value
                         for key, value in row.items()})
    atomic_write(f"{stem}.json", json.dumps(data, indent=2) + "\n")
    atomic_write(f"{stem}.csv", text.getvalue())
    return [f"{stem}.json", f"{stem}.csv"]
