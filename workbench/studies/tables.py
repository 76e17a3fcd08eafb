"""The study's C-space tables (4.2, 4.3, 4.4) recomputed with our models, as a rerunnable
benchmark: ``python -m workbench.studies.tables [--samples 100000] [--seed 0] [--table 4.2]``.

Each table prints our numbers beside the study's (where the study gives them). Our metric
weights are physical (metres moved per joint unit, docs/algorithms.md#metric), so our diagonals are not the
study's units; the free ratios are directly comparable.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

from workbench.analysis.cspace import diagonal_report, free_ratio
from workbench.scenes.files import load_scene
from workbench.scenes.world import build_world

PRESET_LABELS = {"all": "1 all", "no_hands": "2 no hands", "arms": "3 arms only",
                 "no_hands_left_arm": "4 no hands/left arm", "right_arm": "5 right arm"}
STUDY_DIAGONAL = {"all": 894, "no_hands": 699, "arms": 547, "no_hands_left_arm": 425, "right_arm": 273}
STUDY_FREE = {"all": 0.744, "no_hands": 76.5, "arms": 78.5, "no_hands_left_arm": 87.0, "right_arm": 88.1}  # %
ABSTRACT_SCENES = ["justin_empty", "justin_wall_0.5", "justin_wall_1.0", "justin_plate", "justin_two_plates"]


@dataclass
class Table:
    title: str
    header: list[str]
    rows: list[list[str]]
    seconds: float

    def format(self) -> str:
        widths = [max(len(h), *(len(r[i]) for r in self.rows)) for i, h in enumerate(self.header)]
        line = "  ".join(h.ljust(w) if i == 0 else h.rjust(w) for i, (h, w) in enumerate(zip(self.header, widths)))
        out = [self.title, line, "-" * len(line)]
        for row in self.rows:
            out.append("  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths))))
        out.append(f"({self.seconds:.1f} s)")
        return "\n".join(out)


def _percent(report) -> str:
    return f"{100 * report.ratio:.2f} [{100 * report.ci_low:.2f}, {100 * report.ci_high:.2f}]"


def table_4_2(samples: int = 100_000, seed: int = 0) -> Table:
    """Per preset: diagonal, checks to cross it, free ratio without obstacles (self-collision)."""
    started = time.perf_counter()
    world = build_world(load_scene("justin_empty"))
    rows = []
    for preset in world.robot.presets:
        diagonal = diagonal_report(world, preset)
        free = free_ratio(world, preset, samples=samples, seed=seed, with_obstacles=False)
        rows.append([PRESET_LABELS.get(preset, preset), str(diagonal.dof), f"{diagonal.diagonal:.0f}",
                     str(STUDY_DIAGONAL.get(preset, "")), str(diagonal.checks_to_cross), _percent(free),
                     f"{STUDY_FREE[preset]:g}" if preset in STUDY_FREE else ""])
    return Table(f"Table 4.2 - Justin presets, no obstacles ({samples} samples, seed {seed}; free % with 95 % "
                 f"Wilson interval)",
                 ["preset", "DoF", "diagonal", "study", "checks", "free % (ours)", "study %"], rows,
                 time.perf_counter() - started)


def table_4_3(samples: int = 100_000, seed: int = 0, presets=("no_hands", "arms")) -> Table:
    """Free ratio of presets 2 and 3 in the abstract scenes (robot at x 1.2, y 1.0)."""
    started = time.perf_counter()
    rows = []
    for name in ABSTRACT_SCENES:
        world = build_world(load_scene(name))
        rows.append([name] + [_percent(free_ratio(world, p, samples=samples, seed=seed)) for p in presets])
    return Table(f"Table 4.3 - free % in the abstract scenes ({samples} samples, seed {seed})",
                 ["scene"] + [PRESET_LABELS[p] for p in presets], rows, time.perf_counter() - started)


def table_4_4(samples: int = 100_000, seed: int = 0) -> Table:
    """Free ratio of every preset in the workshop (the base roams the whole floor where it is
    active; otherwise it stays at the first task's start)."""
    started = time.perf_counter()
    world = build_world(load_scene("justin_workshop"))
    base = world.configuration(world.scene.tasks[0].start) if world.scene.tasks else None
    rows = []
    for preset in world.robot.presets:
        with_obstacles = free_ratio(world, preset, samples=samples, seed=seed, base=base)
        rows.append([PRESET_LABELS.get(preset, preset), str(with_obstacles.dof), _percent(with_obstacles)])
    return Table(f"Table 4.4 - free % in the workshop ({samples} samples, seed {seed})",
                 ["preset", "DoF", "free % (ours)"], rows, time.perf_counter() - started)


TABLES = {"4.2": table_4_2, "4.3": table_4_3, "4.4": table_4_4}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--table", choices=sorted(TABLES), action="append")
    args = parser.parse_args(argv)
    for key in args.table or sorted(TABLES):
        print(TABLES[key](args.samples, args.seed).format())
        print()


if __name__ == "__main__":
    main()
