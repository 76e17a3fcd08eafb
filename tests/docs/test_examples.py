"""Every example is a test: each ``workbench`` command shown in the README and in docs/*.md
(fenced blocks and inline code) runs here, through :func:`workbench.cli.main` in a temporary
directory, and does what the text beside it says.

The commands are read from the markdown, so a new example is tested without editing this
file. What a test run changes is stated in one place, :data:`REDUCED` (smaller limits, one
scene for benchmarks of several, so the suite stays fast; the reason is given per command).
Examples a test runs alike run once. Commands that cannot run in a test are listed with their
reason in :data:`NOT_RUN` and are still parsed; one naming a Ray cluster must say that there
is none (:data:`CLUSTER`). What an example's text claims beyond "exit code 0, the files it
names exist and parse, ``--json`` prints JSON" is in :data:`CLAIMS`; input files come from
:data:`FIXTURES` or from the example of the same document that writes them.

Kinds of command text: an *example* names concrete values and runs; a *synopsis* shows
placeholders (``SCENE``, ``[--flag]``, ``a|b``, ``...``) and has every flag it names checked
against the parser; a *mention* names a command or a flag of it in prose (``workbench
plan``, ``workbench plan --no-via``) and is checked the same way."""

from __future__ import annotations

import contextlib
import csv
import functools
import io
import json
import re
import shlex
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import yaml
from markdown_it import MarkdownIt

from workbench.cli import bench_target, build_parser, main
from workbench.paths import REPO_ROOT

DOCUMENTS = [REPO_ROOT / "README.md", *sorted((REPO_ROOT / "docs").glob("*.md"))]

PLACEHOLDER = re.compile(r"\[|\]|\||\.\.\.|…|^[A-Z][A-Z_]*(\.\w+)?$|^--[\w-]+/--")
"""A token of a synopsis: an optional part, alternatives, a repetition, an upper-case name
(``SCENE``, ``FILE``, ``REQ.yaml``, ``N``) or flags written ``--a/--b``."""

OUTPUT_FLAGS = ("--output", "-o", "--trajectory", "--map")
"""Flags naming a file (or, for benchmarks, a file stem) the command writes."""


@dataclass(frozen=True)
class Example:
    """A ``workbench`` command as the documentation shows it."""

    text: str                           # the command, continuation lines joined
    places: tuple[str, ...]             # where it is shown, "README.md:12"
    note: str = ""                      # the comment beside it or the output shown below it

    @property
    def argv(self) -> list[str]:
        return shlex.split(self.text, comments=True)[1:]

    @property
    def document(self) -> str:
        return self.places[0].split(":")[0]

    @property
    def kind(self) -> str:
        """``example``, ``synopsis`` or ``mention`` (see the module's docstring)."""
        if any(PLACEHOLDER.search(token) for token in self.argv):
            return "synopsis"
        if not parses(tuple(self.argv)) and not [t for t in self.argv[1:] if not t.startswith("-")]:
            return "mention"
        return "example"


@functools.cache
def parses(argv: tuple[str, ...]) -> bool:
    try:
        with contextlib.redirect_stderr(io.StringIO()):     # argparse's usage message
            build_parser().parse_args(argv)
    except SystemExit:
        return False
    return True


def _fence_commands(content: str, first_line: int) -> list[tuple[str, int, str]]:
    """(command, line, note) of each line of a fenced block that starts with ``workbench``;
    the note is its comment and the comment lines right below it."""
    lines = content.splitlines()
    found, index = [], 0
    while index < len(lines):
        line, number = lines[index], first_line + index
        while line.rstrip().endswith("\\") and index + 1 < len(lines):
            index += 1
            line = line.rstrip()[:-1] + " " + lines[index].strip()
        index += 1
        if not line.startswith("workbench "):
            continue
        command, _, comment = line.partition(" #")
        notes = [comment.strip()]
        while index < len(lines) and lines[index].lstrip().startswith("#"):
            notes.append(lines[index].lstrip("# ").strip())
            index += 1
        found.append((" ".join(command.split()), number, " ".join(n for n in notes if n)))
    return found


def collect_examples() -> list[Example]:
    """Every ``workbench`` command of the documents, once per text (with all its places)."""
    markdown = MarkdownIt()
    by_text: dict[str, tuple[list[str], list[str]]] = {}
    for path in DOCUMENTS:
        name = str(path.relative_to(REPO_ROOT))
        for token in markdown.parse(path.read_text(encoding="utf-8")):
            found = []
            if token.type == "fence":
                found = _fence_commands(token.content, token.map[0] + 2)
            elif token.type == "inline":
                found = [(" ".join(child.content.split()), token.map[0] + 1, "") for child in token.children
                         if child.type == "code_inline" and child.content.startswith("workbench ")]
            for text, line, note in found:
                places, notes = by_text.setdefault(text, ([], []))
                places.append(f"{name}:{line}")
                if note:
                    notes.append(note)
    return [Example(text, tuple(places), " / ".join(notes)) for text, (places, notes) in by_text.items()]


EXAMPLES = collect_examples()


def target_of(argv: list[str]) -> str:
    """The command and what it acts on, as :data:`REDUCED` and :data:`NOT_RUN` name it:
    ``plan``, ``roadmap build``, ``bench checker``, ``bench scenes`` (any scene names),
    ``bench panda``, ``bench grasp``..."""
    if argv[0] == "roadmap":
        return f"roadmap {argv[1]}"
    if argv[0] == "bench":
        return f"bench {bench_target(argv[1:2])}"
    if argv[0] == "study" and len(argv) > 1:
        return f"study {argv[1]}"
    return argv[0]


# The most each example may ask for in a test run, and why: a flag the example gives with a
# larger value, or leaves out, is added with this value (argparse keeps a flag's last value);
# a smaller value the example gives stays. A word without dashes is a scene a benchmark of
# named scenes measures when the example names none. Nothing else about an example changes.
STUDY_RUN = ["--runs", "1", "--time-limit", "2"]


def _study_reduced() -> dict[str, tuple[list[str], str]]:
    """``workbench study NAME``: one run, a 2 s limit, 2,000 samples, one scene, of what each
    experiment takes (an option it does not take would be refused)."""
    from workbench.studies.findings import EXPERIMENTS

    limits = {"runs": ["--runs", "1"], "time_limit": ["--time-limit", "2"], "samples": ["--samples", "2000"]}
    why = "the study's run counts and sample sizes take minutes; one short run (2,000 samples) shows the table"
    reduced = {}
    for experiment in EXPERIMENTS.values():
        flags = [token for option in experiment.options if option in limits for token in limits[option]]
        if "scenes" in experiment.options:
            flags += ["--scene", "kr16_explore_open" if experiment.name != "scan" else "kr16_cell_empty"]
        reduced[f"study {experiment.name}"] = (flags, why)
    return reduced


REDUCED: dict[str, tuple[list[str], str]] = {
    "analyse": (["--samples", "2000", "--roadmap-samples", "200"],
                "100,000 samples and a 1,000-sample roadmap take most of a minute; fewer give the same reports"),
    "explore": (["--iterations", "1", "--candidates", "20"],
                "each iteration samples 200 candidates and scans; one iteration of 20 shows the table"),
    "bench scenes": (["--runs", "1", "--workers", "1", "--time-limit", "1"],
                     "20-40 runs on all cores measure speed; one run each checks the table, files and OMPL"),
    "bench panda": (["--runs", "1", "--workers", "1", "--time-limit", "0.3"],
                    "20 generated scenes with a 1 s limit each, and plain fcl is slow; 0.3 s shows every row"),
    "bench checker": (["--configurations", "200", "--repeats", "1"],
                      "7 repeats of 1,000-configuration batches; the agreement check runs at any size"),
    "bench trajectory": (["--runs", "1", "kr16_cell_block"],
                         "20 timings per case, then 16 scenes at 1 kHz against plain fcl; 1 timing, 1 scene"),
    "bench gui-proxy": (["--runs", "20"], "200 growth updates through the proxy; 20 compare the two ports"),
    "bench load": (["--runs", "20", "--time-limit", "0.2"], "200 plan jobs; 20 show the report, no errors"),
    "bench subdivided": (STUDY_RUN, "the study's 10-20 runs of up to 5-10 s each; one short run per row"),
    "bench grasp": (STUDY_RUN, "as bench subdivided"),
    "bench mbm": (["--problems", "1", "--time-limit", "0.5"],
                  "25 problems of each of four scenarios; one each shows every planner's row and the re-check"),
    "bench sensing": (["--runs", "5"], "50 map updates per sensor model; 5 show the table"),
    "bench scan": (["--runs", "1", "kr16_cell_empty"], "20 scans of three scenes; one scan of one scene"),
    "bench scan:plan-all": (["--runs", "1", "kr16_cell_empty"], "as bench scan"),
}
REDUCED.update(_study_reduced())

# Commands that do not run here, with the reason: (target, tokens the command contains) ->
# why. They are parsed (every flag exists and takes the value shown); what can run of them
# runs elsewhere, as named.
NOT_RUN: dict[tuple[str, tuple[str, ...]], str] = {
    ("serve", ()): "serves until stopped; tests/server/ and tests/gui/ start real servers and use them",
    ("bench startup", ()): "compiles every kernel cold, in fresh processes with empty caches (minutes of CPU on "
                           "two cores); tests/test_first_contact.py runs the same cold starts",
    ("bench load", ("--backend", "ray")): "a local Ray instance with its actors, then 200 jobs: five minutes on "
                                          "two cores; tests/bench/test_load.py runs it with users on Ray, 24 jobs",
}
CLUSTER = "--address"
"""``--address auto|HOST:6379|ray://...`` names a running Ray cluster, which a test machine has
not: such an example runs as written and must say so (exit code 1, the missing Ray instance
named); tests/bench/test_ray_backend.py runs the same runs on a local Ray instance."""


def not_run_reason(argv: list[str]) -> str | None:
    for (target, tokens), reason in NOT_RUN.items():
        if target_of(argv) == target and any(argv[i:i + len(tokens)] == list(tokens) for i in range(len(argv))):
            return reason
    return None


# Input files an example names, and where a test run takes them from.
FIXTURES = {"planning_scene.yaml": REPO_ROOT / "tests" / "scenes" / "moveit" / "shelf.yaml"}


@dataclass(frozen=True)
class Claim:
    """What an example's text says beyond exit code 0, files that parse and JSON output."""

    says: tuple[str, ...] = ()          # regular expressions its printed output matches
    exit_code: int = 0
    quiet: bool = False                 # prints no warning
    check: str = ""                     # a name in CHECKS: a further check of the output files


CLAIMS: dict[str, Claim] = {
    "workbench plan kr16_cell_pillar": Claim(says=(r"rdt-connect: success in [\d.]+ ms, path length",)),
    "workbench plan lwr_boxes --planner prm-visibility --json": Claim(says=(r'"status": "success"',
                                                                            r'"planner": "prm-visibility"')),
    "workbench plan justin_workshop --task 4_shelf_box --time-limit 10": Claim(
        says=(r"success", r"via_\w+|approach|segment|joints")),
    "workbench plan kr16_cell_block --trajectory out.json --max-velocity-scaling 0.5 --max-acceleration-scaling 0.5":
        Claim(says=(r"rdt-connect: success in [\d.]+ ms, path length [\d.]+ units over \d+ waypoints",
                    r"trajectory: [\d.]+ s \(toppra, .*samples at 100 Hz -> out\.json \(json\)")),
    "workbench plan kr16_cell_pillar --trajectory out.yaml --jerk-limited": Claim(
        says=(r"trajectory: .*ruckig.* -> out\.yaml \(moveit\)",), check="moveit trajectory"),
    "workbench plan kr16_cell_pillar --trajectory out.csv --sample-rate 250": Claim(
        says=(r"samples at 250 Hz -> out\.csv \(csv\)",)),
    "workbench plan justin_workshop --task 4_shelf_box --trajectory out.yaml --trajectory-format ros2": Claim(
        says=(r"-> out\.yaml \(ros2\)",), check="ros2 trajectory"),
    "workbench analyse justin_wall_0.5 --group no_hands": Claim(
        says=(r"(?i)diagonal", r"(?i)free", r"95", r"(?i)component")),
    "workbench bench kr16_cell_pillar lwr_boxes --planner rdt-connect --planner prm-visibility --runs 20 "
    "--output results/pillar": Claim(says=(r"kr16_cell_pillar", r"lwr_boxes", r"prm-visibility",
                                           r"wrote results/pillar\.json, results/pillar\.csv"),
                                     check="bench files"),
    "workbench bench kr16_cell_pillar --compare-ompl": Claim(says=(r"OMPL comparison", r"ompl:RRTConnect",
                                                                   r"ompl:PRM")),
    "workbench bench panda --ompl-plain-fcl": Claim(says=(r"(?i)plain", r"RRTConnect")),
    "workbench bench checker": Claim(says=(r"kr16", r"lwr", r"\bok\b")),
    "workbench bench gui-proxy": Claim(says=(r"(?i)gui",)),
    "workbench prepare": Claim(says=(r"kinematics", r"compiled|loaded|already prepared")),
    "workbench bench trajectory": Claim(says=(r"(?i)toppra", r"(?i)ruckig")),
    "workbench bench load": Claim(says=(r"(?i)errors?\W+0|0 errors",)),
    "workbench plan justin_grasp_two_screwdrivers --planner rdtprm --option mode=connect-break": Claim(
        says=(r"rdtprm: success", r"goal +\d+: reached")),
    "workbench plan justin_workshop --task 4_shelf_box --no-via": Claim(says=(r": success in",)),
    "workbench roadmap build justin_workshop --group no_hands_left_arm --samples 1000 --output shelf.npz": Claim(
        says=(r"wrote shelf\.npz: \d+ vertices, \d+ edges, 1 component,",), quiet=True, check="roadmap file"),
    "workbench roadmap query justin_workshop shelf.npz --task 4_shelf_box": Claim(
        says=(r"\(stored roadmap\): success in",)),
    "workbench scan kr16_cell_pillar_scan": Claim(says=(r"\d+ of \d+ poses reached", r"joins .*planned",
                                                         r"map: [\d,]+ free")),
    "workbench explore kr16_explore_narrow --method M0 --iterations 5 --seed 0": Claim(
        says=(r"M0 with MER", r"known C")),
    "workbench import moveit planning_scene.yaml -o my_scene.yaml": Claim(
        says=(r"my_scene\.yaml: \d+ obstacles",), check="scene file"),
    "workbench users add alice --role planner": Claim(says=(r"token of alice .*: \S{16,}",)),
    "workbench bench grasp": Claim(says=(r"connect-break, two screwdrivers",)),
    "workbench bench scan": Claim(says=(r"scene +planner +runs +complete +poses +skipped",)),
    "workbench info justin": Claim(says=(r"justin: 43 planned joints", r"group no_hands")),
    "workbench schema scene": Claim(says=(r'"properties"',)),
    "workbench bench subdivided --workers 2": Claim(
        says=(r"error: bench subdivided does not use --workers \(it uses --planner, --runs, --time-limit, --output,",),
        exit_code=1),
    "workbench study diagonals --runs 5": Claim(
        says=(r"error: study diagonals does not use --runs \(it takes --samples, --seed\)",), exit_code=1),
}


def _read(path: Path):
    """The file parsed by its suffix; an error if it does not parse."""
    if path.suffix == ".json":
        return json.loads(path.read_text())
    if path.suffix in (".yaml", ".yml"):
        return yaml.safe_load(path.read_text())
    if path.suffix == ".csv":
        return list(csv.reader(io.StringIO(path.read_text())))
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as data:
            return {key: data[key] for key in data.files}
    return path.read_text()


def _check_moveit_trajectory(folder: Path) -> None:
    points = _read(folder / "out.yaml")["joint_trajectory"]["points"]
    assert len(points) > 2 and points[-1]["time_from_start"]


def _check_ros2_trajectory(folder: Path) -> None:
    data = _read(folder / "out.yaml")
    assert data["joint_names"] and len(data["points"]) > 2


def _check_bench_files(folder: Path) -> None:
    report = _read(folder / "results" / "pillar.json")
    assert {row["scene"] for row in report["summaries"]} >= {"kr16_cell_pillar", "lwr_boxes"}
    assert len(_read(folder / "results" / "pillar.csv")) > 1
    assert list(folder.glob("results/pillar*.log"))


def _check_roadmap_file(folder: Path) -> None:
    from workbench.tasks.roadmaps import read_roadmap

    assert read_roadmap(folder / "shelf.npz").info()["components"] == 1


def _check_scene_file(folder: Path) -> None:
    from workbench.scenes.files import load_scene

    assert load_scene(folder / "my_scene.yaml").obstacles


CHECKS = {"moveit trajectory": _check_moveit_trajectory, "ros2 trajectory": _check_ros2_trajectory,
          "bench files": _check_bench_files, "roadmap file": _check_roadmap_file, "scene file": _check_scene_file}


@dataclass
class Run:
    code: int
    out: str
    err: str
    written: list[Path] = field(default_factory=list)


def argv_for_test(example: Example, folder: Path) -> list[str]:
    """The example's arguments as a test runs them: at most :data:`REDUCED`'s limits, a user
    store in ``folder``."""
    argv = list(example.argv)
    limits = REDUCED.get(target_of(argv), ([], ""))[0]
    scenes = [word for i, word in enumerate(limits)
              if not word.startswith("-") and not word[0].isdigit() and (i == 0 or not limits[i - 1].startswith("-"))]
    if scenes and not build_parser().parse_args(argv).targets[1:]:
        argv[2:2] = scenes
    limits = [word for word in limits if word not in scenes]
    for flag, most in zip(limits[::2], limits[1::2]):
        given = argv[argv.index(flag) + 1] if flag in argv else None
        if given is None or (most[0].isdigit() and float(given) > float(most)):
            argv += [flag, most]     # a number at most this; a name (--scene) where none is given
    if argv[0] == "users":
        argv += ["--data-dir", str(folder / "data")]
    return argv


def _written_by(argv: list[str], folder: Path) -> list[Path]:
    """The files a command's output flags name (a benchmark's ``--output`` is a stem)."""
    written = []
    for flag in OUTPUT_FLAGS:
        if flag in argv:
            named = folder / argv[argv.index(flag) + 1]
            written += [named] if named.suffix else sorted(named.parent.glob(named.name + ".*"))
    return written


def run_example(example: Example, folder: Path, capsys, monkeypatch) -> Run:
    """Run ``example`` in ``folder``: first its input files (a fixture, or the output of
    another example of the same document), then the command itself."""
    monkeypatch.chdir(folder)
    for token in example.argv[1:]:
        if (folder / token).exists() or not re.search(r"\.(npz|yaml|json)$", token):
            continue
        if token in FIXTURES:
            shutil.copy(FIXTURES[token], folder / token)
            continue
        producers = [other for other in EXAMPLES if other is not example and other.document == example.document
                     and other.kind == "example" and any(other.argv[i] in OUTPUT_FLAGS and other.argv[i + 1] == token
                                                         for i in range(len(other.argv) - 1))]
        if producers:
            made = run_example(producers[0], folder, capsys, monkeypatch)
            assert made.code == 0, f"{producers[0].text} (which makes {token}) failed: {made.err}"
    capsys.readouterr()
    argv = argv_for_test(example, folder)
    try:
        code = main(argv)
    except SystemExit as exit_:             # argparse: a usage error
        code = exit_.code
    out, err = capsys.readouterr()
    return Run(code, out, err, _written_by(argv, folder))


def _id(example: Example) -> str:
    return f"{example.places[0]} {example.text.removeprefix('workbench ')}"


def _same_run(examples: list[Example]) -> list[list[Example]]:
    """The examples grouped by what a test run does with them (``bench grasp`` and ``bench
    grasp --runs 20`` both run one short round): each group runs once, every claim is checked."""
    groups: dict[tuple, list[Example]] = {}
    for example in examples:
        try:
            with contextlib.redirect_stderr(io.StringIO()):
                parsed = vars(build_parser().parse_args(argv_for_test(example, Path("data"))))
        except SystemExit:     # it does not parse: a group of its own, whose test then says why
            groups[("unparsed", example.text)] = [example]
            continue
        groups.setdefault(tuple(sorted((k, repr(v)) for k, v in parsed.items() if k != "run")), []).append(example)
    return list(groups.values())


RUNNABLE = _same_run([e for e in EXAMPLES if e.kind == "example" and not_run_reason(e.argv) is None])
PARSED_ONLY = [e for e in EXAMPLES if e.kind == "example" and not_run_reason(e.argv) is not None]
SYNOPSES = [e for e in EXAMPLES if e.kind != "example"]


def claim_of(example: Example, monkeypatch) -> Claim:
    if CLUSTER in example.argv:
        monkeypatch.delenv("RAY_ADDRESS", raising=False)
        return Claim(says=(r"error: .*Ray",), exit_code=1)
    return CLAIMS.get(example.text, Claim())


@pytest.mark.parametrize("examples", RUNNABLE, ids=lambda group: _id(group[0]))
def test_the_example_does_what_its_text_says(examples, tmp_path, capsys, monkeypatch):
    run = run_example(examples[0], tmp_path, capsys, monkeypatch)
    for example in examples:
        claim = claim_of(example, monkeypatch)
        where = f"{example.text} ({', '.join(example.places)}{': ' + example.note if example.note else ''})"
        assert run.code == claim.exit_code, f"{where} exited {run.code}:\n{run.err[-2000:]}"
        assert "Traceback" not in run.err, where
        if "--json" in example.argv:
            json.loads(run.out)
        for flag in OUTPUT_FLAGS:
            if flag in example.argv and claim.exit_code == 0:
                assert run.written, f"{where}: nothing written for {flag}"
        for path in run.written:
            _read(path)
        printed = run.out + run.err
        for pattern in claim.says:
            assert re.search(pattern, printed), f"{where}: the output does not say /{pattern}/:\n{printed[-3000:]}"
        if claim.quiet:
            assert "warning" not in run.err.lower(), f"{where} warned: {run.err}"
        if claim.check:
            CHECKS[claim.check](tmp_path)


@pytest.mark.parametrize("example", PARSED_ONLY, ids=_id)
def test_an_example_that_cannot_run_here_parses(example):
    assert parses(tuple(argv_for_test(example, Path('.')))), f"{example.text} ({', '.join(example.places)}) does not parse"


def _subcommand_flags() -> dict[str, set[str]]:
    parser = build_parser()
    commands = next(a for a in parser._actions if a.dest == "command")  # argparse keeps subparsers only here
    return {name: {s for action in sub._actions for s in action.option_strings}
            for name, sub in commands.choices.items()}


@pytest.mark.parametrize("example", SYNOPSES, ids=_id)
def test_every_flag_a_synopsis_names_exists(example):
    flags = _subcommand_flags()
    command = example.argv[0]
    assert command in flags, f"{example.text}: no command {command!r}"
    named = {part for token in example.argv[1:] for part in re.findall(r"(?<![\w-])--?[a-z][\w-]*", token)}
    assert sorted(named - flags[command]) == [], f"{example.text} ({', '.join(example.places)})"


def test_the_quick_tour_is_read():
    """The extraction itself: every command of the README's quick tour is an example here."""
    readme = (REPO_ROOT / "README.md").read_text(encoding="utf-8")
    tour = readme.split("\n## Quick tour\n", 1)[1].split("```", 2)[1]
    commands = [text for text, _, _ in _fence_commands(tour, 1)]
    examples = {e.text for e in EXAMPLES if e.kind == "example"}
    assert len(commands) >= 25 and sorted(set(commands) - examples) == []


def test_claims_and_limits_name_current_examples():
    """A claim whose example text changed would silently check nothing: each names an example
    that runs."""
    texts = {e.text for group in RUNNABLE for e in group}
    assert sorted(set(CLAIMS) - texts) == []
    targets = {target_of(e.argv) for e in EXAMPLES if e.kind == "example"}
    assert sorted(set(REDUCED) - targets - set(_study_reduced())) == []   # those follow the experiments
    assert sorted(target for target, _ in NOT_RUN if target not in targets) == []
