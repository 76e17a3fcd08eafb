"""A roadmap file's arrays are checked from their headers before any is loaded: a small crafted
file that declares gigabytes (it once made ``roadmap info`` use 2.4 GB for 66 s), or edge lists
that index vertices it does not have, is refused at once with a message naming the limit."""

from __future__ import annotations

import io
import json
import resource
import zipfile

import numpy as np
import pytest

from workbench.cli import main
from workbench.tasks.roadmaps import MAX_ROADMAP_BYTES, ROADMAP_FORMAT, ROADMAP_VERSION, RoadmapError, read_roadmap


def npy(shape, dtype="<f8", data: bytes = b"") -> bytes:
    """An .npy member whose header declares ``shape`` (its data may be shorter: a lie)."""
    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(buffer, {"descr": dtype, "fortran_order": False, "shape": shape})
    return buffer.getvalue() + data


def roadmap_file(path, members: dict[str, bytes]) -> str:
    header = json.dumps({"format": ROADMAP_FORMAT, "version": ROADMAP_VERSION}).encode()
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("header.npy", npy((len(header),), "|u1", header))
        for name, member in members.items():
            archive.writestr(f"{name}.npy", member)
    return str(path)


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def test_a_file_declaring_gigabytes_is_refused_before_loading(tmp_path):
    count = 100_000_000
    path = roadmap_file(tmp_path / "crafted.npz", {
        "vertices": npy((count, 6)), "guard": npy((count,), "|b1"), "offsets": npy((count + 1,), "<i8"),
        "targets": npy((0,), "<i8"), "lengths": npy((0,))})
    before = peak_rss_mb()
    with pytest.raises(RoadmapError, match=f"MAX_ROADMAP_BYTES={MAX_ROADMAP_BYTES:,}"):
        read_roadmap(path)
    assert peak_rss_mb() - before < 100


def test_roadmap_info_on_a_crafted_file_is_one_line_of_error(tmp_path, capsys):
    path = roadmap_file(tmp_path / "crafted.npz", {"vertices": npy((10**9, 6))})
    assert main(["roadmap", "info", path]) == 1
    error = capsys.readouterr().err
    assert error.startswith("error: ") and "no guard" in error


def test_edge_lists_that_leave_the_vertices_are_refused(tmp_path):
    vertices = np.zeros((2, 3))
    arrays = {"vertices": vertices, "guard": np.ones(2, dtype=bool), "offsets": np.array([0, 1, 2]),
              "targets": np.array([1, 7]), "lengths": np.ones(2)}
    members = {}
    for name, array in arrays.items():
        buffer = io.BytesIO()
        np.save(buffer, array)
        members[name] = buffer.getvalue()
    with pytest.raises(RoadmapError, match="do not index its vertices"):
        read_roadmap(roadmap_file(tmp_path / "wrong.npz", members))


@pytest.mark.parametrize("members, named", [
    ({"vertices": npy((5,))}, "not \\(N, 1..256\\)"),
    ({"vertices": npy((5, 3)), "guard": npy((4,), "|b1"), "offsets": npy((6,), "<i8"), "targets": npy((0,), "<i8"),
      "lengths": npy((0,))}, "guard has shape"),
    ({"vertices": npy((5, 3), "|O")}, "Python objects"),
])
def test_arrays_of_the_wrong_shape_or_type_are_refused(tmp_path, members, named):
    complete = {"vertices": npy((5, 3)), "guard": npy((5,), "|b1"), "offsets": npy((6,), "<i8"),
                "targets": npy((0,), "<i8"), "lengths": npy((0,)), **members}
    with pytest.raises(RoadmapError, match=named):
        read_roadmap(roadmap_file(tmp_path / "shape.npz", complete))
