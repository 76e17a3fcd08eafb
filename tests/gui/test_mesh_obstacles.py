"""Mesh obstacles added from the GUI: the file goes through the engine's checked upload, the
obstacle is in the scene and the checker, and a bad file changes nothing."""

from __future__ import annotations

import io

import numpy as np
import pytest
import trimesh

from workbench.gui.state import EditError, Workspace
from workbench.server.engine import Engine
from workbench.server.limits import Limits
from workbench.server.store import Store

SCENE = "kr16_cell_pillar"


def stl_box(extents=(0.3, 0.2, 0.1)) -> bytes:
    buffer = io.BytesIO()
    trimesh.creation.box(extents=extents).export(buffer, file_type="stl")
    return buffer.getvalue()


@pytest.fixture
def engine(tmp_path):
    engine = Engine(Store(tmp_path / "data"), max_concurrent_jobs=1, warmup_scene=None,
                    limits=Limits(max_mesh_bytes=64 * 1024))  # not started: no jobs here
    yield engine
    engine.store.close()


@pytest.fixture
def workspace(engine):
    workspace = Workspace(engine, SCENE)
    yield workspace
    workspace.close()


def test_an_uploaded_stl_becomes_a_stored_obstacle_in_the_checker(engine, workspace):
    workspace.save_as("with_mesh")
    name = workspace.add_mesh("Bracket v2.STL", stl_box(), [1.0, -0.5, 0.3])
    assert name == "Bracket_v2_1"
    stored = next(o for o in engine.scene("with_mesh")["scene"]["obstacles"] if o["name"] == name)
    assert stored["shape"] == "mesh" and stored["mesh"].startswith("meshes/Bracket_v2_") and stored["mesh"].endswith(".stl")
    assert (engine.uploads.folder / stored["mesh"]).is_file()
    obstacle = next(o for o in workspace.world.checker.obstacles() if o.name == name)
    np.testing.assert_allclose(obstacle.pose[:3, 3], [1.0, -0.5, 0.3])
    assert workspace.add_mesh("Bracket v2.STL", stl_box(), [1.0, 0.5, 0.3]) == "Bracket_v2_2"  # same file, kept once
    assert len(engine.meshes()) == 1


@pytest.mark.parametrize("filename, content, message", [
    ("part.stl", b"solid nothing\nendsolid nothing\n", "holds no finite triangles|does not parse"),
    ("part.obj", b"v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "holds no finite triangles|does not parse"),
    ("part.step", stl_box(), "not a mesh file; choose one of .stl"),
    ("large.stl", stl_box() * 200, "exceed this server's limit max_mesh_bytes=65536"),
])
def test_a_bad_file_gives_a_message_and_changes_nothing(engine, workspace, filename, content, message):
    workspace.save_as("with_mesh")
    stored = engine.scene("with_mesh")["scene"]
    obstacles = [o.name for o in workspace.world.checker.obstacles()]
    with pytest.raises(EditError, match=rf"mesh file '{filename}': .*({message})"):
        workspace.add_mesh(filename, content, [1.0, 0.0, 0.3])
    assert engine.scene("with_mesh")["scene"] == stored
    assert [o.name for o in workspace.world.checker.obstacles()] == obstacles
    assert engine.meshes() == []


def test_a_built_in_scene_refers_to_the_file_until_save_as_makes_it_relative(engine, workspace):
    name = workspace.add_mesh("part.stl", stl_box(), [1.0, 0.0, 0.3])
    assert workspace.obstacle(name).mesh.startswith(str(engine.uploads.folder.resolve()))
    workspace.save_as("copy_with_mesh")
    stored = next(o for o in engine.scene("copy_with_mesh")["scene"]["obstacles"] if o["name"] == name)
    assert stored["mesh"].startswith("meshes/part_")
    assert any(o.name == name for o in workspace.world.checker.obstacles())
