"""The scene schema and scene files stand alone: validating and storing scenes never loads the
geometry stack."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from workbench.scenes.schema import pose_matrix

GEOMETRY_STACK = ("fcl", "numba", "trimesh")


@pytest.mark.parametrize("module", ["workbench.scenes.schema", "workbench.scenes.files", "workbench.server.store"])
def test_importing_does_not_load_the_geometry_stack(module):
    code = f"import json, sys, {module}; print(json.dumps(sorted(m for m in {GEOMETRY_STACK!r} if m in sys.modules)))"
    loaded = json.loads(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout)
    assert loaded == [], f"importing {module} loaded {loaded}"


def test_pose_matrix_is_urdf_rpy():
    rng = np.random.default_rng(0)
    for _ in range(50):
        rpy, position = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-2, 2, 3)
        pose = pose_matrix(position, rpy)
        np.testing.assert_allclose(pose[:3, :3], Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-12)
        np.testing.assert_allclose(pose[:3, 3], position)
        np.testing.assert_allclose(pose[3], [0, 0, 0, 1])
