"""Every experiment of the study as one entry: how to run it, how to show its rows, the
study's figure for each row and the study's qualitative findings, each checked on our rows
(``workbench study NAME``, :mod:`workbench.studies.commands`).

The study's figures (2010, a 2.66 GHz Core 2 Duo) are the ones its text states: Justin's
diagonals and free ratios (Table 4.2), the five tasks (under 5 s but task 4, about 33 s), task
4 divided (under 1 s) and undivided, the grasp sets (Table 4.9), the scan (RDT-connect under
4 s without obstacles) and the exploration methods' known C after five iterations. Where the
study gives a finding without a figure the study column shows "–".
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

SHOWN = 3
"""Comparisons a finding that holds names (all of those that fail are named)."""
PLANNING_OPTIONS = ("runs", "time_limit", "seed")
SAMPLING_OPTIONS = ("samples", "seed")


@dataclass(frozen=True)
class Column:
    """One column: the row's ``key`` shown as ``kind`` (text, count, ms, interval, successes,
    percents, number) under ``header``."""

    key: str
    header: str
    kind: str = "text"


@dataclass(frozen=True)
class Finding:
    """A qualitative finding of the study; ``check(rows)`` gives (holds, the figures compared)."""

    statement: str
    check: Callable[[list[dict]], tuple[bool, str]]


@dataclass(frozen=True)
class StudyExperiment:
    """One experiment of the study: how it runs (``run`` takes the keyword arguments named in
    ``options``, over ``defaults``, and ``progress``), its table, the study's figure per row
    (``study``) and the study's findings."""

    name: str
    source: str                        # where the study has it: "Table 4.8", "Fig. 4.5", "§4.5.2.2", a topic
    title: str
    run: Callable[..., list[dict]]     # keyword arguments: those of ``options``, and progress
    columns: tuple[Column, ...]
    findings: tuple[Finding, ...]
    options: tuple[str, ...] = PLANNING_OPTIONS
    defaults: dict = field(default_factory=dict)
    study: Callable[[dict], object] | None = None   # the study's figure for a row (None: "–")
    study_column: Column = Column("study", "study", "text")
    bench: str | None = None           # the `workbench bench` target that runs it too
    note: str = ""


def _ms(seconds: float) -> str:
    return "–" if seconds is None or math.isnan(seconds) else f"{1000 * seconds:,.1f} ms"


def _pick(rows: list[dict], **match) -> list[dict]:
    return [r for r in rows if all(r.get(k) == v for k, v in match.items())]


def _compared(holds: bool, text: str) -> tuple[bool, str]:
    """One comparison as a verdict: its figures, marked false when it fails."""
    return holds, text if holds else f"false: {text}"


def _all_hold(pairs: list[tuple[bool, str]]) -> tuple[bool, str]:
    """Holds when every compared pair holds; the figures of those that fail (else of all)."""
    failing = [text for ok, text in pairs if not ok]
    if not pairs:
        return False, "nothing to compare in these rows"
    if failing:
        return False, "false: " + "; ".join(failing) + f" ({len(failing)} of {len(pairs)} comparisons fail)"
    shown = [text for _, text in pairs[:SHOWN]]
    rest = len(pairs) - SHOWN
    more = f"; {rest} more {'comparison holds' if rest == 1 else 'comparisons hold'}" if rest > 0 else ""
    return True, "; ".join(shown) + more


# ---------------------------------------------------------------------- C-space tables
STUDY_DIAGONAL = {"all": 894, "no_hands": 699, "arms": 547, "no_hands_left_arm": 425, "right_arm": 273}
STUDY_FREE = {"all": 0.744, "no_hands": 76.5, "arms": 78.5, "no_hands_left_arm": 87.0, "right_arm": 88.1}  # %
STUDY_PRESET_ORDER = ("all", "no_hands", "arms", "no_hands_left_arm", "right_arm")


def _diagonal_shrinks(rows):
    ordered = [r for name in STUDY_PRESET_ORDER for r in rows if r["preset"] == name]
    pairs = [(a["diagonal"] > b["diagonal"], f"{a['preset']} {a['diagonal']:,.0f} > {b['preset']} {b['diagonal']:,.0f}")
             for a, b in itertools.pairwise(ordered)]
    return _all_hold(pairs)


def _free_grows_without_hands(rows):
    everything = _pick(rows, preset="all")
    if not everything:
        return False, "no row with all joints"
    base = everything[0]
    pairs = [(r["free"] > base["free"], f"{r['preset']} {100 * r['free']:.2f} % > all {100 * base['free']:.2f} %")
             for r in rows if r["preset"] != "all"]
    return _all_hold(pairs)


def _obstacles_take_space(rows):
    pairs = []
    for preset in sorted({r["preset"] for r in rows}):
        empty = _pick(rows, scene="justin_empty", preset=preset)
        for r in _pick(rows, preset=preset):
            if empty and r["scene"] != "justin_empty":
                pairs.append((r["free"] < empty[0]["free"], (f"{preset}: {r['scene']} {100 * r['free']:.2f} % < "
                              f"empty {100 * empty[0]['free']:.2f} %")))
    return _all_hold(pairs)


def _nearer_wall_takes_more(rows):
    pairs = []
    for preset in sorted({r["preset"] for r in rows}):
        near, far = _pick(rows, scene="justin_wall_0.5", preset=preset), _pick(rows, scene="justin_wall_1.0", preset=preset)
        if near and far:
            pairs.append((near[0]["free"] < far[0]["free"], (f"{preset}: wall 0.5 m {100 * near[0]['free']:.2f} % < "
                          f"wall 1.0 m {100 * far[0]['free']:.2f} %")))
    return _all_hold(pairs)


FREE_COLUMN = Column("free", "free % (ours)", "interval")
SAMPLES_NOTE = "free ratios from uniform samples with a 95 % Wilson interval"

# ---------------------------------------------------------------------- planning experiments
TIMES = (Column("successes", "success", "successes"), Column("mean_s", "mean ms", "ms"),
         Column("median_s", "median ms", "ms"), Column("min_s", "min ms", "ms"), Column("max_s", "max ms", "ms"),
         Column("std_s", "σ ms", "ms"), Column("planner_mean_s", "planner ms", "ms"),
         Column("checks_mean", "checks", "count"))
STUDY_MS = Column("study", "study ms", "text")


def _fewer_joints_faster(group_keys: tuple[str, ...]):
    """The right arm (7 joints) plans faster than all 43, in every group of rows."""

    def check(rows):
        groups = sorted({tuple(r[k] for k in group_keys) for r in rows})
        pairs = []
        for group in groups:
            match = dict(zip(group_keys, group))
            few, many = _pick(rows, preset="right_arm", **match), _pick(rows, preset="all", **match)
            if few and many:
                label = " ".join(map(str, group))
                pairs.append((few[0]["mean_s"] < many[0]["mean_s"],
                              f"{label}: right arm {_ms(few[0]['mean_s'])} < all {_ms(many[0]['mean_s'])}"))
        return _all_hold(pairs)

    return check


def _connect_succeeds_more(rows):
    connect = sum(r["successes"] for r in _pick(rows, planner="rdt-connect"))
    visibility = sum(r["successes"] for r in _pick(rows, planner="rdt-visibility"))
    runs = sum(r["runs"] for r in _pick(rows, planner="rdt-connect"))
    if not runs or not _pick(rows, planner="rdt-visibility"):
        return False, "needs rows of both rdt-connect and rdt-visibility"
    return _compared(connect >= visibility, f"rdt-connect {connect} of {runs} successes >= rdt-visibility "
                                            f"{visibility} of {runs}")


STUDY_TASKS = {"4_shelf_box": "~33,000"}


def _task_4_slowest(rows):
    four = _pick(rows, task="4_shelf_box")
    if not four:
        return False, "no row of task 4"
    others = [r for r in rows if r["task"] != "4_shelf_box"]
    return _all_hold([(four[0]["mean_s"] > r["mean_s"], (f"task 4 {_ms(four[0]['mean_s'])} > {r['task']} "
                       f"{_ms(r['mean_s'])}")) for r in others])


def _others_under_5_s(rows):
    return _all_hold([(r["mean_s"] < 5.0, f"{r['task']} {_ms(r['mean_s'])} < 5 s")
                      for r in rows if r["task"] != "4_shelf_box"])


def _divided_faster(rows):
    undivided = _pick(rows, divided=False)
    if not undivided:
        return False, "no undivided row"
    return _all_hold([(r["mean_s"] < undivided[0]["mean_s"], (f"{r['variant']} {_ms(r['mean_s'])} < undivided "
                       f"{_ms(undivided[0]['mean_s'])}")) for r in _pick(rows, divided=True)])


def _divided_under_1_s(rows):
    return _all_hold([(r["mean_s"] < 1.0, f"{r['variant']} {_ms(r['mean_s'])} < 1 s") for r in _pick(rows, divided=True)])


def _intermediate_faster(rows):
    start = _pick(rows, from_start=True)
    if not start:
        return False, "no row from the task's start"
    return _all_hold([(r["mean_s"] < start[0]["mean_s"], (f"{r['method']} {_ms(r['mean_s'])} < from the start "
                       f"{_ms(start[0]['mean_s'])}")) for r in _pick(rows, from_start=False)])


STUDY_GRASP_MS = {"one grasp, rdt-connect": 360, "rdtprm connect-all, no screwdriver": 4_200,
                  "rdtprm connect-all, one screwdriver": 29_600, "rdtprm connect-break, one screwdriver": 1_100,
                  "rdtprm connect-break, two screwdrivers": 820}


def _faster(label_key: str, quick: str, slow: str):
    def check(rows):
        a, b = _pick(rows, **{label_key: quick}), _pick(rows, **{label_key: slow})
        if not a or not b:
            return False, f"needs the rows {quick!r} and {slow!r}"
        return _compared(a[0]["mean_s"] < b[0]["mean_s"], f"{quick} {_ms(a[0]['mean_s'])} < {slow} "
                                                          f"{_ms(b[0]['mean_s'])}")

    return check


def _roadmap_faster(rows):
    scratch = _pick(rows, on_roadmap=False)
    if not scratch:
        return False, "no row from scratch"
    return _all_hold([(r["mean_s"] < scratch[0]["mean_s"], (f"{r['method']} {_ms(r['mean_s'])} < from scratch "
                       f"{_ms(scratch[0]['mean_s'])}")) for r in _pick(rows, on_roadmap=True)])


# ---------------------------------------------------------------------- exploration
def _scan_connect_under_4_s(rows):
    empty = _pick(rows, scene="kr16_cell_empty", planner="rdt-connect")
    if not empty:
        return False, "no row of rdt-connect in kr16_cell_empty"
    time = empty[0]["planning_time_median_s"]
    return _compared(time < 4.0, f"rdt-connect in the empty cell {_ms(time)} (median) < 4 s")


def _classic_best_with_pillar(rows):
    pillar = _pick(rows, scene="kr16_cell_pillar_scan")
    classic = _pick(pillar, planner="rdt-classic")
    if not classic or len(pillar) < 2:
        return False, "needs rdt-classic and another planner in kr16_cell_pillar_scan"
    best = min(pillar, key=lambda r: r["planning_time_median_s"])
    return _compared(best["planner"] == "rdt-classic", "fastest " + best["planner"] + ": " + ", ".join(
        f"{r['planner']} {_ms(r['planning_time_median_s'])}" for r in pillar) + " (medians)")


def _block_fastest(rows):
    pairs = []
    for planner in sorted({r["planner"] for r in rows}):
        block = _pick(rows, scene="kr16_cell_block", planner=planner)
        for r in _pick(rows, planner=planner):
            if block and r["scene"] != "kr16_cell_block":
                pairs.append((block[0]["planning_time_median_s"] < r["planning_time_median_s"],
                              (f"{planner}: block {_ms(block[0]['planning_time_median_s'])} < {r['scene']} "
                              f"{_ms(r['planning_time_median_s'])}")))
    return _all_hold(pairs)


def _tighter_limits_cost_samples(rows):
    pairs = []
    for scene, method in sorted({(r["scene"], r["method"]) for r in rows if r["method"] != "M0"}):
        ordered = sorted(_pick(rows, scene=scene, method=method),
                         key=lambda r: -math.inf if r["limit"] is None else -r["limit"])
        for a, b in itertools.pairwise(ordered):
            pairs.append((b["samples_median"] >= a["samples_median"],
                          (f"{scene} {method}: limit {b['limit']} {b['samples_median']:,.0f} samples >= limit "
                          f"{a['limit'] or 'none'} {a['samples_median']:,.0f}")))
    return _all_hold(pairs)


STUDY_KNOWN = {"M0": 70, "M1": 50, "M2": 50, "M3": 60}   # % of C known after five iterations


def _final(row) -> float:
    return row["known_fraction_median"][-1]


def _m0_first_m3_second(rows):
    pairs = []
    for scene in sorted({r["scene"] for r in rows}):
        by_method = {r["method"]: _final(r) for r in _pick(rows, scene=scene)}
        if {"M0", "M1", "M2", "M3"} <= set(by_method):
            text = f"{scene}: " + ", ".join(f"{m} {100 * v:.0f} %" for m, v in sorted(by_method.items()))
            pairs.append((by_method["M0"] >= by_method["M3"] >= max(by_method["M1"], by_method["M2"]), text))
    return _all_hold(pairs)


def _with_study_ms(figures: dict, key: str):
    def study(row):
        figure = figures.get(row[key])
        return figure if isinstance(figure, str) or figure is None else f"{figure:,}"

    return study


# ---------------------------------------------------------------------- runners
# The experiments' modules are imported when an experiment runs, so that the command line
# (which lists the experiments in its help) starts without the planning stack.


def _planning(function: str, **fixed):
    """``workbench.studies.experiments.<function>``, with ``fixed`` keyword arguments."""

    def run(**options):
        from workbench.studies import experiments

        return getattr(experiments, function)(**fixed, **options)

    return run


def _c_space(function: str):
    """``workbench.studies.tables.<function>``."""

    def run(**options):
        from workbench.studies import tables

        return getattr(tables, function)(**options)

    return run


def _diagonals(**options) -> list[dict]:
    from workbench.studies import tables

    return [{**row, "study_diagonal": STUDY_DIAGONAL.get(row["preset"])} for row in tables.diagonals(**options)]


def _scan(runs, seed, time_limit, planners=None, scenes=None, progress=None) -> list[dict]:
    from workbench.exploration.bench import bench_scan

    return bench_scan(scenes, planners, runs=runs, direct_first=False, seed=seed, segment_time_limit=time_limit,
                      progress=progress)


def _viewpoints(runs, seed, time_limit, scenes=None, progress=None) -> list[dict]:
    from workbench.exploration.bench import bench_viewpoints

    return bench_viewpoints(scenes, runs=runs, seed=seed, time_limit=time_limit, progress=progress)


def _explore(runs, seed, scenes=None, progress=None) -> list[dict]:
    from workbench.exploration.bench import bench_explore

    return bench_explore(scenes, runs=runs, seed=seed, progress=progress)


EXPERIMENTS: dict[str, StudyExperiment] = {e.name: e for e in (
    StudyExperiment(
        "diagonals", "Table 4.2", "Justin's presets without obstacles: diagonal, checks to cross it, free ratio",
        _diagonals,
        (Column("label", "preset"), Column("dof", "DoF", "count"),
                           Column("diagonal", "diagonal", "count"), Column("study_diagonal", "study diagonal", "count"),
                           Column("checks", "checks", "count"), FREE_COLUMN),
        (Finding("the diagonal shrinks as joints are left out (study: 894, 699, 547, 425, 273)", _diagonal_shrinks),
         Finding("the free ratio grows as the hands are left out", _free_grows_without_hands)),
        options=SAMPLING_OPTIONS, defaults={"samples": 100_000},
        study=lambda row: f"{STUDY_FREE[row['preset']]:g}" if row["preset"] in STUDY_FREE else None,
        study_column=Column("study", "study free %"),
        note="our weights are physical (metres moved per joint unit), so our diagonals are not in the study's "
             f"units; {SAMPLES_NOTE}"),
    StudyExperiment(
        "free-abstract", "Table 4.3", "free ratio of presets 2 and 3 in the abstract scenes",
        _c_space("free_abstract"), (Column("scene", "scene"), Column("label", "preset"), Column("dof", "DoF", "count"),
                               FREE_COLUMN),
        (Finding("every obstacle lowers the free ratio against the empty scene", _obstacles_take_space),
         Finding("the wall 0.5 m from the robot takes more free space than the wall 1.0 m away",
                 _nearer_wall_takes_more)),
        options=SAMPLING_OPTIONS, defaults={"samples": 100_000}, study_column=Column("study", "study free %"),
        note=f"the study's figures of this table are not in the workbench's record; {SAMPLES_NOTE}"),
    StudyExperiment(
        "free-workshop", "Table 4.4", "free ratio of every preset in the workshop",
        _c_space("free_workshop"), (Column("label", "preset"), Column("dof", "DoF", "count"), FREE_COLUMN),
        (Finding("the free ratio grows as the hands are left out", _free_grows_without_hands),),
        options=SAMPLING_OPTIONS, defaults={"samples": 100_000}, study_column=Column("study", "study free %"),
        note=f"the study's figures of this table are not in the workbench's record; {SAMPLES_NOTE}"),
    StudyExperiment(
        "abstract", "Fig. 4.5", "abstract scenes x presets x planners: zero pose to the right arm stretched forward",
        _planning("abstract_scenes"), (Column("scene", "scene"), Column("preset", "preset"),
                                      Column("dof", "DoF", "count"), Column("planner", "planner"), *TIMES),
        (Finding("fewer joints plan faster: the right arm (7) is faster than all 43 joints in every scene, with "
                 "each planner", _fewer_joints_faster(("scene", "planner"))),),
        options=(*PLANNING_OPTIONS, "planners"), defaults={"runs": 5, "time_limit": 5.0},
        study_column=STUDY_MS, note="the study shows this as a figure; its values are not in the workbench's record"),
    StudyExperiment(
        "tasks", "Fig. 4.6", "the five workshop tasks, all 43 joints, undivided",
        _planning("workshop_tasks"), (Column("task", "task"), Column("dof", "DoF", "count"),
                                     Column("planner", "planner"), *TIMES),
        (Finding("task 4 is the hardest of the five", _task_4_slowest),
         Finding("the other tasks take under 5 s", _others_under_5_s)),
        options=(*PLANNING_OPTIONS, "planner"), defaults={"runs": 10, "time_limit": 30.0},
        study=lambda row: STUDY_TASKS.get(row["task"], "< 5,000"), study_column=STUDY_MS),
    StudyExperiment(
        "task3-kinematics", "Fig. 4.7", "task 3 (a tool on the table) with the five presets",
        _planning("presets", task="3_tool"),
        (Column("preset", "preset"), Column("dof", "DoF", "count"), Column("planner", "planner"),
         Column("endpoints", "endpoints"), *TIMES),
        (Finding("fewer joints plan faster: the right arm (7) is faster than all 43 joints",
                 _fewer_joints_faster(("planner",))),),
        options=(*PLANNING_OPTIONS, "planners"), defaults={"runs": 10, "time_limit": 10.0,
                                                          "planners": ("rdt-connect",)},
        study_column=STUDY_MS, note="the study shows this as a figure; its values are not in the workbench's record"),
    StudyExperiment(
        "second-box", "§4.5.2.2", "a second box on the lower shelf, reached from task 4's intermediate configuration",
        _planning("second_box"), (Column("method", "method"), Column("dof", "DoF", "count"), *TIMES),
        (Finding("from the intermediate configuration the second box is reached faster than from the task's start",
                 _intermediate_faster),),
        defaults={"runs": 10, "time_limit": 10.0}, study_column=STUDY_MS,
        note="the second box stands 0.3 m beside task 4's; its grasp and approach come from inverse kinematics"),
    StudyExperiment(
        "presets", "Table 4.7", "task 1 (a deep box) with the five presets, RDT-connect against RDT-visibility",
        _planning("presets"), (Column("preset", "preset"), Column("dof", "DoF", "count"), Column("planner", "planner"),
                              Column("endpoints", "endpoints"), *TIMES),
        (Finding("rdt-connect succeeds at least as often as rdt-visibility", _connect_succeeds_more),
         Finding("fewer joints plan faster: the right arm (7) is faster than all 43 joints with each planner",
                 _fewer_joints_faster(("planner",)))),
        options=(*PLANNING_OPTIONS, "planners"), defaults={"runs": 10, "time_limit": 5.0}, study_column=STUDY_MS,
        bench="presets", note="the study's figures of this table are not in the workbench's record"),
    StudyExperiment(
        "subdivided", "Table 4.8", "task 4 undivided against divided through its approach configuration",
        _planning("subdivided"), (Column("variant", "variant"), *TIMES),
        (Finding("divided is faster than undivided", _divided_faster),
         Finding("divided takes under 1 s", _divided_under_1_s)),
        defaults={"runs": 20, "time_limit": 10.0}, bench="subdivided",
        study=lambda row: "< 1,000" if row["divided"] else "~33,000", study_column=STUDY_MS),
    StudyExperiment(
        "grasp", "Table 4.9", "a grasp set of 15 grasps of a cylinder: RDT-connect to one grasp, RDTPRM modes",
        _planning("grasp"), (Column("case", "case"), *TIMES, Column("goals_reached_mean", "goals reached", "number"),
                            Column("goals_dropped", "dropped", "count")),
        (Finding("connect-break with two screwdrivers is faster than with one",
                 _faster("case", "rdtprm connect-break, two screwdrivers", "rdtprm connect-break, one screwdriver")),
         Finding("connect-break is faster than connect-all (one screwdriver)",
                 _faster("case", "rdtprm connect-break, one screwdriver", "rdtprm connect-all, one screwdriver")),
         Finding("connect-all is slower with a screwdriver than without",
                 _faster("case", "rdtprm connect-all, no screwdriver", "rdtprm connect-all, one screwdriver"))),
        defaults={"runs": 20, "time_limit": 10.0}, bench="grasp",
        study=_with_study_ms(STUDY_GRASP_MS, "case"), study_column=STUDY_MS),
    StudyExperiment(
        "roadmap", "stored roadmaps", "task 1 on a stored, loaded roadmap of the workshop against planning from scratch",
        _planning("stored_roadmap"), (Column("method", "method"), Column("preset", "preset"), *TIMES),
        (Finding("a query on the loaded roadmap is faster than planning from scratch", _roadmap_faster),),
        options=(*PLANNING_OPTIONS, "samples"), defaults={"runs": 20, "time_limit": 10.0, "samples": 1000},
        bench="roadmap", study_column=STUDY_MS,
        note="the study states the finding (a query costs only the connection and a graph search), no figure"),
    StudyExperiment(
        "scan", "scan trajectories", "the meander scan of the KR16 cells, IK once, every join planned",
        _scan,
        (Column("scene", "scene"), Column("planner", "planner"), Column("complete", "complete", "count"),
         Column("runs", "runs", "count"), Column("poses", "poses", "count"), Column("skipped", "skipped", "count"),
         Column("planning_time_median_s", "median ms", "ms"), Column("planning_time_max_s", "max ms", "ms"),
         Column("path_length_median", "path length", "number"), Column("checks_median", "checks", "count")),
        (Finding("rdt-connect plans the empty cell's scan in under 4 s", _scan_connect_under_4_s),
         Finding("rdt-classic is the fastest planner with the pillar", _classic_best_with_pillar),
         Finding("the block scene is the fastest (many poses drop out)", _block_fastest)),
        options=(*PLANNING_OPTIONS, "planners", "scenes"), defaults={"runs": 5, "time_limit": 2.0},
        study=lambda row: "< 4,000" if (row["scene"], row["planner"]) == ("kr16_cell_empty", "rdt-connect") else None,
        study_column=STUDY_MS, bench="scan:plan-all",
        note="every join is planned, as in the study (workbench bench scan tries the straight line first); "
             "time limit: seconds per join"),
    StudyExperiment(
        "viewpoints", "view-point candidates", "100 view-point candidates per method and distance limit",
        _viewpoints,
        (Column("scene", "scene"), Column("method", "method"), Column("limit", "limit", "number"),
         Column("found_median", "found", "count"), Column("samples_median", "samples", "count"),
         Column("time_median_s", "median ms", "ms")),
        (Finding("tighter distance limits cost more samples", _tighter_limits_cost_samples),),
        options=(*PLANNING_OPTIONS, "scenes"), defaults={"runs": 3, "time_limit": 30.0}, bench="viewpoints",
        note="the study states the finding, no figure; time limit: seconds per candidate set (at most 200,000 "
             "samples)"),
    StudyExperiment(
        "explore", "exploration loop", "the exploration loop per method: known C per iteration (5 iterations, MER)",
        _explore,
        (Column("scene", "scene"), Column("method", "method"),
         Column("known_fraction_median", "known C % per iteration", "percents"),
         Column("time_median_s", "median ms", "ms"), Column("contacts_median", "contacts", "count")),
        (Finding("M0 knows the most C after five iterations, then M3, then M1 and M2", _m0_first_m3_second),),
        options=("runs", "seed", "scenes"), defaults={"runs": 3}, bench="explore",
        study=lambda row: f"~{STUDY_KNOWN[row['method']]}" if row["method"] in STUDY_KNOWN else None,
        study_column=Column("study", "study % after 5")),
)}
