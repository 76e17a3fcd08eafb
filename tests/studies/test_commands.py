"""``workbench study NAME``: every experiment of the study with tiny limits; the table's
shape, the study's column, and the findings computed from the rows."""

from __future__ import annotations

import json

import pytest

from workbench.cli import main
from workbench.studies import commands, findings

EXIT_ERROR = 1

# name: (tiny options, rows expected)
TINY = {
    "diagonals": (["--samples", "300"], 5),
    "free-abstract": (["--samples", "300"], 10),
    "free-workshop": (["--samples", "300"], 5),
    "abstract": (["--runs", "1", "--time-limit", "0.2", "--planner", "rdt-connect"], 25),
    "tasks": (["--runs", "1", "--time-limit", "0.3"], 5),
    "task3-kinematics": (["--runs", "1", "--time-limit", "0.3"], 5),
    "second-box": (["--runs", "1", "--time-limit", "0.5"], 4),
    "presets": (["--runs", "1", "--time-limit", "0.3"], 10),
    "subdivided": (["--runs", "1", "--time-limit", "0.5"], 5),
    "grasp": (["--runs", "1", "--time-limit", "0.5"], 5),
    "roadmap": (["--runs", "1", "--time-limit", "0.5", "--samples", "60"], 3),
    "scan": (["--runs", "1", "--time-limit", "0.3", "--planner", "rdt-classic", "--scene", "kr16_cell_block"], 1),
    "viewpoints": (["--runs", "1", "--time-limit", "0.3", "--scene", "kr16_explore_open"], 10),
    "explore": (["--runs", "1", "--scene", "kr16_explore_narrow"], 4),
}


def test_every_experiment_has_tiny_limits_here():
    assert set(TINY) == set(findings.EXPERIMENTS)


@pytest.mark.parametrize("name", list(TINY))
def test_study_command_prints_the_table_with_the_study_column_and_the_findings(name, tmp_path, capsys):
    options, expected_rows = TINY[name]
    experiment = findings.EXPERIMENTS[name]
    stem = tmp_path / name
    assert main(["study", name, *options, "--output", str(stem)]) == 0
    out = capsys.readouterr().out.splitlines()
    title, header = out[0], out[1]
    assert title.startswith(f"{experiment.source}: ")
    assert experiment.study_column.header in header and all(c.header in header for c in experiment.columns)
    table = out[3:3 + expected_rows]
    assert len(table) == expected_rows and not out[3 + expected_rows].startswith(" " * 5 + "-")
    verdicts = [line for line in out if line.startswith(("finding holds: ", "finding does NOT hold: "))]
    assert len(verdicts) == len(experiment.findings)
    assert out[-1] == f"wrote {stem}.json, {stem}.csv"

    data = json.loads((tmp_path / f"{name}.json").read_text())
    assert len(data["rows"]) == expected_rows and all("study" in row for row in data["rows"])
    for finding, verdict in zip(data["findings"], verdicts):
        assert isinstance(finding["holds"], bool) and finding["figures"]
        assert verdict.startswith("finding holds" if finding["holds"] else "finding does NOT hold")
    csv_lines = (tmp_path / f"{name}.csv").read_text().splitlines()
    assert len(csv_lines) == expected_rows + 1 and "study" in csv_lines[0].split(",")


def _rows(means: dict[str, float]) -> list[dict]:
    return [{"variant": label, "divided": label != "undivided", "mean_s": mean} for label, mean in means.items()]


def test_a_finding_is_computed_from_the_rows():
    experiment = findings.EXPERIMENTS["subdivided"]
    holds = commands.evaluate(experiment, _rows({"undivided": 2.0, "divided a": 0.5, "divided b": 0.1}), {})
    fails = commands.evaluate(experiment, _rows({"undivided": 0.2, "divided a": 0.5, "divided b": 0.1}), {})
    assert [f["holds"] for f in holds["findings"]] == [True, True]
    assert [f["holds"] for f in fails["findings"]] == [False, True]
    assert fails["findings"][0]["figures"] == "false: divided a 500.0 ms < undivided 200.0 ms (1 of 2 comparisons fail)"
    text = commands.format_result(experiment, {**fails, "rows": [
        {**row, "runs": 1, "successes": 1, "median_s": 0.1, "min_s": 0.1, "max_s": 0.1, "std_s": 0.0,
         "planner_mean_s": 0.1, "checks_mean": 10_820.0} for row in fails["rows"]]})
    assert "finding does NOT hold: divided is faster than undivided: false: divided a 500.0 ms" in text
    assert "10,820" in text and "~33,000" in text


def test_the_study_list_prepares_nothing():
    from workbench.cli import build_parser

    parser = build_parser()
    assert parser.parse_args(["study", "list"]).prepares is None
    assert parser.parse_args(["study", "grasp"]).prepares == "all"


def test_the_study_list_names_every_experiment(capsys):
    assert main(["study", "list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [e["name"] for e in listed["experiments"]] == list(findings.EXPERIMENTS)
    assert "sensing" in listed["not_in_the_study"]


@pytest.mark.parametrize(("argv", "message"), [
    (["study", "diagonals", "--runs", "2"], "study diagonals does not use --runs (it takes --samples, --seed)"),
    (["study", "subdivided", "--samples", "10"], "study subdivided does not use --samples"),
    (["study", "grasp", "--planner", "rdt-connect"], "study grasp does not use --planner"),
    (["study", "tasks", "--planner", "rdt-connect", "--planner", "rdt-classic"], "takes one --planner, not 2"),
    (["study", "presets", "--planner", "prm"], "--planner 'prm': the study's experiments take a tree planner"),
    (["study", "list", "--runs", "2"], "study list does not use --runs"),
    (["bench", "subdivided", "--workers", "2"], "bench subdivided does not use --workers"),
    (["bench", "grasp", "--planner", "rdt-connect"], "bench grasp does not use --planner"),
    (["bench", "roadmap", "--compare-ompl"], "bench roadmap does not use --compare-ompl"),
    (["bench", "presets", "justin_empty"], "bench presets does not use the scenes justin_empty"),
    (["bench", "viewpoints", "--planner", "rdt-connect"], "bench viewpoints does not use --planner"),
    (["bench", "sensing", "--workers", "2"], "bench sensing does not use --workers"),
    (["bench", "explore", "--time-limit", "1"], "bench explore does not use --time-limit"),
    (["study", "scan", "--scene", "kr16_explore_open"], "scene kr16_explore_open has no scan trajectory"),
    (["study", "grasp", "--scene", "justin_empty"], "study grasp does not use --scene"),
])
def test_an_option_an_experiment_cannot_use_is_refused_by_name(argv, message, capsys):
    assert main(argv) == EXIT_ERROR
    assert message in capsys.readouterr().err


def test_bench_subdivided_honours_output_and_seed(tmp_path, capsys):
    stem = tmp_path / "subdivided"
    assert main(["bench", "subdivided", "--runs", "1", "--time-limit", "0.5", "--seed", "7",
                 "--output", str(stem)]) == 0
    captured = capsys.readouterr()
    assert "finding holds: divided is faster" in captured.out or "finding does NOT hold: divided" in captured.out
    data = json.loads((tmp_path / "subdivided.json").read_text())
    assert data["options"]["seed"] == 7 and len(data["rows"]) == 5
    assert "bench subdivided" in captured.err           # the progress bar on stderr
