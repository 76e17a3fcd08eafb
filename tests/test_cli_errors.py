"""Rough edges of the command line: bad numbers and unwritable outputs give one line of error
and exit code 1 (2 means "no path" or "incomplete"), never a traceback."""

from __future__ import annotations

import pytest

from workbench.cli import EXIT_ERROR, main


@pytest.mark.parametrize("argv, message", [
    (["bench", "kr16_cell_pillar", "--workers", "0"], "'0' is not a positive whole number"),
    (["bench", "kr16_cell_pillar", "--runs", "-3"], "'-3' is not a positive whole number"),
    (["serve", "--port", "99999"], "'99999' is not a port number"),
    (["explore", "kr16_explore_open", "--density", "inf"], "'inf' is not a finite number in (0, 10000]"),
    (["explore", "kr16_explore_open", "--density", "1e308"], "is not a finite number in (0, 10000]"),
    (["explore", "kr16_explore_open", "--voxel-size", "0.001"], "is not a finite number in [0.01, 1]"),
    (["scan", "kr16_cell_pillar_scan", "--segment-time-limit", "inf"], "is not a finite number in (0, 86400]"),
    (["roadmap", "info", "x.npz", "--time-limit", "nan"], "'nan' is not a finite number in (0, 86400]"),
    (["analyse", "kr16_cell_pillar", "--samples", "100000000000"], "is not in [1, 10,000,000]"),
])
def test_bad_numbers_are_usage_errors(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == EXIT_ERROR and message in capsys.readouterr().err


def test_an_unwritable_output_is_one_line(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    code = main(["bench", "kr16_cell_pillar", "--runs", "1", "--time-limit", "0.5", "--workers", "1",
                 "--output", str(blocker / "results"), "--json"])
    err = capsys.readouterr().err
    assert code == EXIT_ERROR and err.startswith("error: ") and "Traceback" not in err


@pytest.mark.parametrize("option, message", [
    ("goal_bias=2", "option 'goal_bias' is a probability in [0, 1], got 2"),
    ("bidirectional=yes", "option 'bidirectional': 'yes' is not a boolean"),
    ("step_size=nan", "option 'step_size': 'nan' is not a number"),
    ("step_size=1e999", "option 'step_size' must be a finite number"),
])
def test_planner_options_are_read_strictly(option, message, capsys):
    assert main(["plan", "kr16_cell_pillar", "--planner", "rdt-classic", "--option", option]) == EXIT_ERROR
    assert message in capsys.readouterr().err


def test_a_scan_trajectory_far_away_in_a_scene_file_is_an_error(tmp_path, capsys):
    import yaml

    from workbench.scenes.files import load_scene

    data = load_scene("kr16_cell_pillar_scan").model_dump(mode="json", exclude_none=True)
    data["extensions"]["scan_trajectory"]["lines"][0]["from"] = [1e300, 0.0, 0.5]
    path = tmp_path / "far_scan.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["scan", str(path)]) == EXIT_ERROR
    assert "lines[0].from" in capsys.readouterr().err
