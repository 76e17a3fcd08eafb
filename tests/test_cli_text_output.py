"""The text output gives the reason ``--json`` gives: every status, message, reason, fate,
warning, note and finding in a command's JSON is also in what it prints without ``--json``
(stdout or stderr), with the same exit code."""

from __future__ import annotations

import json

import pytest

from workbench.cli import main

REASON_KEYS = {"status", "message", "reason", "fate", "warning", "notes", "findings"}


def reasons(data, key: str | None = None) -> set[str]:
    """The strings under :data:`REASON_KEYS` anywhere in ``data``."""
    if isinstance(data, dict):
        return {text for k, v in data.items() for text in reasons(v, k)}
    if isinstance(data, list):
        return {text for item in data for text in reasons(item, key)}
    return {data} if isinstance(data, str) and key in REASON_KEYS else set()


def json_and_text(argv: list[str], capsys) -> tuple[set[str], str]:
    code = main([*argv, "--json"])
    data = json.loads(capsys.readouterr().out)
    assert main(argv) == code
    captured = capsys.readouterr()
    return reasons(data), captured.out + captured.err


@pytest.mark.parametrize("argv, expected", [
    (["plan", "justin_workshop", "--task", "1_deep_box", "--time-limit", "0.05"], {"timeout", "time limit 0.05 s"}),
    (["plan", "justin_grasp_two_screwdrivers", "--planner", "rdtprm", "--option", "mode=connect-break"],
     {"success", "reached", "dropped", "in collision"}),
    (["plan", "justin_workshop", "--task", "4_shelf_box"], {"success"}),
    (["bench", "justin_workshop", "--runs", "2", "--time-limit", "0.05", "--workers", "1"], {"timeout"}),
    (["analyse", "justin_wall_0.5", "--samples", "1000", "--roadmap-samples", "100"], set()),
    (["bench", "presets", "--runs", "1", "--time-limit", "0.2"], set()),
    (["bench", "sensing"], set()),
], ids=lambda value: " ".join(value) if isinstance(value, list) else None)
def test_the_text_says_what_the_json_says(argv, expected, capsys):
    found, text = json_and_text(argv, capsys)
    assert expected <= found                       # the case shows what it is meant to show
    assert sorted(r for r in found if r not in text) == []


def test_a_disconnected_roadmap_and_a_query_it_cannot_answer_say_why(tmp_path, capsys):
    roadmap = str(tmp_path / "small.npz")
    found, text = json_and_text(["roadmap", "build", "justin_workshop", "--samples", "300", "--output", roadmap],
                                capsys)
    assert any(r.startswith("warning: the roadmap is disconnected") for r in found)
    assert sorted(r for r in found if r not in text) == []
    found, text = json_and_text(["roadmap", "query", "justin_workshop", roadmap], capsys)
    assert {"no_path_in_roadmap", "start and goal are in different components of the roadmap"} <= found
    assert sorted(r for r in found if r not in text) == []


def test_a_scan_says_why_each_pose_was_skipped(capsys):
    """A join that succeeded is not listed (exit code 0 says every join did); every other
    status, and each skipped pose's reason, is."""
    found, text = json_and_text(["scan", "kr16_cell_pillar_scan"], capsys)
    assert "in collision" in found
    assert sorted(r for r in found - {"success"} if r not in text) == []
