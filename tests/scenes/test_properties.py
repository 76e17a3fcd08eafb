"""Property-based tests (hypothesis) of scene parsing and configuration resolution: for every
input a clear :class:`SceneError` or a valid answer, never a crash and never a wrong answer."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from workbench.model.robot import Robot
from workbench.paths import SCENES_DIR
from workbench.scenes import schema
from workbench.scenes.schema import SceneError, non_finite_numbers, parse_scene
from workbench.scenes.world import check_scene, resolve_configuration

PROPERTIES = settings(max_examples=150, deadline=None, derandomize=True,
                      suppress_health_check=[HealthCheck.too_slow])
BASE = yaml.safe_load((SCENES_DIR / "kr16_cell_pillar.yaml").read_text())
ROBOT = Robot.load("kr16")

any_float = st.floats(allow_nan=True, allow_infinity=True)
scalars = st.none() | st.booleans() | st.integers(-10**20, 10**20) | any_float | st.text(max_size=8)
json_like = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                         | st.dictionaries(st.text(max_size=6), inner, max_size=4), max_leaves=12)

# places in the base scene a hostile document may put any value
PLACES = [("name",), ("description",), ("version",), ("robot",), ("robot", "urdf"), ("robot", "base_position"),
          ("robot", "base_rpy"), ("obstacles",), ("obstacles", 0), ("obstacles", 0, "shape"),
          ("obstacles", 0, "size"), ("obstacles", 0, "radius"), ("obstacles", 0, "length"),
          ("obstacles", 0, "position"), ("obstacles", 0, "rpy"), ("obstacles", 0, "scale"),
          ("obstacles", 0, "name"), ("start",), ("goal",), ("goal_set",), ("active_joints",), ("planner",),
          ("planner", "time_limit"), ("planner", "seed"), ("planner", "resolution"), ("planner", "padding"),
          ("planner", "options"), ("tasks",), ("extensions",), ("unknown_field",)]


def put(data: dict, place: tuple, value) -> dict:
    data = copy.deepcopy(data)
    target = data
    for key in place[:-1]:
        target = target[key]
    target[place[-1]] = value
    return data


def assert_valid(scene: schema.Scene) -> None:
    """What every accepted scene satisfies: finite numbers within their bounds, and it
    survives a JSON round trip unchanged (what the store and the API do with it)."""
    dumped = scene.model_dump(mode="json", exclude_none=True)
    assert non_finite_numbers(dumped) == []
    again = parse_scene(json.loads(json.dumps(dumped, allow_nan=False)))
    assert again.model_dump() == scene.model_dump()
    for obstacle in scene.obstacles + scene.hidden_obstacles:
        assert all(abs(v) <= schema.MAX_COORDINATE for v in obstacle.position)
        assert all(abs(v) <= schema.MAX_ANGLE for v in obstacle.rpy)
        for length in (obstacle.size or []) + [obstacle.radius or 1.0, obstacle.length or 1.0]:
            assert 0 < length <= schema.MAX_LENGTH
    assert 0 < scene.planner.time_limit <= schema.MAX_TIME_LIMIT
    assert 0 <= scene.planner.seed <= schema.MAX_SEED


@PROPERTIES
@given(place=st.sampled_from(PLACES), value=json_like)
def test_any_value_anywhere_is_a_scene_error_or_a_valid_scene(place, value):
    try:
        scene = parse_scene(put(BASE, place, value))
    except SceneError as error:
        assert str(error).startswith("invalid scene")
        return
    assert_valid(scene)


@PROPERTIES
@given(data=json_like)
def test_any_document_is_a_scene_error_or_a_valid_scene(data):
    try:
        scene = parse_scene(data)
    except SceneError:
        return
    assert_valid(scene)


# (place, lower bound, lower bound included, upper bound) of every bounded number
BOUNDED = [
    (("obstacles", 0, "position", 0), -schema.MAX_COORDINATE, True, schema.MAX_COORDINATE),
    (("obstacles", 0, "rpy", 2), -schema.MAX_ANGLE, True, schema.MAX_ANGLE),
    (("obstacles", 0, "radius"), 0.0, False, schema.MAX_LENGTH),
    (("obstacles", 0, "length"), 0.0, False, schema.MAX_LENGTH),
    (("robot", "base_position", 2), -schema.MAX_COORDINATE, True, schema.MAX_COORDINATE),
    (("robot", "base_rpy", 0), -schema.MAX_ANGLE, True, schema.MAX_ANGLE),
    (("planner", "time_limit"), 0.0, False, schema.MAX_TIME_LIMIT),
    (("planner", "resolution"), schema.MIN_RESOLUTION, True, schema.MAX_RESOLUTION),
    (("planner", "padding"), 0.0, True, schema.MAX_PADDING),
]


def value_at(scene: schema.Scene, place: tuple):
    target = scene
    for key in place:
        target = target[key] if isinstance(key, int) else getattr(target, key)
    return target


@PROPERTIES
@given(bounded=st.sampled_from(BOUNDED), value=any_float | st.integers(-10**6, 10**6)
       | st.sampled_from([0.0, -0.0, 1e-300, schema.MAX_ANGLE, schema.MAX_COORDINATE, schema.MIN_RESOLUTION]))
def test_a_number_is_accepted_exactly_when_finite_and_within_its_bounds(bounded, value):
    place, low, low_included, high = bounded
    base = put(BASE, ("obstacles", 0), {"name": "probe", "shape": "cylinder", "radius": 0.1, "length": 1.0,
                                            "position": [1.0, 0.0, 0.5], "rpy": [0.0, 0.0, 0.0]})
    base = put(base, ("robot",), {"urdf": "kr16", "base_position": [0.0, 0.0, 0.0], "base_rpy": [0.0, 0.0, 0.0]})
    base = put(base, ("planner",), {**base["planner"], "resolution": 5.0, "padding": 0.02})
    inside = math.isfinite(value) and (value >= low if low_included else value > low) and value <= high
    try:
        scene = parse_scene(put(base, place, value))
    except SceneError as error:
        assert not inside, f"{value!r} refused at {place}: {error}"
        assert ".".join(map(str, place)) in str(error)
        return
    assert inside, f"{value!r} accepted at {place}"
    assert value_at(scene, place) == value


# ---------------------------------------------------------------------- configurations
joint_values = any_float | st.integers(-10, 10) | st.booleans() | st.sampled_from(list(ROBOT.lower) + list(ROBOT.upper))
configuration_specs = (
    st.dictionaries(st.sampled_from(ROBOT.joint_names) | st.text(max_size=4), joint_values, max_size=8)
    | st.lists(joint_values, min_size=0, max_size=ROBOT.dof + 2)
    | st.lists(st.floats(-3.5, 3.5), min_size=ROBOT.dof, max_size=ROBOT.dof)
    | st.sampled_from(sorted(ROBOT.named_configurations)) | st.text(max_size=6)
)


def expected_configuration(spec) -> np.ndarray | None:
    """The configuration ``spec`` stands for, or None where it stands for none."""
    def number(value):
        return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)

    if isinstance(spec, str):
        if spec not in ROBOT.named_configurations:
            return None
        q = ROBOT.named_configurations[spec].copy()
    elif isinstance(spec, list):
        if len(spec) != ROBOT.dof or not all(number(v) for v in spec):
            return None
        q = np.array(spec, dtype=float)
    else:
        if any(joint not in ROBOT.joint_index or not number(value) for joint, value in spec.items()):
            return None
        q = ROBOT.home().copy()
        for joint, value in spec.items():
            q[ROBOT.joint_index[joint]] = value
    if np.any(q < ROBOT.lower - 1e-9) or np.any(q > ROBOT.upper + 1e-9):
        return None
    return q


@PROPERTIES
@given(spec=configuration_specs)
def test_a_configuration_resolves_to_what_it_says_or_is_a_scene_error(spec):
    expected = expected_configuration(spec)
    try:
        q = resolve_configuration(ROBOT, spec, "goal")
    except SceneError as error:
        assert expected is None, f"{spec!r} refused: {error}"
        assert str(error).startswith("goal: ")
        return
    assert expected is not None, f"{spec!r} accepted as {q}"
    np.testing.assert_array_equal(q, expected)


@PROPERTIES
@given(spec=configuration_specs)
def test_a_scene_configuration_is_checked_before_it_is_used(spec):
    """Through the schema and the robot-aware check: accepted only where it means a
    configuration within the limits."""
    expected = expected_configuration(spec)
    try:
        check_scene(parse_scene(put(BASE, ("start",), spec)))
    except SceneError as error:
        assert expected is None, f"{spec!r} refused: {error}"
        assert "start" in str(error)
        return
    assert expected is not None, f"{spec!r} accepted"


@pytest.mark.parametrize("spec", [[float("nan")] * 6, {"A1": float("inf")}, (0.0,) * 6, np.zeros(6)])
def test_configurations_from_python_are_checked_too(spec):
    if isinstance(spec, (tuple, np.ndarray)):
        np.testing.assert_array_equal(resolve_configuration(ROBOT, spec), np.zeros(6))
    else:
        with pytest.raises(SceneError, match="finite"):
            resolve_configuration(ROBOT, spec)


OVERRIDES = {"time_limit": (0.0, False, schema.MAX_TIME_LIMIT),
             "resolution": (schema.MIN_RESOLUTION, True, schema.MAX_RESOLUTION),
             "padding": (0.0, True, schema.MAX_PADDING)}


@PROPERTIES
@given(name=st.sampled_from(sorted(OVERRIDES)),
       value=any_float | st.integers(-10**6, 10**6) | st.booleans() | st.text(max_size=3))
def test_an_override_is_accepted_exactly_when_the_scene_would_accept_it(name, value):
    low, low_included, high = OVERRIDES[name]
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    inside = number and math.isfinite(value) and (value >= low if low_included else value > low) and value <= high
    try:
        schema.check_planner_numbers(**{name: value})
    except SceneError as error:
        assert not inside, f"{name}={value!r} refused: {error}"
        assert str(error).startswith(name)
        return
    assert inside, f"{name}={value!r} accepted"
