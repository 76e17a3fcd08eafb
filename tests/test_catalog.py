"""One catalogue line is all a new planner or sampler needs besides its module: a toy of each,
added to the catalogue here, appears in the command line's help, the OpenAPI document's
enumerations and the GUI's Plan tab, and plans from a scene's settings and from a flag."""

from __future__ import annotations

from typing import ClassVar

import pytest

from workbench.planning import catalog
from workbench.planning.options import RDTOptions
from workbench.planning.planners.rdt import RDTConnect
from workbench.planning.sampling import UniformSampler


class ToyPlanner(RDTConnect):
    """RDT-connect under another name: what a new planner's module would hold."""

    name = "toy-connect"


class ToyParameters(catalog.SamplerParameters):
    corner: float = 0.0


class CornerSampler(UniformSampler):
    """Uniform samples; it records the ``corner`` parameter it was built with, to show that a
    new sampler's parameters reach it."""

    built_with: ClassVar[list[float]] = []

    def __init__(self, space, active_joints=None, base=None, seed: int = 0, corner: float = 0.0):
        super().__init__(space, active_joints, base, seed)
        CornerSampler.built_with.append(corner)


TOY_PLANNER = catalog.PlannerEntry("toy-connect", "tree", RDTOptions, ToyPlanner, "a toy: RDT-connect renamed")
TOY_SAMPLER = catalog.SamplerEntry("toy-corner", "base", ToyParameters, CornerSampler, "a toy: uniform renamed")


@pytest.fixture
def toys(monkeypatch):
    monkeypatch.setitem(catalog.PLANNERS, TOY_PLANNER.name, TOY_PLANNER)      # the one line each
    monkeypatch.setitem(catalog.SAMPLERS, TOY_SAMPLER.name, TOY_SAMPLER)


def test_the_toys_are_in_the_command_line_help(toys, capsys):
    from workbench.cli import main

    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "toy-connect (tree)" in text and "toy-corner (corner)" in text
    with pytest.raises(SystemExit):
        main(["roadmap", "--help"])
    assert "toy-corner" in capsys.readouterr().out


def test_the_toys_are_in_the_openapi_enumerations(toys, tmp_path):
    from workbench.server.api import Settings, create_app

    app = create_app(Settings(data_dir=tmp_path, max_concurrent_jobs=1, warmup=False, gui_port=1))
    components = app.openapi()["components"]["schemas"]
    plan = components["PlanParams"]["properties"]
    assert "toy-connect" in plan["planner"]["anyOf"][0]["enum"]
    assert "toy-corner" in plan["sampler"]["anyOf"][0]["enum"]
    assert "toy-connect:uni" in components["BenchParams"]["properties"]["planners"]["items"]["enum"]
    assert "toy-corner" in components["PlannerSettings"]["properties"]["sampler"]["enum"]
    assert "toy-connect" not in components["RoadmapParams"]["properties"]["planner"]["enum"]   # a tree planner


def test_the_toys_are_in_the_gui_plan_tab(toys):
    from workbench.gui.panels.planning import planner_choices, sampler_choices

    assert "toy-connect" in planner_choices() and "toy-corner" in sampler_choices()


def test_the_toys_plan_from_a_scene_and_from_flags(toys, capsys):
    import workbench
    from workbench.cli import EXIT_OK, main

    scene = workbench.load_scene("kr16_cell_pillar")
    scene = scene.model_copy(update={"planner": scene.planner.model_copy(
        update={"planner": "toy-connect", "sampler": "toy-corner", "sampler_options": {"corner": 1.0}})})
    result = workbench.plan(scene, seed=1, time_limit=5.0)
    assert result.solved and result.planner == "toy-connect" and result.details["sampler"] == "toy-corner"
    assert CornerSampler.built_with[-1] == 1.0
    assert main(["plan", "kr16_cell_pillar", "--planner", "toy-connect", "--sampler", "toy-corner",
                 "--sampler-option", "corner=0.5", "--time-limit", "5"]) == EXIT_OK
    assert capsys.readouterr().out.startswith("toy-connect: success") and CornerSampler.built_with[-1] == 0.5


def test_without_the_line_the_names_are_refused():
    from workbench.scenes.schema import SceneError
    from workbench.scenes.settings import PlanSettings

    with pytest.raises(SceneError, match="planner: unknown planner 'toy-connect'"):
        PlanSettings.checked(planner="toy-connect")
    with pytest.raises(SceneError, match="sampler: unknown sampler 'toy-corner'"):
        PlanSettings.checked(sampler="toy-corner")


def test_families_give_the_lists():
    assert catalog.planner_names("roadmap") == ("prm-classic", "prm-visibility", "prm-star")
    assert catalog.planner_names("tree") == ("rdt-classic", "rdt-visibility", "rdt-connect")
    assert catalog.bidirectional_planners() == catalog.planner_names("tree")
    assert catalog.planner_names("goal-set") == ("rdtprm",)
    assert set(catalog.sampler_names("filter")) == {"bridge", "near-obstacle", "far-from-obstacle"}
    with pytest.raises(ValueError, match="'rdt-connect' is a tree planner; this needs a roadmap planner"):
        catalog.check_planner_name("rdt-connect", family="roadmap")
