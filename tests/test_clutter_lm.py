"""The LM-first stage of the constraint formulation and the pruned exact verification behind it."""

import numpy as np
import pytest

from drake_hyperik.arm._kinematics import PAPER_ARM, tip_position
from drake_hyperik.bench._clutter import paper_scene_files
from drake_hyperik.ik._clutter import build_clutter
from drake_hyperik.ik._clutter_lm import lm_candidates
from drake_hyperik.scenario._load import load_scenario
from drake_hyperik.scenario._options import clutter_options
from drake_hyperik.scenario._schema import ObstacleConfig
from drake_hyperik.scene._box_count import BoxIndex
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._points import LinkPointModel
from drake_hyperik.scene._verify import CollisionVerifier

SCENES = {p.stem: p for p in paper_scene_files()}


def test_lm_candidates_reach_the_target_and_come_best_eq6_first():
    """Every LM answer reaches the target by D-H FK and the answers are sorted by their Eq. (6) value."""
    sc = load_scenario(SCENES["fig13_mixed"])
    lo, hi = build_scene(sc.obstacles).box_bounds_m()
    p = sc.targets_m()[0]
    Q, f, err = lm_candidates(
        PAPER_ARM,
        p,
        np.random.default_rng(0),
        count=16,
        boxes=BoxIndex(lo, hi),
        point_model=LinkPointModel(),
        box_penalty=100.0,
    )
    assert Q.shape == (16, PAPER_ARM.num_positions) and np.all(np.diff(f) >= 0)
    reached = err <= 1e-9
    assert reached.any()
    assert np.allclose(tip_position(PAPER_ARM, Q[reached]), p, atol=1e-9)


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


def test_pruned_check_gives_the_exact_least_distance():
    """The check's near-pair query gives the same least distance and pair as the all-pairs query, near or far."""
    scene = build_scene(
        [ObstacleConfig(name=f"s{k}", kind="sphere", position_mm=[20 + 15 * k, 0, 45], radius_mm=3) for k in range(4)]
    )
    verifier = CollisionVerifier(PAPER_ARM, scene)
    rng = np.random.default_rng(1)
    for q in [np.zeros(PAPER_ARM.num_positions), *rng.uniform(-1, 1, (5, PAPER_ARM.num_positions))]:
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
