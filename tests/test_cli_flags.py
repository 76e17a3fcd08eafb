"""No option is silently ignored: a flag the command, its action or its benchmark target does
not use is refused by name (exit code 1, nothing done), and every flag in the tables exists."""

from __future__ import annotations

import argparse

import pytest

from workbench.cli import ACTION_FLAGS, EXIT_ERROR, FLAG_RULES, build_parser, given_flags, main, refuse_unused_flags


def subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


@pytest.mark.parametrize("argv, message", [
    # the case was 'bench subdivided --output X', which wrote nothing and exited 0: it now
    # writes (tests/studies/test_commands.py); what the study targets cannot use is refused
    (["bench", "subdivided", "--workers", "2"],
     "bench subdivided does not use --workers (it uses --planner, --runs, --time-limit, --output, --seed)"),
    (["bench", "grasp", "--seed", "0", "--workers", "2", "--compare-ompl"],
     "bench grasp does not use --workers, --compare-ompl"),
    (["bench", "presets", "--backend", "ray"], "bench presets does not use --backend"),
    (["bench", "checker", "--runs", "3"], "bench checker does not use --runs"),
    (["bench", "world", "--repeats", "3"], "bench world does not use --repeats"),
    (["bench", "sensing", "--planner", "rdt-connect"], "bench sensing does not use --planner"),
    (["bench", "explore", "--time-limit", "1"], "bench explore does not use --time-limit"),
    (["bench", "mbm", "--runs", "3"], "bench mbm does not use --runs"),
    (["bench", "kr16_cell_pillar", "--problems", "3"], "bench SCENE... does not use --problems"),
    (["bench", "viewpoints", "--planner", "rdt-connect"], "bench viewpoints does not use --planner"),
    (["bench", "startup", "--address", "auto"], "bench startup does not use --address"),
    (["bench", "gui-proxy", "--seed", "3"], "bench gui-proxy does not use --seed"),
    (["bench", "trajectory", "--workers", "1"], "bench trajectory does not use --workers"),
    (["bench", "load", "--compare-ompl"], "bench load does not use --compare-ompl"),
    (["bench", "kr16_cell_pillar", "--users", "3", "--configurations", "10"],
     "bench SCENE... does not use --users, --configurations"),
    (["roadmap", "info", "x.npz", "--samples", "5"], "roadmap info does not use --samples (it uses no flags)"),
    (["roadmap", "query", "justin_workshop", "x.npz", "--group", "arms"], "roadmap query does not use --group"),
    (["roadmap", "build", "justin_workshop", "extra.npz"], "roadmap build does not use a second file (extra.npz)"),
    (["plan", "kr16_cell_pillar", "--graph"], "--graph: only with --json"),
    (["plan", "kr16_cell_pillar", "--no-via"], "--no-via: only with --task"),
    (["analyse", "kr16_cell_pillar", "--roadmap-samples", "0", "--time-limit", "3"],
     "--time-limit: only with --roadmap-samples above 0"),
    (["explore", "kr16_explore_narrow", "--method", "M0", "--limit", "50"], "--limit: only with --method M1, M2 or M3"),
    (["explore", "kr16_explore_narrow", "--score", "mpv", "--density", "5"], "--density: only with --score mer"),
    (["users", "list", "--role", "admin"], "--role: only with users add and users role"),
    (["serve", "--address", "auto"], "--address: only with --backend ray"),
])
def test_an_unused_flag_is_refused_by_name(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == EXIT_ERROR
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err
    assert list(tmp_path.iterdir()) == []          # refused before anything ran or was written


def test_several_refusals_are_given_at_once(capsys):
    assert main(["explore", "kr16_explore_narrow", "--limit", "5", "--score", "mpv", "--density", "3"]) == EXIT_ERROR
    err = capsys.readouterr().err
    assert "--limit: only with" in err and "--density: only with" in err


def test_given_flags_tells_a_default_value_from_a_given_one():
    assert given_flags(["bench", "grasp"]) == {}
    assert given_flags(["bench", "grasp", "--seed", "0"]) == {"seed": "--seed"}    # the default, typed
    assert given_flags(["bench", "grasp", "--time", "1", "--planner", "a"]) == {"time_limit": "--time-limit",
                                                                              "planner": "--planner"}
    assert given_flags(["plan", "x", "--unidirectional"]) == {"bidirectional": "--unidirectional"}


@pytest.mark.parametrize("argv", [
    ["bench", "grasp", "--runs", "1", "--time-limit", "2", "--json"],
    ["bench", "kr16_cell_pillar", "--planner", "rdt-connect", "--runs", "1", "--workers", "1", "--seed", "3",
     "--output", "x", "--compare-ompl", "--backend", "ray", "--address", "auto"],
    ["bench", "load", "--runs", "10", "--users", "2", "--backend", "ray", "--workers", "1"],
    ["bench", "checker", "--configurations", "10", "--repeats", "1", "--seed", "1"],
    ["roadmap", "query", "justin_workshop", "x.npz", "--task", "4_shelf_box", "--revalidate", "--seed", "1"],
    ["plan", "justin_workshop", "--task", "4_shelf_box", "--no-via", "--graph", "--json"],
    ["explore", "kr16_explore_narrow", "--method", "M1", "--limit", "50", "--density", "5"],
    ["users", "role", "alice", "--role", "admin"],
])
def test_a_used_flag_passes(argv):
    refuse_unused_flags(build_parser().parse_args(argv), given_flags(argv))


def test_the_tables_name_flags_the_commands_have():
    parsers = subparsers()
    for command, actions in ACTION_FLAGS.items():
        dests = {a.dest for a in parsers[command]._actions if a.option_strings}
        for action, used in actions.items():
            assert set(used) <= dests, (command, action)
        # a flag no action or target uses would be refused everywhere: it should not exist
        assert dests - {"help", "json"} <= {dest for used in actions.values() for dest in used}, command
    for command, rules in FLAG_RULES.items():
        dests = {a.dest for a in parsers[command]._actions if a.option_strings}
        assert {dest for dest, _, _ in rules} <= dests, command


def test_every_bench_target_has_an_entry():
    """A new benchmark target gets its row: the exploration and study targets are listed."""
    from workbench.cli import STUDY_TARGETS
    from workbench.exploration.commands import BENCH_TARGETS

    named = {"checker", "world", "panda", "load", "startup", "gui-proxy", "trajectory", "mbm", *BENCH_TARGETS, *STUDY_TARGETS}
    assert sorted(named - set(ACTION_FLAGS["bench"])) == []
