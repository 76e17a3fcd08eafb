"""Long CLI work says how far it is on stderr while it runs, and its tables print counts with
thousands separators and one time unit."""

from __future__ import annotations

import json
import re

import yaml

from workbench.cli import build_parser, main
from workbench.exploration.bench import format_rows
from workbench.scenes.files import load_scene


def test_analyse_prints_each_part_and_a_progress_bar_for_the_sampling(capsys):
    assert main(["analyse", "kr16_cell_pillar", "--samples", "3000", "--roadmap-samples", "50"]) == 0
    captured = capsys.readouterr()
    assert "free ratio" in captured.err and "connectivity roadmap" in captured.err
    parts = captured.out.split("\n\n")
    assert len(parts) == 3 and "diagonal" in parts[0].lower() and "free" in parts[1].lower()
    assert "/3,000; 95% CI" in parts[1]                   # counts with separators


def test_analyse_json_stays_clean(capsys):
    assert main(["analyse", "kr16_cell_pillar", "--samples", "500", "--roadmap-samples", "0", "--json"]) == 0
    captured = capsys.readouterr()
    assert len(json.loads(captured.out)["reports"]) == 2 and "free ratio" not in captured.err


def test_scan_reports_each_pose_as_it_goes(tmp_path, capsys):
    data = load_scene("kr16_cell_empty").model_dump(mode="json", exclude_none=True)
    data["extensions"]["scan_trajectory"] = {"polyline": [[1.2, 0.5, 1.4], [1.2, -0.5, 1.4]], "spacing": 0.25}
    path = tmp_path / "short_scan.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["scan", str(path)]) == 0
    captured = capsys.readouterr()
    assert "scan of kr16_cell_empty" in captured.err and "pose 5: reachable, 5 reached" in captured.err
    assert "5/5" in captured.err
    assert re.search(r"\b\d{1,3}(,\d{3})+ unknown voxels", captured.out)      # 61,367, not 61367


def test_explore_reports_each_iteration_as_it_goes(capsys):
    assert main(["explore", "kr16_explore_open", "--iterations", "2", "--candidates", "8", "--visits", "2"]) == 0
    err = capsys.readouterr().err
    assert "iteration 1: " in err and "iteration 2: " in err and "% of C known" in err


def test_bench_help_lists_every_target():
    bench = build_parser()._subparsers._group_actions[0].choices["bench"]
    text = " ".join(bench.format_help().split())
    for target in ("checker", "world", "panda", "load", "startup", "gui-proxy", "trajectory", "'scan'",
                   "'scan:plan-all'", "'viewpoints'", "'explore'", "'sensing'", "presets", "subdivided", "grasp",
                   "roadmap"):
        assert target in text, target


def test_bench_viewpoints_honours_seed_and_output_and_reports_progress(tmp_path, capsys):
    stem = tmp_path / "viewpoints"
    argv = ["bench", "viewpoints", "kr16_explore_open", "--runs", "1", "--time-limit", "0.2", "--seed", "3"]
    assert main([*argv, "--output", str(stem)]) == 0
    captured = capsys.readouterr()
    assert "bench viewpoints: kr16_explore_open" in captured.err
    written = json.loads((tmp_path / "viewpoints.json").read_text())
    assert written["seed"] == 3 and len(written["rows"]) == 10
    assert (tmp_path / "viewpoints.csv").read_text().count("\n") == 11
    assert "time_median_ms" in captured.out and "time_median_s" not in captured.out


def test_exploration_tables_print_counts_with_separators_and_times_in_ms():
    text = format_rows([{"scene": "a", "checks_median": 10820.0, "samples_median": 163776, "time_median_s": 1.5,
                         "sense_ms": 2.345}])
    header, row = text.splitlines()
    assert "10,820" in row and "163,776" in row and "1,500.0" in row and "2.35" in row and "e+" not in row
    assert header.split() == ["scene", "checks_median", "samples_median", "time_median_ms", "sense_ms"]
