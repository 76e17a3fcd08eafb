"""The humanoid's self pass (groups of pairs by cluster and by the joints that move them)
gives plain fcl's answers, near the hands' and fingers' contacts too."""

from __future__ import annotations

import numpy as np
import pytest

from tests.collision.agreement import assert_same_answers
from workbench.collision.checker import CollisionChecker
from workbench.collision.reference import ReferenceChecker
from workbench.collision.robot_layout import pair_joint_masks
from workbench.paths import REPO_ROOT
from workbench.scenes.files import load_scene
from workbench.scenes.world import build_world


@pytest.fixture(scope="module")
def grasp_world():
    return build_world(load_scene(REPO_ROOT / "scenes" / "justin_grasp_two_screwdrivers.yaml"))


def _joints(robot, prefix: str) -> np.ndarray:
    return np.array([i for i, name in enumerate(robot.joint_names) if name.startswith(prefix)])


def _bisected(checker, low: np.ndarray, high: np.ndarray, steps: int = 30, offset: float = 1e-5) -> np.ndarray:
    """Both sides of the boundary on the lines from free ``low`` to colliding ``high`` rows."""
    for _ in range(steps):
        middle = 0.5 * (low + high)
        ok = checker.is_valid_batch(middle)
        low, high = np.where(ok[:, None], middle, low), np.where(ok[:, None], high, middle)
    direction = high - low
    direction /= np.maximum(np.abs(direction).max(axis=1, keepdims=True), 1e-300)
    return np.concatenate([low - offset * direction, high + offset * direction])


def _near_contacts(checker, start: np.ndarray, moved: np.ndarray, count: int, seed: int) -> np.ndarray:
    """Near-contact configurations along random lines from ``start`` that move only the joints
    ``moved``, consecutive rows sharing every other joint (the case the carried proofs serve)."""
    robot = checker.robot
    rng = np.random.default_rng(seed)
    Q = np.repeat(start[None, :], 40 * count, axis=0)
    Q[:, moved] = rng.uniform(robot.lower[moved], robot.upper[moved], (len(Q), len(moved)))
    valid = checker.is_valid_batch(Q)
    free, hit = Q[valid], Q[~valid]
    assert len(free) and len(hit), "the sampled joints reach both free and colliding configurations"
    return _bisected(checker, free[rng.integers(len(free), size=count)], hit[rng.integers(len(hit), size=count)])


def test_finger_pairs_depend_only_on_their_fingers(grasp_world):
    robot, checker = grasp_world.robot, grasp_world.checker
    prims = checker._prims
    index = robot.link_index
    pair = [(a, b) for a in np.flatnonzero(prims.link_of == index["right_index_distal"])
            for b in np.flatnonzero(prims.link_of == index["right_middle_distal"])]
    mask = int(pair_joint_masks(robot, prims.link_of, np.array(pair))[0])
    moving = {robot.joint_names[j] for j in range(robot.dof) if mask >> min(j, 62) & 1}
    assert moving and all(name.startswith(("right_index", "right_middle")) for name in moving)


@pytest.mark.parametrize("prefix, seed", [("right_", 1), ("left_", 2)])
def test_hand_and_finger_contacts_agree_with_plain_fcl(grasp_world, prefix, seed):
    checker = grasp_world.checker
    robot = checker.robot
    start = grasp_world.configuration(grasp_world.scene.start)
    Q = _near_contacts(checker, start, _joints(robot, prefix), 60, seed)
    expected = assert_same_answers(checker, ReferenceChecker(checker), Q, single=20)
    assert expected.any() and not expected.all()


def test_fingers_only_motion_agrees_with_plain_fcl(grasp_world):
    """Rows that move only one hand's fingers: the arm's groups carry their proof over, the
    fingers' groups must be tested again."""
    checker = grasp_world.checker
    robot = checker.robot
    start = grasp_world.configuration(grasp_world.scene.goal_set[0])
    fingers = np.array([j for j in _joints(robot, "right_") if "arm" not in robot.joint_names[j]])
    Q = _near_contacts(checker, start, fingers, 60, seed=3)
    expected = assert_same_answers(checker, ReferenceChecker(checker), Q)
    assert expected.any() and not expected.all()


def test_self_collision_after_free_rows_of_the_same_arm_pose(grasp_world):
    """A free row, then the same arm pose with colliding fingers, then free again: the carried
    proofs of the first row must not hide the contact."""
    robot = grasp_world.robot
    checker = CollisionChecker(robot, [], base_pose=grasp_world.base_pose)
    reference = ReferenceChecker(checker)
    start = grasp_world.configuration(grasp_world.scene.start)
    fingers = np.array([j for j in _joints(robot, "right_") if "arm" not in robot.joint_names[j]])
    rng = np.random.default_rng(4)
    candidates = np.repeat(start[None, :], 80, axis=0)
    candidates[:, fingers] = rng.uniform(robot.lower[fingers], robot.upper[fingers], (80, len(fingers)))
    colliding = candidates[~reference.is_valid_batch(candidates)]
    assert len(colliding), "random finger poses reach self-contact"
    Q = np.stack([start, colliding[0], start, start, colliding[-1]])
    np.testing.assert_array_equal(checker.is_valid_batch(Q), reference.is_valid_batch(Q))
    assert checker.first_invalid(Q) == 1
