"""The exploration commands of the ``workbench`` CLI."""

import json

from workbench.cli import main


def test_explore_command_prints_json_and_writes_the_map(capsys, tmp_path):
    path = tmp_path / "map.npz"
    code = main(["explore", "kr16_explore_open", "--iterations", "1", "--candidates", "8", "--visits", "2",
                 "--seed", "1", "--json", "--map", str(path)])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["iteration"] for r in data["iterations"]] == [0, 1] and data["options"]["method"] == "M0"
    assert path.stat().st_size > 0


def test_scan_and_explore_name_what_a_scene_lacks(capsys):
    assert main(["scan", "kr16_explore_open"]) == 1
    assert "no scan trajectory" in capsys.readouterr().err
    assert main(["explore", "kr16_cell_empty", "--iterations", "1"]) == 1
    assert "exploration" in capsys.readouterr().err
