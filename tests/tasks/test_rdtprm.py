"""RDTPRM: goal sets with one tree per goal (planning/planners/rdtprm.py)."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.planning.planners import make_planner
from workbench.planning.planners.rdtprm import Fate, goal_fates
from workbench.planning.problem import Problem, Status, Termination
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
