"""The ``workbench study NAME`` command (registered by :mod:`workbench.cli`): one experiment
of the study, its table with the study's figure beside ours, and the study's findings
checked on our rows; ``workbench study list`` names them all. The study targets of
``workbench bench`` (presets, subdivided, grasp, roadmap) run through here too."""

from __future__ import annotations

import argparse
import json
import math
import sys

from workbench import flags, terminal
from workbench.paths import write_rows

EXIT_OK = 0
OPTION_FLAGS = {"runs": "--runs", "time_limit": "--time-limit", "seed": "--seed", "samples": "--samples",
                "planners": "--planner", "planner": "--planner", "scenes": "--scene"}
NOT_IN_THE_STUDY = {"sensing": "our own benchmark of one map update per sensor model (the study gives no "
                               "figure): workbench bench sensing"}


def add_parsers(commands) -> None:
    from workbench.studies.findings import EXPERIMENTS

    study = commands.add_parser(
        "study", help="one experiment of the study, our figures beside the study's and its findings checked",
        description="workbench study list names every experiment. Each prints its table with the study's figure "
                    "in a column beside ours and checks each of the study's findings on our rows ('finding "
                    "holds' or 'finding does NOT hold: ...'). An option an experiment does not take is refused "
                    "by name.")
    study.add_argument("name", choices=["list", *EXPERIMENTS], metavar="NAME", action=_ExperimentName,
                       help="list, or one of: " + ", ".join(EXPERIMENTS))
    study.add_argument("--runs", type=flags.count(1, 10_000), help="seeded runs per case (planning experiments)")
    study.add_argument("--time-limit", type=flags.SECONDS, help="seconds per run (scan: per join)")
    study.add_argument("--seed", type=flags.SEED, help="seed of the first run (run i uses seed + i; default 0)")
    study.add_argument("--samples", type=flags.count(1, 10_000_000),
                       help="uniform samples per free ratio (C-space tables; default 100,000), or of the stored "
                            "roadmap (roadmap; default 1,000)")
    study.add_argument("--planner", action="append", help="planner (repeatable) where the experiment compares planners")
    study.add_argument("--scene", action="append", help="only this scene (repeatable; scan, viewpoints, explore)")
    study.add_argument("--output", help="write STEM.json (table, options, findings) and STEM.csv (the rows)")
    study.add_argument("--json", action="store_true")
    study.set_defaults(run=study_command, prepares="all")


class _ExperimentName(argparse.Action):
    """The experiment's name; ``list`` needs no compiled kernels, so nothing is prepared for it."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)
        if values == "list":
            namespace.prepares = None


def study_command(args) -> int:
    from workbench.studies.findings import EXPERIMENTS

    if args.name == "list":
        given = [OPTION_FLAGS.get(name, "--" + name.replace("_", "-")) for name in ("runs", "time_limit", "seed", "samples", "planner",
                                                                    "scene", "output") if getattr(args, name) is not None]
        if given:
            raise ValueError(f"study list does not use {', '.join(given)}")
        return _list(EXPERIMENTS, args.json)
    given = {"runs": args.runs, "time_limit": args.time_limit, "seed": args.seed, "samples": args.samples,
             "planner": args.planner, "scenes": args.scene}
    return run_and_report(EXPERIMENTS[args.name], given, args.output, args.json, f"study {args.name}")


def bench_study(args) -> int:
    """``workbench bench presets|subdivided|grasp|roadmap``: the study experiment of that name;
    the bench flags it cannot use are refused by name."""
    from workbench.studies.findings import EXPERIMENTS

    target = args.targets[0]
    refused = [flag for flag, given in (("--workers", args.workers is not None),
                                        ("--compare-ompl", args.compare_ompl), ("--ompl-plain-fcl", args.ompl_plain_fcl),
                                        ("--users", bool(args.users)),
                                        (f"the scenes {' '.join(args.targets[1:])}", len(args.targets) > 1))
               if given]
    if refused:
        raise ValueError(f"bench {target} does not use {', '.join(refused)} (its runs go one after another in one "
                         "process, so their times do not compete)")
    experiment = next(e for e in EXPERIMENTS.values() if e.bench == target)
    given = {"runs": args.runs, "time_limit": args.time_limit, "seed": args.seed, "samples": None,
             "planner": args.planner}
    return run_and_report(experiment, given, args.output, args.json, f"bench {target}")


def resolve_options(experiment, given: dict, command: str) -> dict:
    """The experiment's keyword arguments: its defaults under the options given; an option it
    does not take is refused by name."""
    takes = set(experiment.options)
    unused = sorted({OPTION_FLAGS[name] for name, value in given.items() if value is not None
                     and name not in takes and not (name == "planner" and {"planner", "planners"} & takes)})
    if unused:
        accepted = ", ".join(dict.fromkeys(OPTION_FLAGS[name] for name in experiment.options))
        raise ValueError(f"{command} does not use {', '.join(unused)} (it takes {accepted})")
    options = {"seed": 0, **experiment.defaults}
    options.update({name: value for name, value in given.items() if value is not None and name in takes})
    planners = given.get("planner")
    if planners and "planners" in takes:
        options["planners"] = tuple(planners)
    elif planners and "planner" in takes:
        if len(planners) > 1:
            raise ValueError(f"{command} takes one --planner, not {len(planners)}")
        options["planner"] = planners[0]
    _check_planners(options.get("planners", ()) if "planners" in takes else (options.get("planner"),))
    return {name: value for name, value in options.items() if name in takes}


def _check_planners(names) -> None:
    from workbench.planning import catalog

    for name in names:
        if name is not None and name not in catalog.planner_names("tree"):
            raise ValueError(f"--planner {name!r}: the study's experiments take a tree planner, one of "
                             f"{', '.join(catalog.planner_names('tree'))}")


def evaluate(experiment, rows: list[dict], options: dict) -> dict:
    """The experiment's rows with the study's figure, and each finding checked on them."""
    findings = []
    for finding in experiment.findings:
        holds, figures = finding.check(rows)
        findings.append({"statement": finding.statement, "holds": bool(holds), "figures": figures})
    study = experiment.study or (lambda row: None)
    return {"experiment": experiment.name, "source": experiment.source, "title": experiment.title,
            "options": {k: list(v) if isinstance(v, tuple) else v for k, v in options.items()},
            "note": experiment.note, "rows": [{**row, "study": study(row)} for row in rows], "findings": findings}


def run_and_report(experiment, given: dict, output: str | None, as_json: bool, command: str) -> int:
    options = resolve_options(experiment, given, command)
    with terminal.progress_bar(None, command, "run", as_json, every=True) as report:
        rows = experiment.run(**options, progress=lambda done, total=None, note=None: report(done, total, note))
    result = evaluate(experiment, rows, options)
    written = write_rows(output, result, result["rows"]) if output else []
    if as_json:
        json.dump(result, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(format_result(experiment, result, command))
        if written:
            print("wrote " + ", ".join(written))
    return EXIT_OK


def _describe_options(options: dict) -> str:
    parts = []
    if "runs" in options:
        parts.append(f"{options['runs']} {'run' if options['runs'] == 1 else 'runs'} per case")
    if "samples" in options:
        parts.append(f"{options['samples']:,} samples")
    if "time_limit" in options:
        parts.append(f"time limit {options['time_limit']:g} s")
    for key in ("planner", "planners"):
        if key in options:
            value = options[key]
            parts.append("planners " + ", ".join(value) if isinstance(value, (list, tuple)) else f"planner {value}")
    if options.get("scenes"):
        parts.append("scenes " + ", ".join(options["scenes"]))
    parts.append(f"seed {options.get('seed', 0)}")
    return ", ".join(parts)


def _cell(kind: str, row: dict, key: str) -> str:
    value = row.get(key)
    if kind == "interval":
        return f"{100 * row['free']:.2f} [{100 * row['free_low']:.2f}, {100 * row['free_high']:.2f}]"
    if kind == "successes":
        return f"{row['successes']}/{row['runs']}"
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if kind == "ms":
        return terminal.milliseconds(value)
    if kind == "count":
        return terminal.count(round(value))     # a mean of counts to the nearest whole
    if kind == "number":
        return f"{value:,.1f}"
    if kind == "percents":
        return " ".join(f"{100 * v:.0f}" for v in value)
    return str(value)


def format_result(experiment, result: dict, command: str = "") -> str:
    """The table (the study's column beside our first figure column), the note and the findings."""
    columns = list(experiment.columns)
    figure = next((i for i, c in enumerate(columns) if c.kind in ("ms", "interval", "percents")), len(columns) - 1)
    columns.insert(figure + 1, experiment.study_column)
    header = [c.header for c in columns]
    lines = [[_cell(c.kind, row, c.key) for c in columns] for row in result["rows"]]
    widths = [max(len(text) for text in column) for column in zip(header, *lines)]
    numeric = [c.kind not in ("text",) or c is experiment.study_column for c in columns]

    def line(cells):
        return "  ".join(text.rjust(w) if right else text.ljust(w) for text, w, right in zip(cells, widths, numeric))

    out = [f"{experiment.source}: {experiment.title} ({_describe_options(result['options'])})",
           line(header), "  ".join("-" * w for w in widths), *(line(cells) for cells in lines)]
    for row in result["rows"]:
        segments = row.get("segment_mean_s")
        if segments:
            out.append(f"  {row['variant']}: segment means " + " / ".join(f"{terminal.milliseconds(s)} ms"
                                                                          for s in segments))
    if experiment.note:
        out.append(f"note: {experiment.note}")
    for finding in result["findings"]:
        if finding["holds"]:
            out.append(f"finding holds: {finding['statement']} ({finding['figures']})")
        else:
            out.append(f"finding does NOT hold: {finding['statement']}: {finding['figures']}")
    return "\n".join(out)


def _list(experiments: dict, as_json: bool) -> int:
    entries = [{"name": e.name, "source": e.source, "title": e.title, "bench": e.bench,
                "options": sorted({OPTION_FLAGS[o] for o in e.options}),
                "findings": [f.statement for f in e.findings]} for e in experiments.values()]
    if as_json:
        json.dump({"experiments": entries, "not_in_the_study": NOT_IN_THE_STUDY}, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return EXIT_OK
    width = max(len(e["name"]) for e in entries)
    source_width = max(len(e["source"]) for e in entries)
    for e in entries:
        also = f" (also workbench bench {e['bench']})" if e["bench"] else ""
        print(f"{e['name']:<{width}}  {e['source']:<{source_width}}  {e['title']}{also}")
    for name, text in NOT_IN_THE_STUDY.items():
        print(f"{name:<{width}}  {'-':<{source_width}}  {text}")
    return EXIT_OK
