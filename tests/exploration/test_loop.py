"""View-point candidates and the exploration loop in the KR16 exploration cell."""

import numpy as np
import pytest

from workbench.collision.checker import CollisionChecker
from workbench.collision.reference import ReferenceChecker
from workbench.exploration.body import BodyPoints
from workbench.exploration.loop import ExploreOptions, explore, prepare
from workbench.exploration.viewpoints import generate_candidates
from workbench.exploration.voxels import FREE
from workbench.scenes.files import load_scene
from workbench.scenes.world import build_world

SMALL = {"iterations": 3, "candidates": 30, "visits": 4, "known_samples": 800, "entropy_samples": 60}


def fresh_world():
    return build_world(load_scene("kr16_explore_open"))


@pytest.fixture(scope="module")
def runs():
    return {method: explore(fresh_world(), ExploreOptions(method=method, seed=2, **SMALL), keep_maps=True)
            for method in ("M0", "M2")}


def test_known_fraction_and_volume_never_decrease(runs):
    for result in runs.values():
        fractions = [r.known_fraction for r in result.iterations]
        volumes = [r.known_volume_m3 for r in result.iterations]
        assert np.all(np.diff(fractions) >= 0) and np.all(np.diff(volumes) >= 0)
        assert volumes[-1] > volumes[0]
    assert runs["M0"].iterations[-1].known_fraction > runs["M0"].iterations[0].known_fraction


def test_paths_stay_in_known_free_space_of_their_time(runs):
    """Every executed path, re-checked at the resolution against the map it was planned in:
    no body point of the parts that must stay in known-free space (M0: all; M2: the arm) lies
    in an unknown or occupied voxel; and the first path of each run passes plain fcl with
    every voxel an explicit box."""
    for method, result in runs.items():
        world, grid = result.mapped.world, result.mapped.grid
        links = None if method == "M0" else {l for l, c in world.robot.collision_classes.items() if c == "arm"}
        body = BodyPoints(world.robot, world.base_pose, grid.voxel_size, links)
        executed = [m for m in result.motions if m.status == "success"]
        assert executed
        for motion in executed:
            dense = world.local.densify(motion.path)
            index, inside = grid.voxel_of(body.world(dense).reshape(-1, 3))
            assert (motion.planning_states[tuple(index[inside].T)] == FREE).all()
        checker = CollisionChecker(world.robot, world.checker.obstacles(), padding=world.checker.padding,
                                   base_pose=world.base_pose)
        checker.set_voxels(grid.origin, grid.voxel_size, executed[0].planning_states, None if method == "M0" else {"arm"})
        assert ReferenceChecker(checker).is_valid_batch(world.local.densify(executed[0].path)).all()


def test_executed_motions_never_touch_the_hidden_obstacles(runs):
    for result in runs.values():
        for motion in result.motions:
            if motion.status == "success":
                assert not result.mapped.touches_truth(motion.path)


@pytest.mark.parametrize("method", ["M1", "M2"])
def test_boundary_candidates_within_the_limit(method):
    options = ExploreOptions(method=method)
    mapped = prepare(fresh_world(), options)
    world, checker = mapped.world, mapped.checker(method)
    limit = 50.0
    found = generate_candidates(mapped, method, 15, mapped.start, np.random.default_rng(4), limit=limit)
    assert len(found.candidates) == 15 and found.samples >= 15
    nodes = found.nodes
    for candidate in found.candidates:
        q, sampled = candidate.configuration, candidate.sampled
        assert checker.is_valid(q) and not checker.is_valid(sampled) and not mapped.is_known(sampled[None])[0]
        assert world.space.distance(q, sampled) <= limit
        step = world.space.line(q, sampled)[0]      # one resolution step further is not free
        assert not checker.is_valid(step)
        assert mapped.local[method].check_motion(nodes[candidate.parent], q)


def test_m0_candidates_are_free_and_connected_to_a_known_view_point():
    mapped = prepare(fresh_world(), ExploreOptions())
    found = generate_candidates(mapped, "M0", 20, mapped.start, np.random.default_rng(5))
    nodes = found.nodes
    for index, candidate in enumerate(found.candidates):
        assert mapped.checker("M0").is_valid(candidate.configuration)
        assert candidate.parent <= index
        assert mapped.local["M0"].check_motion(nodes[candidate.parent], candidate.configuration)
    path = found.path_to(len(found.candidates) - 1)
    assert np.allclose(path[0], mapped.start) and np.allclose(path[-1], found.candidates[-1].configuration)


def test_bad_options_are_named():
    with pytest.raises(ValueError, match="M7"):
        ExploreOptions(method="M7")
    with pytest.raises(ValueError, match="score"):
        ExploreOptions(score="best")
    mapped = prepare(fresh_world(), ExploreOptions())
    with pytest.raises(ValueError, match="limit"):
        generate_candidates(mapped, "M1", 1, mapped.start, np.random.default_rng(0), limit=0.0)


def test_m3_sphere_holds_the_wrist_and_sensor_head_in_every_configuration():
    mapped = prepare(fresh_world(), ExploreOptions(method="M3"))
    world = mapped.world
    wrist = BodyPoints(world.robot, world.base_pose, 0.02, {"link_5", "link_6", "sensor_head"})
    rng = np.random.default_rng(8)
    Q = rng.uniform(world.robot.lower, world.robot.upper, (50, world.robot.dof))
    centres = world.robot.fk(Q, world.base_pose)[:, world.robot.link_index["link_5"], :3, 3]
    reach = np.linalg.norm(wrist.world(Q) - centres[:, None, :], axis=2).max()
    assert 0.3 < mapped.wrist_radius and reach <= mapped.wrist_radius + 1e-9
    assert reach > mapped.wrist_radius - 0.03   # and it is not much larger than they need
