"""The LM-first stage of the constraint formulation and the pruned exact verification behind it."""

import numpy as np
import pytest

from drake_hyperik.arm._kinematics import PAPER_ARM, tip_position
from drake_hyperik.bench._clutter import paper_scene_files
from drake_hyperik.ik._clutter import build_clutter
from drake_hyperik.ik._clutter_lm import LmScreen
from drake_hyperik.ik._starts import random_configurations
from drake_hyperik.scenario._load import load_scenario
from drake_hyperik.scenario._options import clutter_options
from drake_hyperik.scenario._schema import ObstacleConfig
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._points import LinkPointModel, colliding_points
from drake_hyperik.scene._verify import CollisionVerifier

SCENES = {p.stem: p for p in paper_scene_files()}


def test_lm_screen_reaches_the_target_and_stops_at_the_first_clear_answer():
    """Each row the screen solves reaches the target by D-H FK, its m and g equal numpy's counts, and it stops at g = 0."""
    sc = load_scenario(SCENES["fig13_mixed"])
    lo, hi = build_scene(sc.obstacles).box_bounds_m()
    problem = build_clutter(sc.arm_spec(), build_scene(sc.obstacles), clutter_options(sc))
    screen, p = problem._screen, sc.targets_m()[1]
    assert screen.rho2(p) == 0.0  # a target outside every grown box: g counts every axis point
    margin = PAPER_ARM.link_radius_m + problem.options.clearance_m
    Qc = screen.random_starts(np.random.default_rng(0), 64)
    out = np.zeros((64, 3))
    k = screen.run(p, Qc, 0, 64, out)
    Q = np.array([screen.to_plant(q) for q in Qc[:k]])
    assert np.allclose(tip_position(PAPER_ARM, Q), p, atol=1e-9)
    assert np.array_equal(out[:k, 1], colliding_points(PAPER_ARM, Q, lo, hi, LinkPointModel()))
    grown = colliding_points(PAPER_ARM, Q, lo - margin, hi + margin, LinkPointModel())
    moving = screen.gfirst
    assert moving >= 1  # the paper's base link never moves
    assert np.all(out[:k, 2] <= grown)
    assert np.all(out[: k - 1, 2] > 0) and (k == 64 or out[k - 1, 2] == 0)


@pytest.mark.parametrize("name", ["fig13_mixed", "fig16_duct"])
def test_lm_first_answers_keep_the_clearance_by_exact_distances(name):
    """An answer the LM stage returns keeps the clearance asked by an independent verifier's exact distances."""
    sc = load_scenario(SCENES[name])
    scene = build_scene(sc.obstacles)
    problem = build_clutter(sc.arm_spec(), scene, clutter_options(sc))
    fresh = CollisionVerifier(sc.arm_spec(), scene)
    stages = set()
    for i, p in enumerate(sc.targets_m()):
        for s in range(3):
            r = problem.solve(p, seed=s * 1000 + i)
            assert r.success
            stages.add(r.solver)
            d = min(t[2] for t in fresh.distances(r.q))
            assert d >= problem.options.clearance_m - 1e-9
            assert np.linalg.norm(fresh.model.tip_position(r.q) - p) <= problem.options.tolerance_m
            assert r.checks["points_in_boxes"] >= 0
    assert "lm" in stages


@pytest.mark.parametrize("count", [4, 40])
def test_pruned_check_gives_the_exact_least_distance(count):
    """The check's near-pair query gives the same least distance and pair as the all-pairs query, near or far."""
    rng = np.random.default_rng(1)
    centres = [[20 + 15 * k, 0, 45] for k in range(4)] + rng.uniform(-80, 80, (count - 4, 3)).tolist()
    scene = build_scene(
        [ObstacleConfig(name=f"s{k}", kind="sphere", position_mm=c, radius_mm=3) for k, c in enumerate(centres)]
    )
    verifier = CollisionVerifier(PAPER_ARM, scene)
    for q in [np.zeros(PAPER_ARM.num_positions), *rng.uniform(-1, 1, (12, PAPER_ARM.num_positions))]:
        full = min(verifier.distances(q), key=lambda t: t[2])
        report = verifier.check(q)
        assert report.min_distance_m == pytest.approx(full[2], abs=1e-12)
        assert report.closest_pair == full[:2]


def test_check_of_the_same_joints_is_not_recomputed():
    """Checking the same joints twice returns the stored report, with the box count added when asked."""
    scene = build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[30, 0, 30], radius_mm=5)])
    verifier = CollisionVerifier(PAPER_ARM, scene)
    q = np.zeros(PAPER_ARM.num_positions)
    first = verifier.check(q, count_points=False)
    assert first.box_points == -1
    again = verifier.check(q)
    assert again is first and again.box_points >= 0


def test_random_starts_are_random_configurations_in_chain_order():
    """The screen's starts are ``random_configurations``'s draws from the same generator state, in chain columns."""
    sc = load_scenario(SCENES["fig12_three_spheres"])
    problem = build_clutter(sc.arm_spec(), build_scene(sc.obstacles), clutter_options(sc))
    screen: LmScreen = problem._screen
    Qc = screen.random_starts(np.random.default_rng(5), 16)
    Q = random_configurations(problem.arm, np.random.default_rng(5), 16)
    assert np.array_equal(Qc, screen.counter.chain_q(Q))


def test_a_target_near_a_box_leaves_out_the_points_any_answer_has_in_its_grown_box():
    """``rho2`` is the margin less the target's distance to the nearest box (squared), and 0 away from every box."""
    sc = load_scenario(SCENES["fig13_mixed"])
    problem = build_clutter(sc.arm_spec(), build_scene(sc.obstacles), clutter_options(sc))
    screen = problem._screen
    lo, hi = screen.counter.lower, screen.counter.upper
    for p in sc.targets_m():
        d = np.min(np.linalg.norm(np.maximum(np.maximum(lo - p, p - hi), 0.0), axis=1))
        expected = max(screen.margin_m - d, 0.0)
        assert np.sqrt(screen.rho2(p)) == pytest.approx(expected, rel=1e-5, abs=1e-12)
    assert screen.rho2(np.array([1.0, 1.0, 1.0])) == 0.0


@pytest.mark.parametrize("name", ["fig16_duct", "fig17_frame"])
def test_box_constraint_is_implied_where_the_boxes_are_the_shapes(name):
    """In a scene of axis-aligned boxes, every configuration whose exact distances keep the clearance meets the box constraint."""
    sc = load_scenario(SCENES[name])
    scene = build_scene(sc.obstacles)
    problem = build_clutter(sc.arm_spec(), scene, clutter_options(sc))
    assert problem._constraint_is_exact
    ev = problem.distance_binding.evaluator()
    rng = np.random.default_rng(3)
    kept = 0
    for q in random_configurations(problem.arm, rng, 200):
        report = problem.verifier.check(q, count_points=False)
        if report.min_distance_m >= problem.options.clearance_m:
            kept += 1
            assert np.all(ev.Eval(q) <= ev.upper_bound() + 1e-6)
    assert kept > 0
