"""One path from a scene and overrides to a planner (scenes/request.py): every setting is
honoured or rejected by name."""

from __future__ import annotations

import numpy as np
import pytest

import workbench
from workbench.planning.problem import Termination
from workbench.scenes.files import load_scene
from workbench.scenes.request import PlanSettings, check_plan_settings, resolve_plan_request
from workbench.scenes.schema import SceneError
from workbench.scenes.segments import planner_for

SCENE = "kr16_cell_pillar"


def with_planner(**settings):
    scene = load_scene(SCENE)
    return scene.model_copy(update={"planner": scene.planner.model_copy(update=settings)})


@pytest.fixture(scope="module")
def world():
    from workbench.scenes.world import build_world

    return build_world(load_scene(SCENE))


def grown_vertices(request, world, seed: int) -> np.ndarray:
    planner = planner_for(request.segments[0], world)
    problem = request.problem
    problem.seed = seed
    planner.solve(problem, Termination.iterations(40))
    return planner.graph().vertices


def test_scene_sampler_halton_is_honoured(world):
    halton = resolve_plan_request(with_planner(sampler="halton"), world=world)
    assert halton.sampler.name == "halton" and planner_for(halton.segments[0], world).sampler.name == "halton"
    # Halton sequences ignore the seed, uniform sampling does not
    np.testing.assert_array_equal(grown_vertices(halton, world, 0), grown_vertices(halton, world, 7))
    uniform = resolve_plan_request(with_planner(sampler="uniform"), world=world)
    assert not np.array_equal(grown_vertices(uniform, world, 0)[2:], grown_vertices(uniform, world, 7)[2:])


def test_scene_options_and_overrides_are_honoured(world):
    scene = with_planner(planner="rdt-classic", options={"step_size": 0.5}, bidirectional=False)
    request = resolve_plan_request(scene, world=world)
    assert request.options.step_size == 0.5 and request.options.bidirectional is False
    assert planner_for(request, world).step_size == 0.5
    request = resolve_plan_request(scene, PlanSettings(bidirectional=True, options={"goal_bias": 0.2}), world=world)
    assert request.options.bidirectional is True and request.options.goal_bias == 0.2
    assert request.options.step_size == 0.5
    # the scene's options belong to its planner: another planner does not inherit them
    other = resolve_plan_request(scene, PlanSettings(planner="prm-classic"), world=world)
    assert other.planner == "prm-classic" and other.options.max_samples is None


@pytest.mark.parametrize("settings,overrides,named", [
    ({"sampler": "sobol"}, {}, "unknown sampler 'sobol'"),
    ({"planner": "rrt-star"}, {}, "planner.planner: unknown planner 'rrt-star'"),
    ({"options": {"max_nieghbors": 3}, "planner": "prm-classic"}, {}, r"no option\(s\) \['max_nieghbors'\]"),
    ({"options": {"step_size": "long"}, "planner": "rdt-classic"}, {}, "'step_size': 'long' is not a number"),
    ({"sampler": "grid", "sampler_options": {"per_axis": 0}}, {}, r"planner.sampler_options.per_axis: Input should be"),
    ({"sampler": "bridge"}, {"sampler_options": {"length": 2.0, "widht": 1}},
     "sampler_options.widht: sampler 'bridge' has no such parameter"),
    ({"sampler": "halton"}, {"sampler_options": {"per_axis": 3}}, "sampler_options.per_axis: sampler 'halton' has no"),
    ({}, {"sampler": "grid", "sampler_options": {"source": "halton"}}, "sampler_options.source: sampler 'grid' has no"),
    ({}, {"sampler": "bridge", "sampler_options": {"source": "bridge"}}, "sampler_options.source: source must be one of"),
    ({}, {"task": "no_such_task"}, "has no task 'no_such_task'"),
    ({}, {"options": {"mode": "connect-all"}}, r"no option\(s\) \['mode'\]"),
    ({}, {"planner": "rdtprm", "options": {"mode": "all"}}, "rdtprm mode must be one of"),
    ({}, {"time_limit": -1.0}, "time_limit: Input should be greater than 0"),
    ({}, {"use_via": False}, "use_via: only a task has intermediate configurations"),
])
def test_bad_settings_are_rejected_by_name(settings, overrides, named):
    """Whether the settings model refuses them (the edge) or the check against the scene does."""
    scene = with_planner(**settings)
    with pytest.raises(SceneError, match=named):
        check_plan_settings(scene, PlanSettings.checked(**overrides))
    with pytest.raises(SceneError, match=named):
        workbench.plan(scene, **overrides)


def test_every_sampler_plans_from_its_name(world):
    """All samplers of the catalogue reach a planner from a scene's settings, with parameters."""
    from workbench.planning import catalog

    parameters = {"grid": {"per_axis": 3, "shuffle": True}, "dispersion": {"pool_size": 200},
                  "bridge": {"length": 40.0, "max_candidates_per_sample": 20}, "halton": {"scramble": True}}
    for name in catalog.sampler_names():
        scene = with_planner(planner="prm-visibility", sampler=name, sampler_options=parameters.get(name, {}))
        request = resolve_plan_request(scene, world=world)
        planner = planner_for(request.segments[0], world)
        assert planner.sampler == request.sampler and request.sampler.name == name
        planner.construct(Termination.iterations(30), request.problem.active_joints, request.problem.start, 0)
        assert planner.samples_drawn > 0, name


def test_checking_loads_no_geometry():
    import subprocess
    import sys

    code = ("import sys; from workbench.scenes.files import load_scene; from workbench.scenes.request import "
            "check_plan_settings, PlanSettings; check_plan_settings(load_scene('kr16_cell_pillar'), "
            "PlanSettings(planner='prm-star', options={'max_samples': 9})); "
            "print(sorted(m for m in ('fcl', 'numba', 'trimesh') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_resolution_override(world):
    scene = load_scene(SCENE)
    request = resolve_plan_request(scene, PlanSettings(resolution=2 * world.space.resolution))
    assert request.world.space.resolution == pytest.approx(2 * world.space.resolution)
    with pytest.raises(SceneError, match="differs from the given world"):
        resolve_plan_request(scene, PlanSettings(resolution=2 * world.space.resolution), world=world)


def test_plan_goes_through_the_request(world):
    result = workbench.plan(load_scene(SCENE), seed=3, time_limit=5.0, sampler="halton", world=world)
    assert result.solved and result.details["sampler"] == "halton"
