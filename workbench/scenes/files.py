"""Scene files: load a scene by path or built-in name (YAML or JSON), save one atomically.

Like :mod:`workbench.scenes.schema`, this module never imports the geometry stack.
"""

from __future__ import annotations

import json
from pathlib import Path

import yaml

from workbench.paths import SCENES_DIR, atomic_write
from workbench.scenes.schema import SCENE_VERSION, Scene, SceneError, parse_scene


def load_scene(path: str | Path) -> Scene:
    """Load a scene file by path, or a built-in scene by name (``scenes/<name>.yaml``)."""
    path = Path(path)
    if not path.exists():
        for candidate in (SCENES_DIR / f"{path}.yaml", SCENES_DIR / f"{path}.json", SCENES_DIR / path):
            if candidate.is_file():
                path = candidate
                break
        else:
            known = sorted(p.stem for p in SCENES_DIR.glob("*.yaml"))
            raise SceneError(f"scene {str(path)!r} not found; built-in scenes: {known}")
    try:
        text = path.read_text()
        data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
    except (OSError, ValueError, yaml.YAMLError) as error:
        raise SceneError(f"cannot read scene {path}: {error}") from error
    return parse_scene(data, source=path.name, folder=path.resolve().parent)


class _SceneDumper(yaml.SafeDumper):
    """Short lists of numbers (positions, sizes, configurations) on one line."""


_SceneDumper.add_representer(
    list,
    lambda dumper, data: dumper.represent_sequence(
        "tag:yaml.org,2002:seq", data, flow_style=all(isinstance(v, (int, float)) for v in data)),
)


def scene_to_yaml(scene: Scene) -> str:
    data = scene.model_dump(mode="json", exclude_none=True, exclude_defaults=True)
    data = {"version": SCENE_VERSION, **data}
    return yaml.dump(data, Dumper=_SceneDumper, sort_keys=False, width=110)


def save_scene(scene: Scene, path: str | Path) -> None:
    """Write a scene atomically (YAML unless the name ends in .json)."""
    path = Path(path)
    if path.suffix == ".json":
        text = json.dumps(scene.model_dump(mode="json", exclude_none=True), indent=2)
    else:
        text = scene_to_yaml(scene)
    atomic_write(path, text)
