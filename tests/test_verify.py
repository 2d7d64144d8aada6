"""Verification: exact SceneGraph distances between the links and the true shapes, not their boxes."""

import numpy as np
import pytest

from drake_hyperik.arm._kinematics import PAPER_ARM
from drake_hyperik.scenario._schema import ObstacleConfig
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._verify import CollisionVerifier

ZERO = np.zeros(PAPER_ARM.num_positions)  # link 1 up the z axis, links 2-5 along +x at z = 20 mm


def _scene(*configs):
    return build_scene([ObstacleConfig(**c) for c in configs])


@pytest.fixture(scope="module")
def four_shapes():
    return CollisionVerifier(
        PAPER_ARM,
        _scene(
            dict(name="ball", kind="sphere", position_mm=[30, 0, 30], radius_mm=5),
            dict(name="cone", kind="cone", position_mm=[50, 0, 0], radius_mm=6, height_mm=14),
            dict(name="post", kind="cylinder", position_mm=[50, 10, 20], radius_mm=3, height_mm=20),
            dict(name="cube", kind="box", position_mm=[70, 0, 30], size_mm=[4, 4, 4]),
        ),
    )


def test_exact_distances_to_each_shape(four_shapes):
    """Each shape's least distance to the 2 mm links is the hand-computed one (sphere 3, cone apex 4, post 5, cube 6 mm)."""
    best = {}
    for link, ob, d in four_shapes.distances(ZERO):
        best[ob] = min(best.get(ob, np.inf), d)
    assert best["ball"] == pytest.approx(3e-3, abs=1e-9)
    # A cylinder link against a cylinder, box or mesh is solved iteratively (GJK): ~1e-6 m.
    assert best["cone"] == pytest.approx(4e-3, abs=3e-6)
    assert best["post"] == pytest.approx(5e-3, abs=3e-6)
    assert best["cube"] == pytest.approx(6e-3, abs=3e-6)


def test_only_link_obstacle_pairs_are_reported(four_shapes):
    """Every pair is one link against one obstacle part: 5 links x 4 shapes, no link-link pairs."""
    pairs = four_shapes.distances(ZERO)
    assert len(pairs) == 20
    assert {p[0] for p in pairs} == {f"link{k}" for k in range(1, 6)}
    assert {p[1] for p in pairs} == {"ball", "cone", "post", "cube"}


def test_report_of_a_free_configuration(four_shapes):
    """A clear configuration reports its least distance, the closest pair and no colliding pairs."""
    report = four_shapes.check(ZERO)
    assert report.collision_free and report.colliding_pairs == []
    assert report.min_distance_m == pytest.approx(3e-3, abs=1e-9)
    assert report.closest_pair == ("link3", "ball")
    j = report.to_json()
    assert j["min_distance_mm"] == pytest.approx(3.0, abs=1e-6) and j["collision_free"] is True


def test_penetration_is_a_collision_even_when_no_link_point_is_in_the_box():
    """A sphere 1 mm into link 3's cylinder collides although the axis points stay out of its box."""
    verifier = CollisionVerifier(
        PAPER_ARM, _scene(dict(name="ball", kind="sphere", position_mm=[30, 0, 26], radius_mm=5))
    )
    report = verifier.check(ZERO)
    assert not report.collision_free
    assert report.box_points == 0  # the paper's segment model misses it
    ((link, ob, d),) = report.colliding_pairs
    assert (link, ob) == ("link3", "ball") and d == pytest.approx(-1e-3, abs=1e-9)
    ok, figures = verifier.accept(ZERO)
    assert not ok and figures["colliding_pairs"][0]["distance_mm"] == pytest.approx(-1.0, abs=1e-6)


def test_true_shape_not_box_decides():
    """A link through a sphere's box corner but clear of the sphere is collision free."""
    # Sphere centred 4.5 mm beside and 4.5 mm above link 3's axis: its box (radius 4) reaches the
    # axis region diagonally, the sphere itself stays 4.5 * sqrt(2) - 4 - 2 = 0.364 mm away.
    verifier = CollisionVerifier(
        PAPER_ARM, _scene(dict(name="ball", kind="sphere", position_mm=[30, 4.5, 24.5], radius_mm=4))
    )
    report = verifier.check(ZERO)
    assert report.collision_free
    assert report.min_distance_m == pytest.approx(4.5e-3 * np.sqrt(2) - 6e-3, abs=1e-9)


def test_no_obstacles_is_free_at_infinite_distance():
    """Without obstacles every configuration is free and the least distance is infinite."""
    report = CollisionVerifier(PAPER_ARM, build_scene([])).check(ZERO)
    assert report.collision_free and report.min_distance_m == np.inf and report.to_json()["min_distance_mm"] is None
