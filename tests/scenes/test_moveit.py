"""MoveIt planning scenes in: obstacles and poses equal their source, warnings for what is not
imported, clear errors for malformed input."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from workbench.cli import main
from workbench.scenes.files import load_scene
from workbench.scenes.moveit import apply_request, import_moveit, pose_to_position_rpy, scene_from_message
from workbench.scenes.schema import SceneError, pose_matrix

FIXTURES = Path(__file__).parent / "moveit"
S = np.sqrt(0.5)


def _Rz90():
    return np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def _by_name(scene: dict) -> dict:
    return {o["name"]: o for o in scene["obstacles"]}


def _pose(obstacle: dict) -> np.ndarray:
    return pose_matrix(obstacle["position"], obstacle["rpy"])


@pytest.mark.parametrize("source", ["shelf.yaml", "shelf.scene"])
def test_obstacles_and_poses_equal_the_source(source):
    imported = import_moveit(FIXTURES / source, robot="kr16")
    obstacles = _by_name(imported.scene)
    assert sorted(obstacles) == ["ball", "table/0", "table/1", "tetra"]
    board, leg = obstacles["table/0"], obstacles["table/1"]
    # the table is turned 90 degrees about z; its box sits 0.1 m above the object's origin
    assert board["shape"] == "box" and board["size"] == pytest.approx([1.2, 0.8, 0.05])
    assert _pose(board)[:3, 3] == pytest.approx([0.6, 0.0, 0.5])
    assert _pose(board)[:3, :3] == pytest.approx(_Rz90(), abs=1e-12)
    # the cylinder's offset (0.5, 0.3, -0.3) turns with the object; its own 90 degrees about x
    # and the object's about z put its axis along world x
    assert leg["shape"] == "cylinder" and leg["radius"] == pytest.approx(0.05) and leg["length"] == pytest.approx(0.8)
    assert _pose(leg)[:3, 3] == pytest.approx([0.3, 0.5, 0.1])
    assert _pose(leg)[:3, 2] == pytest.approx([1.0, 0.0, 0.0], abs=1e-12)
    assert obstacles["ball"]["radius"] == pytest.approx(0.1) and obstacles["ball"]["position"] == pytest.approx([0, 0.5, 1])
    vertices, triangles = imported.meshes[obstacles["tetra"]["mesh"]]
    assert vertices.shape == (4, 3) and triangles.tolist() == [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]
    assert obstacles["tetra"]["position"] == pytest.approx([1, 1, 0])
    imported.validated()


def test_both_formats_agree():
    a, b = (_by_name(import_moveit(FIXTURES / name, robot="kr16").scene) for name in ("shelf.yaml", "shelf.scene"))
    for name in a:
        assert _pose(a[name]) == pytest.approx(_pose(b[name]), abs=1e-12)


def test_request_start_and_joint_goal_with_warnings():
    imported = import_moveit(FIXTURES / "shelf.yaml", FIXTURES / "request.yaml")
    scene = imported.scene
    assert scene["robot"]["urdf"] == "kr16"
    assert scene["start"] == {"A1": 0.2, "A2": -0.5}   # the request's start over the scene's state
    assert scene["goal"] == {"A1": 1.0, "A2": -1.0}
    assert scene["active_joints"] == "arm" and scene["planner"]["time_limit"] == 2.5
    assert any("path_constraints" in w for w in imported.warnings)


def test_several_goal_constraints_make_a_goal_set():
    imported = scene_from_message({"robot_model_name": "kr16"})
    apply_request(imported, {"request": {"goal_constraints": [
        {"joint_constraints": [{"joint_name": "A1", "position": 0.5}]},
        {"joint_constraints": [{"joint_name": "A1", "position": -0.5}], "position_constraints": [{"link_name": "t"}]}]}})
    assert imported.scene["goal_set"] == [{"A1": 0.5}, {"A1": -0.5}]
    assert any("position_constraints" in w for w in imported.warnings)


def test_unsupported_parts_are_named_in_warnings():
    message = {
        "robot_model_name": "kr16",
        "robot_state": {"attached_collision_objects": [{"link_name": "tool0", "object": {"id": "gripper_box"}}]},
        "world": {"collision_objects": [
            {"id": "far", "header": {"frame_id": "camera"}, "primitives": [{"type": 1, "dimensions": [1, 1, 1]}],
             "primitive_poses": [{}]},
            {"id": "kept", "header": {"frame_id": "world"}, "primitives": [{"type": 2, "dimensions": [0.1]}],
             "primitive_poses": [{"position": {"x": 1.0}}]},
            {"id": "gone", "operation": 1}],
            "octomap": {"octomap": {"data": [1, 2, 3]}}},
    }
    imported = scene_from_message(message)
    text = "\n".join(imported.warnings)
    for needle in ("gripper_box", "octomap", "'camera'", "'far'", "'gone'"):
        assert needle in text
    assert [obstacle["name"] for obstacle in imported.scene["obstacles"]] == ["kept"]


def test_fixed_frame_transforms_place_objects():
    message = {"robot_model_name": "kr16",
               "fixed_frame_transforms": [{"header": {"frame_id": "world"}, "child_frame_id": "table_frame",
                                           "transform": {"translation": {"x": 1.0, "y": 0, "z": 0},
                                                         "rotation": {"x": 0, "y": 0, "z": S, "w": S}}}],
               "world": {"collision_objects": [
                   {"id": "cube", "header": {"frame_id": "table_frame"},
                    "primitives": [{"type": "BOX", "dimensions": [0.1, 0.1, 0.1]}],
                    "primitive_poses": [{"position": {"x": 0.5, "y": 0, "z": 0}}]}]}}
    cube = scene_from_message(message).scene["obstacles"][0]
    assert cube["position"] == pytest.approx([1.0, 0.5, 0.0])


@pytest.mark.parametrize("primitive, message", [
    ({"type": 4, "dimensions": [1, 0.2]}, "cones are not supported"),
    ({"type": 9, "dimensions": [1]}, "unknown primitive type"),
    ({"type": 1, "dimensions": [1, 1]}, "needs 3 dimensions"),
    ({"type": 2, "dimensions": ["big"]}, "finite number"),
])
def test_malformed_primitives_are_refused(primitive, message):
    scene = {"robot_model_name": "kr16", "world": {"collision_objects": [
        {"id": "thing", "primitives": [primitive], "primitive_poses": [{}]}]}}
    with pytest.raises(SceneError, match=message):
        scene_from_message(scene)


def test_malformed_input_errors(tmp_path):
    with pytest.raises(SceneError, match="primitive_poses"):
        scene_from_message({"robot_model_name": "kr16", "world": {"collision_objects": [
            {"id": "x", "primitives": [{"type": 2, "dimensions": [1]}]}]}})
    with pytest.raises(SceneError, match="--robot"):
        scene_from_message({"world": {}})
    with pytest.raises(SceneError, match="vertex indices"):
        scene_from_message({"robot_model_name": "kr16", "world": {"collision_objects": [
            {"id": "m", "meshes": [{"vertices": [{"x": 0, "y": 0, "z": 0}], "triangles": [{"vertex_indices": [0, 1, 2]}]}],
             "mesh_poses": [{}]}]}})
    broken = tmp_path / "broken.scene"
    broken.write_text("s\n* box\n1\nbox\n1 2\n0 0 0\n0 0 0 1\n0 0 0 0\n.\n")
    with pytest.raises(SceneError, match="line 5.*box size"):
        import_moveit(broken, robot="kr16")
    cone = tmp_path / "cone.scene"
    cone.write_text("s\n* c\n1\ncone\n0.1 0.5\n0 0 0\n0 0 0 1\n0 0 0 0\n.\n")
    with pytest.raises(SceneError, match="cones are not supported"):
        import_moveit(cone, robot="kr16")
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("world: [unclosed")
    with pytest.raises(SceneError, match="cannot parse"):
        import_moveit(bad_yaml, robot="kr16")


def test_rpy_round_trip():
    rng = np.random.default_rng(0)
    for rpy in rng.uniform(-3, 3, (50, 3)).tolist() + [[0.3, np.pi / 2, 0.2], [0.3, -np.pi / 2, -1.0]]:
        pose = pose_matrix([1, 2, 3], rpy)
        position, back = pose_to_position_rpy(pose)
        assert pose_matrix(position, back) == pytest.approx(pose, abs=1e-9)


def test_cli_writes_a_loadable_scene(tmp_path, capsys):
    output = tmp_path / "imported.yaml"
    code = main(["import", "moveit", str(FIXTURES / "shelf.yaml"), "--request", str(FIXTURES / "request.yaml"),
                 "-o", str(output)])
    assert code == 0
    assert "path_constraints" in capsys.readouterr().err
    scene = load_scene(output)
    assert {o.name for o in scene.obstacles} == {"ball", "table/0", "table/1", "tetra"}
    tetra = next(o for o in scene.obstacles if o.name == "tetra")
    assert (output.parent / tetra.mesh).is_file()
    assert yaml.safe_load(output.read_text())["goal"] == {"A1": 1.0, "A2": -1.0}


# MotionBenchMaker writes MoveIt's messages with positions and quaternions as lists, its objects in
# the robot's root link, and the start state with every joint of the Panda (fingers included)
MOTION_BENCH_MAKER = {
    "name": "box_0001", "robot_model_name": "panda",
    "fixed_frame_transforms": [{"header": {"frame_id": "world"}, "child_frame_id": "panda_link0",
                                "transform": {"translation": [0, 0, 0], "rotation": [0, 0, 0, 1]}}],
    "world": {"collision_objects": [
        {"id": "box_bottom", "header": {"frame_id": "panda_link0"},
         "pose": {"position": [0.55, -0.6, 0.2], "orientation": [0, 0, 0.7071068, 0.7071068]},
         "primitives": [{"type": 1, "dimensions": [0.3, 0.4, 0.02]}],
         "primitive_poses": [{"position": [0, 0, 0], "orientation": [0, 0, 0, 1]}]},
        {"id": "box_side", "header": {"frame_id": "panda_link0"},
         "pose": {"position": [0.55, -0.8, 0.3], "orientation": [0, 0, 0, 1]},
         "primitives": [{"type": 1, "dimensions": [0.3, 0.02, 0.2]}],
         "primitive_poses": [{"position": [0, 0, 0], "orientation": [0, 0, 0, 1]}]}]},
    "robot_state": {"joint_state": {
        "name": [f"panda_joint{i}" for i in range(1, 8)] + ["panda_finger_joint1", "panda_finger_joint2"],
        "position": [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.065, 0.065]}},
}
MOTION_BENCH_MAKER_REQUEST = {
    "group_name": "panda_arm", "allowed_planning_time": 1.0,
    "goal_constraints": [{"joint_constraints": [{"joint_name": f"panda_joint{i}", "position": value}
                                                for i, value in zip(range(1, 8), (1.2, -0.5, 0.0, -2.0, 0.0, 1.6, 0.785))]}],
}


def test_motion_bench_maker_files_import_as_they_are(tmp_path):
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump(MOTION_BENCH_MAKER))
    (tmp_path / "request.yaml").write_text(yaml.safe_dump(MOTION_BENCH_MAKER_REQUEST))
    imported = import_moveit(tmp_path / "scene.yaml", tmp_path / "request.yaml")
    obstacles = _by_name(imported.scene)
    assert sorted(obstacles) == ["box_bottom", "box_side"]          # the root link is a frame, lists are poses
    assert _pose(obstacles["box_bottom"])[:3, 3] == pytest.approx([0.55, -0.6, 0.2])
    assert _pose(obstacles["box_bottom"])[:3, :3] == pytest.approx(_Rz90(), abs=1e-6)
    start = imported.scene["start"]
    assert "panda_finger_joint2" not in start and start["panda_finger_joint1"] == pytest.approx(0.04)
    assert any("'panda_finger_joint2' left out (follows 'panda_finger_joint1')" in w for w in imported.warnings)
    assert any("'panda_finger_joint1' at 0.065 is beyond its limit; clamped to 0.04" in w for w in imported.warnings)
    assert imported.scene["active_joints"] == "panda_arm"              # MoveIt's group name, as it is
    scene = imported.save(tmp_path / "out.yaml")
    assert main(["plan", str(tmp_path / "out.yaml"), "--time-limit", "5"]) == 0
    assert load_scene(tmp_path / "out.yaml").active_joints == scene.active_joints == "panda_arm"


def test_a_file_whose_objects_all_stay_out_is_an_error(tmp_path):
    message = yaml.safe_load(yaml.safe_dump(MOTION_BENCH_MAKER))
    for item in message["world"]["collision_objects"]:
        item["header"]["frame_id"] = "camera_link"
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump(message))
    with pytest.raises(SceneError, match=r"none of the 2 collision objects could be imported: object 'box_bottom' "
                                         r"was not imported: its frame 'camera_link' is unknown here"):
        import_moveit(tmp_path / "scene.yaml")
