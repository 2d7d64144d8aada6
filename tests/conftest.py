"""Shared fixtures: the paper's arm model (built once per session) and the path tests' cases."""

import pytest
from path_cases import HOME, LINE

from drake_hyperik.arm._kinematics import PAPER_ARM
from drake_hyperik.arm._plant import build_model


@pytest.fixture(scope="session")
def paper_model():
    return build_model(PAPER_ARM)


@pytest.fixture(scope="module")
def line_solutions(paper_model):
    """Redundancy resolution and the baseline along LINE from HOME (seed 3), both verified."""
    from drake_hyperik.paths._baseline import solve_path_baseline
    from drake_hyperik.paths._redundancy import solve_path
    from drake_hyperik.paths._verify import verify_path

    rr = verify_path(paper_model, solve_path(paper_model, LINE, q_home=HOME, seed=3))
    base = verify_path(paper_model, solve_path_baseline(paper_model, LINE, q_home=HOME, seed=3))
    return rr, base


@pytest.fixture(scope="module")
def sphere_scene():
    """A sphere between the base and a semicircle behind it (as fig19, smaller and closer)."""
    from drake_hyperik.paths._check import ObstacleCheck
    from drake_hyperik.scenario._schema import ObstacleConfig
    from drake_hyperik.scene._obstacles import build_scene
    from drake_hyperik.scene._verify import filter_self_collisions

    scene = build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[34, 0, 32], radius_mm=7)])
    model = build_model(PAPER_ARM, scene.exact_geometry())
    filter_self_collisions(model)
    return model, ObstacleCheck(PAPER_ARM, scene)
