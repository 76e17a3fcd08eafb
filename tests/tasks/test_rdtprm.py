"""RDTPRM: goal sets with one tree per goal (planning/planners/rdtprm.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from workbench.planning.planners import make_planner
from workbench.planning.planners.rdtprm import Fate, goal_fates
from workbench.planning.problem import PlanResult, Problem, Status, Termination
from workbench.planning.solve import solve

START = [0.0, 0.0]
NEAR = [0.3, 0.1]           # the straight line from the start is free
FAR = [2.6, 0.0]            # behind the post: the straight line is blocked
IN_POST = [np.pi / 2, 0.0]  # the stretched arm through the post
OUTSIDE = [0.0, 3.0]        # beyond the elbow's limit


def test_goals_in_collision_are_dropped_and_reported(planar):
    problem = Problem(START, goal_set=[IN_POST, FAR, OUTSIDE, NEAR], seed=1)
    result = solve(planar.space, planar.checker, problem, "rdtprm", options={"mode": "connect-all"}, time_limit=20.0)
    assert result.solved, result.message
    fates = {f.index: f for f in goal_fates(result)}
    assert fates[0].fate is Fate.DROPPED and fates[0].reason == "in collision"
    assert fates[2].fate is Fate.DROPPED and fates[2].reason == "outside the joint limits"
    assert fates[1].fate is Fate.REACHED and fates[3].fate is Fate.REACHED
    assert result.details["goal_counts"] == {"reached": 2, "dropped": 2, "not_reached": 0}
    for index in (1, 3):
        planar.assert_free(fates[index].path, problem.start, problem.goals[index])
    planar.assert_free(result.path, problem.start, problem.goals[result.goal_index])


def test_connect_break_returns_the_first_goal_connected(planar):
    # FAR scores higher, but NEAR is connected first (its straight line is free)
    problem = Problem(START, goal_set=[FAR, NEAR], seed=2)
    qualities = {"qualities": [1.0, 0.0]}
    first = solve(planar.space, planar.checker, problem, "rdtprm", options={"mode": "connect-break", **qualities},
                  time_limit=20.0)
    assert first.solved and first.goal_index == 1
    fates = {f.index: f for f in goal_fates(first)}
    assert fates[1].fate is Fate.REACHED and fates[0].fate is Fate.NOT_REACHED
    planar.assert_free(first.path, problem.start, problem.goals[1])
    # connect-all reaches both and the quality picks FAR
    every = solve(planar.space, planar.checker, problem, "rdtprm", options={"mode": "connect-all", **qualities},
                  time_limit=20.0)
    assert every.solved and every.goal_index == 0
    assert all(f.fate is Fate.REACHED for f in goal_fates(every))


def test_connect_break_stops_when_a_goal_tree_reaches_the_start(planar):
    problem = Problem(START, goal_set=[FAR, [2.5, 0.3]], seed=3)
    planner = make_planner("rdtprm", planar.space, planar.checker, options={"mode": "connect-break"})
    result = planner.solve(problem, Termination.time(20.0))
    assert result.solved
    reached = [f for f in goal_fates(result) if f.fate is Fate.REACHED]
    assert result.goal_index in [f.index for f in reached]
    # the start's tree and the chosen goal's tree are merged, and planning stopped there
    assert planner._sets.connected(0, 1 + result.goal_index)
    planar.assert_free(result.path, problem.start, problem.goals[result.goal_index])


def test_goals_not_reached_in_time_are_reported(planar):
    problem = Problem(START, goal_set=[NEAR, FAR], seed=4)
    result = make_planner("rdtprm", planar.space, planar.checker, options={"mode": "connect-all"}).solve(
        problem, Termination.iterations(1))
    fates = {f.index: f.fate for f in goal_fates(result)}
    assert fates[0] is Fate.REACHED and fates[1] is Fate.NOT_REACHED
    assert result.status is Status.SUCCESS and result.goal_index == 0


def test_all_goals_dropped_is_an_invalid_goal(planar):
    result = solve(planar.space, planar.checker, Problem(START, goal_set=[IN_POST, OUTSIDE]), "rdtprm")
    assert result.status is Status.INVALID_GOAL
    assert [f.fate for f in goal_fates(result)] == [Fate.DROPPED, Fate.DROPPED]


def test_inactive_joints_never_change_and_paths_pass_the_reference_check(kr16):
    robot = kr16.robot
    active = robot.indices("positioning")
    start = robot.configuration({"A1": -0.6, "A2": -1.0, "A3": 0.9, "A5": 0.4})
    goals = [robot.configuration({"A1": a1, "A2": -1.0, "A3": 0.9, "A5": 0.4}) for a1 in (0.6, 0.9, -1.6)]
    problem = Problem(start, goal_set=goals, active_joints=active, seed=5)
    result = solve(kr16.space, kr16.checker, problem, "rdtprm", options={"mode": "connect-all"}, time_limit=20.0)
    assert result.solved, result.message
    inactive = problem.inactive_joints
    for fate in goal_fates(result):
        assert fate.fate is Fate.REACHED
        kr16.assert_free(fate.path, start, goals[fate.index])
        assert np.all(kr16.local_planner.densify(fate.path)[:, inactive] == start[inactive])
    assert np.all(result.path[:, inactive] == start[inactive])


def test_qualities_must_match_the_goal_set(planar):
    with pytest.raises(ValueError, match="2 goal qualities given for 3 goals"):
        solve(planar.space, planar.checker, Problem(START, goal_set=[NEAR, FAR, [0.2, 0.2]]), "rdtprm",
              options={"qualities": [1.0, 2.0]})


def test_halton_rdtprm_is_deterministic(planar):
    problem = Problem(START, goal_set=[FAR, [2.5, 0.3], NEAR], seed=6)

    def run():
        return make_planner("rdtprm", planar.space, planar.checker, sampler="halton",
                            options={"mode": "connect-all"}).solve(problem, Termination.iterations(4000))

    a, b = run(), run()
    assert a.solved and np.array_equal(a.path, b.path) and a.collision_checks == b.collision_checks


def test_uniform_rdtprm_is_deterministic_when_seeded(planar):
    problem = Problem(START, goal_set=[FAR, [2.5, 0.3], NEAR], seed=7)

    def run():
        return make_planner("rdtprm", planar.space, planar.checker, options={"mode": "connect-all"}).solve(
            problem, Termination.time(20.0))

    a, b = run(), run()
    assert a.solved and np.array_equal(a.path, b.path) and a.collision_checks == b.collision_checks
    assert [f.fate for f in goal_fates(a)] == [f.fate for f in goal_fates(b)]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_start_tree_grows_only_when_connections_are_blocked_near_it(planar, seed):
    # the start behind the post: lines from the goal trees are blocked next to the start
    behind = solve(planar.space, planar.checker, Problem(FAR, goal_set=[NEAR, START], seed=seed), "rdtprm",
                   time_limit=20.0, shortcut=False)
    assert behind.solved and behind.details["turns"][0] > 0
    planar.assert_free(behind.path, np.array(FAR), np.array([NEAR, START][behind.goal_index]))
    # the goals behind the post: the goal trees' own side blocks, the start in the open stays put
    open_start = solve(planar.space, planar.checker, Problem(START, goal_set=[FAR, [2.5, 0.3]], seed=seed), "rdtprm",
                       time_limit=20.0, shortcut=False)
    assert open_start.solved and open_start.details["turns"][0] == 0
    planar.assert_free(open_start.path, np.array(START), np.array([FAR, [2.5, 0.3]][open_start.goal_index]))


def test_goal_paths_are_revalidated_and_a_shared_edge_is_checked_once(planar):
    """A goal-set result whose second goal path runs through the post fails re-validation,
    naming that goal; the stretch both paths share is checked once, with the returned path
    (the chosen goal's entry takes that path)."""
    start, corner, near = np.array(START), np.array([0.0, 1.0]), np.array(NEAR)
    through_post = np.array([np.pi / 2 + 0.3, 0.0])
    problem = Problem(START, goal_set=[NEAR, through_post.tolist()], seed=0)

    class Given:
        name = "given"

        def solve(self, problem, termination):
            paths = [np.array([start, corner, near]), np.array([start, corner, through_post])]
            goals = [{"index": i, "fate": "reached", "quality": 0.0, "reason": "", "reached_after_s": 0.0,
                      "path": path, "path_length": None} for i, path in enumerate(paths)]
            return PlanResult(status=Status.SUCCESS, planner="given", seed=0, joint_names=["shoulder", "elbow"],
                              path=paths[0], path_length=0.0, planning_time_s=0.0, collision_checks=0,
                              samples=0, iterations=0, goal_index=0, details={"goals": goals})

    blocked = planar.checker.first_invalid(planar.space.line(corner, through_post))
    assert blocked >= 0
    before = planar.checker.counter.configurations
    result = solve(planar.space, planar.checker, problem, Given(), shortcut=False)
    assert result.status is Status.INVALID_PATH and "goals [1]" in result.message
    returned = 1 + planar.space.steps(start, corner) + planar.space.steps(corner, near)
    # the returned path (goal 0's), then goal 1's start point and its own edge up to the post
    assert planar.checker.counter.configurations - before == returned + 1 + blocked + 1
    assert np.array_equal(result.details["goals"][0]["path"], result.path)


def test_grasp_scene_paths_pass_the_reference_check():
    """The study's grasp set with two screwdrivers (connect-break) and with one (connect-all,
    every reachable goal): blocked grasps are dropped, every path runs from the start to its
    goal moving only the active joints, and plain python-fcl finds its waypoints and every
    tenth point at the resolution free (every point would take a minute for 43 joints: the
    planar and KR16 tests above check every point)."""
    import workbench
    from workbench.collision.reference import ReferenceChecker
    from workbench.scenes.files import load_scene
    from workbench.scenes.world import build_world

    for name, mode in (("justin_grasp_two_screwdrivers", "connect-break"), ("justin_grasp_one_screwdriver", "connect-all")):
        scene = load_scene(name)
        world = build_world(scene)
        blocked = set(scene.extensions["grasp_set"]["blocked_goals"])
        result = workbench.plan(scene, "rdtprm", options={"mode": mode}, seed=0, time_limit=20.0, world=world)
        assert result.solved, result.message
        fates = goal_fates(result)
        assert {f.index for f in fates if f.fate is Fate.DROPPED} == blocked
        if mode == "connect-all":
            assert all(f.fate is Fate.REACHED and len(f.path) for f in fates if f.index not in blocked)
        problem = workbench.problem_from_scene(world)
        paths = [(result.path, result.goal_index)] + [(f.path, f.index) for f in fates if len(f.path)]
        points = []
        for path, goal in paths:
            np.testing.assert_allclose(path[0], problem.start, atol=1e-9)
            np.testing.assert_allclose(path[-1], problem.goals[goal], atol=1e-9)
            dense = world.local.densify(path)
            assert np.all(dense[:, problem.inactive_joints] == problem.start[problem.inactive_joints])
            points += [path, dense[::10]]
        points = np.unique(np.concatenate(points), axis=0)
        assert np.all(ReferenceChecker(world.checker).is_valid_batch(points)), f"{name}: a path collides"


def test_rdtprm_plans_the_same_path_whichever_route_its_lines_take(monkeypatch):
    """The certified line check and the batch classifier give every line the same answer but
    count different checks, and which one a line takes depends on what the checker has learnt
    in its ledgers along the request. RDTPRM shares its turns by configurations decided, so it
    plans the same path with every line certified and with none (43-DoF grasp scene)."""
    import workbench
    from workbench.scenes.files import load_scene
    from workbench.scenes.world import build_world

    scene = load_scene("justin_grasp_two_screwdrivers")
    world = build_world(scene)
    outcome = {}
    for route, pays in (("certified", True), ("batch", False)):
        monkeypatch.setattr(world.checker, "certified_lines_pay", lambda ledger="lines", pays=pays: pays)
        result = workbench.plan(scene, "rdtprm", options={"mode": "connect-break"}, seed=3, time_limit=20.0,
                                world=world)
        assert result.solved, result.message
        outcome[route] = result
    np.testing.assert_array_equal(outcome["certified"].path, outcome["batch"].path)
    assert outcome["certified"].goal_index == outcome["batch"].goal_index
    assert outcome["certified"].collision_checks < 0.75 * outcome["batch"].collision_checks   # the routes differed


def test_a_request_counts_the_same_checks_whatever_the_checker_served_before(kr16):
    """The ledgers that choose a line's route start afresh with every request, so a request
    repeated after others gives the same result, its count of checks included."""
    robot = kr16.robot
    problem = Problem(robot.configuration({"A1": -0.6, "A2": -1.0, "A3": 0.9, "A5": 0.4}),
                      robot.configuration({"A1": 1.6, "A2": -1.2, "A3": 1.2, "A5": -0.4}), seed=4)
    first = solve(kr16.space, kr16.checker, problem, "rdt-connect", time_limit=20.0)
    for seed in range(3):
        solve(kr16.space, kr16.checker, dataclasses.replace(problem, seed=seed), "prm-visibility", time_limit=20.0)
    again = solve(kr16.space, kr16.checker, problem, "rdt-connect", time_limit=20.0)
    assert first.solved and again.solved
    np.testing.assert_array_equal(first.path, again.path)
    assert first.collision_checks == again.collision_checks


def test_a_goal_tree_gives_up_a_probed_line_toward_a_near_goal_draw_that_collides(planar):
    planner = make_planner("rdtprm", planar.space, planar.checker)
    planner._start_run(Problem(START, FAR, seed=5))
    tree = planner._new_tree()
    tree.add(np.array(FAR), -1)
    assert planar.space.distance(np.array(FAR), np.array(START)) >= 2 * planner.probe_spacing
    # the line from FAR back to the start runs through the post: probed, it is given up whole
    assert 0.0 < planner._probe(np.array(FAR), np.array(START)) < 1.0
    checks = planar.checker.counter.configurations
    assert planner._extend(tree, np.array(START), Termination.never(), probe_first=True) == -1
    assert len(tree) == 1 and planar.checker.counter.configurations - checks < 8
    # swept, the same line adds a vertex short of the post
    new = planner._extend(tree, np.array(START), Termination.never())
    assert new == 1 and planar.checker.is_valid(tree.vertices[new])
    assert not np.array_equal(tree.vertices[new], START)
    # a free line passes the probe
    free_end = np.array([0.9, 0.0])
    assert planar.space.distance(np.array(START), free_end) >= 2 * planner.probe_spacing
    assert planar.local_planner.check_motion(np.array(START), free_end)
    assert planner._probe(np.array(START), free_end) is None


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_goal_trees_not_yet_connected_take_equal_turns(planar, seed):
    # both goals behind the post: their trees take turns until one reaches the start
    problem = Problem(START, goal_set=[FAR, [2.5, 0.3], [2.4, -0.2]], seed=seed)
    result = solve(planar.space, planar.checker, problem, "rdtprm", options={"mode": "connect-break"},
                   time_limit=20.0, shortcut=False)
    assert result.solved
    goal_turns = result.details["turns"][1:]
    assert sum(goal_turns) > len(goal_turns)      # more than one round, or the test shows nothing
    assert max(goal_turns) - min(goal_turns) <= 1
    planar.assert_free(result.path, problem.start, problem.goals[result.goal_index])
