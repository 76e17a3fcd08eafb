"""The study's C-space tables (4.2, 4.3, 4.4) recomputed with our models, as rows for
``workbench study diagonals|free-abstract|free-workshop`` (:mod:`workbench.studies.commands`).

Our metric weights are physical (metres moved per joint unit, docs/algorithms.md#metric), so
our diagonals are not the study's units; the free ratios are directly comparable. Free ratios
come with a 95 % Wilson interval.
"""

from __future__ import annotations

from workbench.analysis.cspace import diagonal_report, free_ratio
from workbench.scenes.files import load_scene
from workbench.scenes.world import build_world
from workbench.studies.experiments import ABSTRACT_SCENES, WORKSHOP, Progress, no_progress

PRESET_LABELS = {"all": "1 all", "no_hands": "2 no hands", "arms": "3 arms only",
                 "no_hands_left_arm": "4 no hands/left arm", "right_arm": "5 right arm"}
ABSTRACT_PRESETS = ("no_hands", "arms")


def _free(report) -> dict:
    return {"free": report.ratio, "free_low": report.ci_low, "free_high": report.ci_high}


def diagonals(samples: int = 100_000, seed: int = 0, progress: Progress | None = None) -> list[dict]:
    """Table 4.2, per preset: diagonal, checks to cross it, and the free ratio without
    obstacles (self-collision only)."""
    report = progress or no_progress
    world = build_world(load_scene("justin_empty"))
    rows = []
    for done, preset in enumerate(world.robot.presets):
        report(done, len(world.robot.presets), PRESET_LABELS.get(preset, preset))
        diagonal = diagonal_report(world, preset)
        free = free_ratio(world, preset, samples=samples, seed=seed, with_obstacles=False)
        rows.append({"preset": preset, "label": PRESET_LABELS.get(preset, preset), "dof": diagonal.dof,
                     "diagonal": diagonal.diagonal, "checks": diagonal.checks_to_cross, "samples": samples,
                     **_free(free)})
    report(len(rows), len(rows))
    return rows


def free_abstract(samples: int = 100_000, seed: int = 0, progress: Progress | None = None) -> list[dict]:
    """Table 4.3: the free ratio of presets 2 and 3 in each abstract scene (robot at x 1.2, y 1.0)."""
    report = progress or no_progress
    total, rows = len(ABSTRACT_SCENES) * len(ABSTRACT_PRESETS), []
    for name in ABSTRACT_SCENES:
        world = build_world(load_scene(name))
        for preset in ABSTRACT_PRESETS:
            report(len(rows), total, f"{name} {preset}")
            free = free_ratio(world, preset, samples=samples, seed=seed)
            rows.append({"scene": name, "preset": preset, "label": PRESET_LABELS[preset], "dof": free.dof,
                         "samples": samples, **_free(free)})
    report(total, total)
    return rows


def free_workshop(samples: int = 100_000, seed: int = 0, progress: Progress | None = None) -> list[dict]:
    """Table 4.4: the free ratio of every preset in the workshop (the base roams the whole
    floor where it is active; otherwise it stays at the first task's start)."""
    report = progress or no_progress
    world = build_world(load_scene(WORKSHOP))
    base = world.configuration(world.scene.tasks[0].start) if world.scene.tasks else None
    rows = []
    for preset in world.robot.presets:
        report(len(rows), len(world.robot.presets), PRESET_LABELS.get(preset, preset))
        free = free_ratio(world, preset, samples=samples, seed=seed, base=base)
        rows.append({"preset": preset, "label": PRESET_LABELS.get(preset, preset), "dof": free.dof,
                     "samples": samples, **_free(free)})
    report(len(rows), len(rows))
    return rows
