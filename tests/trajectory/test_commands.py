"""``workbench plan ... --trajectory FILE``: the file in the format of its suffix (or of
--trajectory-format), parsed back; bad flags, flags without --trajectory, an unknown suffix and
a plan that found no path are one line of error naming the flag, exit code 1."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.server.api_fixtures import blocked_scene
from workbench.cli import EXIT_ERROR, EXIT_OK, main
from workbench.trajectory.formats import parse


@pytest.mark.parametrize("file, name, extra", [
    ("out.json", "json", []), ("out.csv", "csv", []), ("out.yaml", "moveit", []),
    ("out.ros", "ros2", ["--trajectory-format", "ros2"]),
])
def test_the_file_holds_the_trajectory_in_its_format(tmp_path, capsys, file, name, extra):
    target = tmp_path / file
    code = main(["plan", "kr16_cell_pillar", "--json", "--trajectory", str(target), "--max-velocity-scaling", "0.5",
                 "--max-acceleration-scaling", "0.5", *extra])
    assert code == EXIT_OK
    result = json.loads(capsys.readouterr().out)
    samples = parse(target.read_text(), name)
    assert result["trajectory"]["format"] == name and len(samples) == result["trajectory"]["samples"]
    np.testing.assert_allclose(samples.positions[-1], result["path"][-1], atol=1e-12)
    assert samples.joint_names == result["joint_names"]
    assert result["trajectory"]["limits"]["acceleration"][0] == 3.0      # 6 rad/s² scaled by 0.5


def test_the_summary_line_and_per_joint_limits(tmp_path, capsys):
    target = tmp_path / "t.json"
    assert main(["plan", "kr16_cell_pillar", "--trajectory", str(target), "--acceleration-limit", "A1=1.5",
                 "--jerk-limited", "--sample-rate", "20"]) == EXIT_OK
    assert "trajectory: " in capsys.readouterr().out
    data = json.loads(target.read_text())
    assert data["info"]["method"] == "ruckig" and data["info"]["limits"]["acceleration"][0] == 1.5
    assert np.allclose(np.diff(data["time_from_start"][:-1]), 0.05)


@pytest.mark.parametrize("argv, message", [
    (["--trajectory", "t.json", "--max-velocity-scaling", "0"], "argument --max-velocity-scaling: '0' is not a finite"),
    (["--trajectory", "t.json", "--max-acceleration-scaling", "1.2"], "'1.2' is not a finite number in (0, 1]"),
    (["--trajectory", "t.json", "--acceleration-limit", "A1=-1"], "'-1' is not a finite number in (0, 1e+06]"),
    (["--trajectory", "t.json", "--velocity-limit", "A1"], "'A1': write JOINT=VALUE"),
    (["--trajectory", "t.json", "--sample-rate", "nan"], "argument --sample-rate: 'nan'"),
])
def test_bad_trajectory_numbers_are_usage_errors(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as exit_:
        main(["plan", "kr16_cell_pillar", *argv])
    assert exit_.value.code == EXIT_ERROR and message in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["--max-velocity-scaling", "0.5"], "error: --max-velocity-scaling: only with --trajectory FILE"),
    (["--trajectory", "t.txt"], "error: --trajectory: 't.txt' has no known suffix"),
    (["--trajectory", "t.json", "--acceleration-limit", "A7=1"], "error: --acceleration-limit: unknown joint(s) ['A7']"),
])
def test_trajectory_errors_name_the_flag(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    assert main(["plan", "kr16_cell_pillar", *argv]) == EXIT_ERROR
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1
    assert not (tmp_path / "t.json").exists()


def test_a_plan_without_a_path_writes_nothing_and_says_so(tmp_path, capsys):
    scene = tmp_path / "blocked.json"
    scene.write_text(json.dumps(blocked_scene()))
    target = tmp_path / "t.json"
    assert main(["plan", str(scene), "--time-limit", "0.2", "--trajectory", str(target)]) == EXIT_ERROR
    assert "error: --trajectory: nothing written, the plan ended timeout" in capsys.readouterr().err
    assert not target.exists()
