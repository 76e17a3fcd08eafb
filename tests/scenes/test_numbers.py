"""Every number of a scene is finite and within its physical bounds, checked where it enters:
a NaN or an infinity is a clear error naming the field, never a scene that silently switches
collision checking off (the NaN box of issue 12 planned straight through a KR16)."""

from __future__ import annotations

import copy
import json
import math
import re

import pytest
import yaml

from workbench.cli import EXIT_ERROR, EXIT_INVALID_PROBLEM, main
from workbench.paths import SCENES_DIR
from workbench.scenes import schema
from workbench.scenes.files import load_scene, save_scene
from workbench.scenes.schema import SceneError, parse_scene

NAN, INF = float("nan"), float("inf")


def kr16() -> dict:
    return yaml.safe_load((SCENES_DIR / "kr16_cell_pillar.yaml").read_text())


def around_the_robot(size) -> dict:
    """The issue's reproduction: a box at [0, 0, 1] that swallows the KR16."""
    data = kr16()
    data["obstacles"] = [{"name": "cage", "shape": "box", "size": size, "position": [0.0, 0.0, 1.0]}]
    return data


def test_a_box_around_the_robot_makes_the_start_invalid(tmp_path, capsys):
    path = tmp_path / "cage.yaml"
    path.write_text(yaml.safe_dump(around_the_robot([10.0, 10.0, 10.0])))
    assert main(["plan", str(path), "--time-limit", "1"]) == EXIT_INVALID_PROBLEM
    assert "invalid_start" in capsys.readouterr().out


@pytest.mark.parametrize("written", [".nan", ".inf", "-.inf", ".NaN"])
def test_a_non_finite_box_size_is_an_error_from_the_cli(tmp_path, capsys, written):
    text = yaml.safe_dump(around_the_robot([10.0, 10.0, 10.0])).replace("- 10.0", f"- {written}", 1)
    path = tmp_path / "cage.yaml"
    path.write_text(text)
    assert main(["plan", str(path), "--time-limit", "1"]) == EXIT_ERROR
    captured = capsys.readouterr()
    assert "success" not in captured.out
    assert "obstacles.0.size.0" in captured.err and "finite" in captured.err


@pytest.mark.parametrize("field, place", [
    (lambda d, v: d["obstacles"][0].__setitem__("position", [0.0, v, 1.0]), "obstacles.0.position.1"),
    (lambda d, v: d["obstacles"][0].__setitem__("rpy", [v, 0.0, 0.0]), "obstacles.0.rpy.0"),
    (lambda d, v: d["obstacles"][0].__setitem__("size", [v, 1.0, 1.0]), "obstacles.0.size.0"),
    (lambda d, v: d["robot"].__setitem__("base_position", [v, 0.0, 0.0]), "robot.base_position.0"),
    (lambda d, v: d["robot"].__setitem__("base_rpy", [0.0, 0.0, v]), "robot.base_rpy.2"),
    (lambda d, v: d["planner"].__setitem__("time_limit", v), "planner.time_limit"),
    (lambda d, v: d["planner"].__setitem__("resolution", v), "planner.resolution"),
    (lambda d, v: d["planner"].__setitem__("padding", v), "planner.padding"),
    (lambda d, v: d["start"].__setitem__("A1", v), "start"),
    (lambda d, v: d.__setitem__("goal", [v] * 6), "goal"),
    (lambda d, v: d["planner"].__setitem__("options", {"goal_bias": v}), "planner.options"),
    (lambda d, v: d.__setitem__("extensions", {"region": {"min": [0.0, v]}}), "extensions"),
])
@pytest.mark.parametrize("value", [NAN, INF, -INF])
def test_every_non_finite_number_is_refused_naming_its_field(field, place, value):
    data = around_the_robot([1.0, 1.0, 1.0])
    data["obstacles"][0]["position"] = [2.0, 0.0, 1.0]
    field(data, value)
    with pytest.raises(SceneError, match=re.escape(place)):
        parse_scene(data)


@pytest.mark.parametrize("change, message", [
    (lambda d: d["planner"].__setitem__("time_limit", schema.MAX_TIME_LIMIT * 2), "planner.time_limit"),
    (lambda d: d["planner"].__setitem__("resolution", 1e-5), "planner.resolution"),
    (lambda d: d["planner"].__setitem__("padding", 5.0), "planner.padding"),
    (lambda d: d["planner"].__setitem__("seed", -5), "planner.seed"),
    (lambda d: d["obstacles"][0].__setitem__("size", [1.0, 0.0, 1.0]), "obstacles.0.size.1"),
    (lambda d: d["obstacles"][0].__setitem__("size", [1.0, 1e6, 1.0]), "obstacles.0.size.1"),
    (lambda d: d["obstacles"][0].__setitem__("position", [1e5, 0.0, 0.0]), "obstacles.0.position.0"),
    (lambda d: d["obstacles"][0].__setitem__("rpy", [0.0, 7.0, 0.0]), "obstacles.0.rpy.1"),
    (lambda d: d["obstacles"][0].__setitem__("size", [True, 1.0, 1.0]), "obstacles.0.size.0"),
    (lambda d: d["obstacles"][0].__setitem__("size", ["1", 1.0, 1.0]), "obstacles.0.size.0"),
    (lambda d: d["obstacles"][0].__setitem__("name", ""), "obstacles.0.name"),
])
def test_numbers_outside_their_physical_bounds_are_refused(change, message):
    data = around_the_robot([1.0, 1.0, 1.0])
    change(data)
    with pytest.raises(SceneError, match=re.escape(message)):
        parse_scene(data)


def test_the_bounds_are_stated_in_the_json_schema():
    definitions = schema.scene_json_schema()["$defs"]
    planner = definitions["PlannerSettings"]["properties"]
    assert planner["time_limit"]["maximum"] == schema.MAX_TIME_LIMIT
    assert planner["seed"]["minimum"] == 0
    resolution = next(option for option in planner["resolution"]["anyOf"] if option["type"] == "number")
    assert resolution["minimum"] == schema.MIN_RESOLUTION
    position = definitions["ObstacleSpec"]["properties"]["position"]
    assert position["items"]["maximum"] == schema.MAX_COORDINATE and position["minItems"] == 3
    size_options = definitions["ObstacleSpec"]["properties"]["size"]["anyOf"]
    size = next(option for option in size_options if option["type"] == "array")
    assert size["items"]["exclusiveMinimum"] == 0 and size["items"]["maximum"] == schema.MAX_LENGTH
    assert definitions["RobotSpec"]["properties"]["base_rpy"]["items"]["maximum"] == pytest.approx(2 * math.pi)


def test_repeated_obstacle_names_in_a_large_scene_are_named():
    data = kr16()
    data["obstacles"] = [{"name": f"box_{i}", "shape": "sphere", "radius": 0.01, "position": [5.0, 0.0, 0.01 * i % 3]}
                         for i in range(40_000)]
    data["hidden_obstacles"] = [{"name": "box_17", "shape": "sphere", "radius": 0.01}]
    with pytest.raises(SceneError, match=r"repeated: \['box_17'\]"):
        parse_scene(data)
    del data["hidden_obstacles"]
    assert len(parse_scene(data).obstacles) == 40_000


def test_a_stored_scene_comes_back_unchanged_and_can_be_written_again(tmp_path):
    """GET-then-PUT: what the store gives back parses again to the same scene."""
    from workbench.server.store import Store

    store = Store(tmp_path / "store")
    scene = parse_scene({**kr16(), "name": "kr16_copy", "extensions": {"region": {"min": [0.1, -0.25, 1e-9]}}})
    store.create_scene(scene)
    record = store.get_scene("kr16_copy")
    text = json.dumps(record["scene"], allow_nan=False)  # what the API sends
    again = parse_scene(json.loads(text))
    assert again.model_dump() == scene.model_dump()
    store.put_scene("kr16_copy", again)
    assert store.get_scene("kr16_copy")["scene"] == record["scene"]


def test_scene_files_round_trip_the_bounded_numbers(tmp_path):
    data = copy.deepcopy(kr16())
    data["obstacles"][0]["rpy"] = [schema.MAX_ANGLE, -schema.MAX_ANGLE, 0.0]
    data["obstacles"][0]["position"] = [schema.MAX_COORDINATE, -schema.MAX_COORDINATE, 1e-300]
    scene = parse_scene(data)
    for name in ("scene.yaml", "scene.json"):
        save_scene(scene, tmp_path / name)
        assert load_scene(tmp_path / name).model_dump() == scene.model_dump()


@pytest.mark.parametrize("arguments, named", [
    (["--time-limit", "inf"], "error: --time-limit: "),
    (["--time-limit", "nan"], "error: --time-limit: "),
    (["--time-limit", "-1"], "error: --time-limit: "),
    (["--resolution", "nan"], "error: --resolution: "),
    (["--resolution", "1e-5"], "error: --resolution: "),
    (["--seed", "-5"], "error: --seed: "),
])
def test_command_line_overrides_are_bounded_like_the_scene(arguments, named, capsys):
    assert main(["plan", "kr16_cell_pillar", *arguments]) == EXIT_ERROR
    error = capsys.readouterr().err
    assert named in error and "Traceback" not in error


@pytest.mark.parametrize("limit", [INF, NAN, True, 0.0])
def test_a_segment_time_limit_is_bounded_like_the_scene(limit):
    from workbench.scenes.request import PlanSettings, check_plan_settings

    data = yaml.safe_load((SCENES_DIR / "justin_workshop.yaml").read_text())
    task = data["tasks"][3]["name"]
    data.setdefault("extensions", {})["task_segments"] = {task: [{"time_limit": 1.0}, {"time_limit": limit}]}
    scene = parse_scene(data) if math.isfinite(limit) else None
    if scene is None:  # the scene schema already refuses a non-finite number anywhere in extensions
        with pytest.raises(SceneError, match="extensions"):
            parse_scene(data)
        return
    with pytest.raises(SceneError, match=rf"task_segments\.{re.escape(task)}\.1\.time_limit"):
        check_plan_settings(scene, PlanSettings(task=task))


def test_a_scene_read_over_the_api_can_be_written_back(tmp_path):
    """GET-then-PUT of a stored scene: what the API gives back is accepted again unchanged."""
    from fastapi.testclient import TestClient

    from workbench.server.api import Settings, create_app

    settings = Settings(data_dir=tmp_path, max_concurrent_jobs=1, warmup=False, gui_port=1, worker_niceness=0,
                        allowed_hosts=["testserver"])
    data = {**kr16(), "name": "kr16_round_trip", "extensions": {"region": {"min": [0.1, -0.25, 1e-9], "n": 3}}}
    data["obstacles"][0]["rpy"] = [schema.MAX_ANGLE, 0.0, -1e-300]
    with TestClient(create_app(settings)) as client:
        assert client.post("/api/scenes", json=data).status_code == 201
        stored = client.get("/api/scenes/kr16_round_trip").json()["scene"]
        assert client.put("/api/scenes/kr16_round_trip", json=stored).status_code == 200
        assert client.get("/api/scenes/kr16_round_trip").json()["scene"] == stored
        assert parse_scene(stored).model_dump() == parse_scene(data).model_dump()
