"""One path from a scene and overrides to a planner (scenes/request.py): every setting is
honoured or rejected by name."""

from __future__ import annotations

import numpy as np
import pytest

import workbench
from workbench.planning.problem import Termination
from workbench.scenes.files import load_scene
from workbench.scenes.request import PlanOverrides, check_plan_settings, resolve_plan_request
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
    assert halton.sampler == "halton" and planner_for(halton.segments[0], world).sampler == "halton"
    # Halton sequences ignore the seed, uniform sampling does not
    np.testing.assert_array_equal(grown_vertices(halton, world, 0), grown_vertices(halton, world, 7))
    uniform = resolve_plan_request(with_planner(sampler="uniform"), world=world)
    assert not np.array_equal(grown_vertices(uniform, world, 0)[2:], grown_vertices(uniform, world, 7)[2:])


def test_scene_options_and_overrides_are_honoured(world):
    scene = with_planner(planner="rdt-classic", options={"step_size": 0.5}, bidirectional=False)
    request = resolve_plan_request(scene, world=world)
    assert request.options.step_size == 0.5 and request.options.bidirectional is False
    assert planner_for(request, world).step_size == 0.5
    request = resolve_plan_request(scene, PlanOverrides(bidirectional=True, options={"goal_bias": 0.2}), world=world)
    assert request.options.bidirectional is True and request.options.goal_bias == 0.2
    assert request.options.step_size == 0.5
    # the scene's options belong to its planner: another planner does not inherit them
    other = resolve_plan_request(scene, PlanOverrides(planner="prm-classic"), world=world)
    assert other.planner == "prm-classic" and other.options.max_samples is None


@pytest.mark.parametrize("settings,overrides,named", [
    ({"sampler": "sobol"}, None, "unknown sampler 'sobol'"),
    ({"planner": "rrt-star"}, None, "planner.planner: unknown planner 'rrt-star'"),
    ({"options": {"max_nieghbors": 3}, "planner": "prm-classic"}, None, r"no option\(s\) \['max_nieghbors'\]"),
    ({"options": {"step_size": "long"}, "planner": "rdt-classic"}, None, "'step_size': 'long' is not a number"),
    ({}, PlanOverrides(sampler="grid"), "unknown sampler 'grid'"),
    ({}, PlanOverrides(task="no_such_task"), "has no task 'no_such_task'"),
    ({}, PlanOverrides(options={"mode": "connect-all"}), r"no option\(s\) \['mode'\]"),
    ({}, PlanOverrides(planner="rdtprm", options={"mode": "all"}), "rdtprm mode must be one of"),
])
def test_bad_settings_are_rejected_by_name(settings, overrides, named):
    scene = with_planner(**settings)
    with pytest.raises(SceneError, match=named):
        check_plan_settings(scene, overrides)
    with pytest.raises(SceneError, match=named):
        workbench.plan(scene, **({} if overrides is None else
                                 {k: v for k, v in vars(overrides).items() if v is not None and k != "use_via"}))


def test_checking_loads_no_geometry():
    import subprocess
    import sys

    code = ("import sys; from workbench.scenes.files import load_scene; from workbench.scenes.request import "
            "check_plan_settings, PlanOverrides; check_plan_settings(load_scene('kr16_cell_pillar'), "
            "PlanOverrides(planner='prm-star', options={'max_samples': 9})); "
            "print(sorted(m for m in ('fcl', 'numba', 'trimesh') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_resolution_override(world):
    scene = load_scene(SCENE)
    request = resolve_plan_request(scene, PlanOverrides(resolution=2 * world.space.resolution))
    assert request.world.space.resolution == pytest.approx(2 * world.space.resolution)
    with pytest.raises(SceneError, match="differs from the given world"):
        resolve_plan_request(scene, PlanOverrides(resolution=2 * world.space.resolution), world=world)


def test_plan_goes_through_the_request(world):
    result = workbench.plan(load_scene(SCENE), seed=3, time_limit=5.0, sampler="halton", world=world)
    assert result.solved and result.details["sampler"] == "halton"
