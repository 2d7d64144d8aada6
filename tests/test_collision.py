"""The paper's collision detection: link points (axis or cylinder surface) and Table 2's box test."""

import numpy as np
import pytest

from drake_hyperik.arm._kinematics import PAPER_ARM, ArmSpec, joint_centres
from drake_hyperik.errors import InputError
from drake_hyperik.scene._points import (
    LinkPointModel,
    colliding_points,
    link_points,
    penalty_objective_mm2,
    points_in_boxes,
)


def test_twenty_points_per_twenty_mm_link_from_end_to_end():
    """Each 20 mm link carries 20 axis points, the first and last at its joint centres."""
    q = np.random.default_rng(0).uniform(-3, 3, PAPER_ARM.num_positions)
    pts, owner = link_points(PAPER_ARM, q)
    assert pts.shape == (100, 3)
    assert np.all(np.bincount(owner) == 20)
    c = joint_centres(PAPER_ARM, q)
    for k in range(PAPER_ARM.num_links):
        mine = pts[owner == k]
        np.testing.assert_allclose(mine[0], c[k], atol=1e-15)
        np.testing.assert_allclose(mine[-1], c[k + 1], atol=1e-15)
    arm = ArmSpec(modules=1, link_lengths_m=(0.01, 0.035))
    _, owner = link_points(arm, np.zeros(3))
    assert list(np.bincount(owner)) == [10, 35]


def test_link_points_follow_the_drake_links(paper_model):
    """The numpy link segments start at the Drake link bodies' origins and end at the tip frame."""
    q = np.random.default_rng(1).uniform(-3, 3, PAPER_ARM.num_positions)
    c = joint_centres(PAPER_ARM, q)
    for k, X in enumerate(paper_model.link_poses(q)):
        np.testing.assert_allclose(X.translation(), c[k], atol=1e-12)
    np.testing.assert_allclose(paper_model.tip_position(q), c[-1], atol=1e-12)


def test_cylinder_points_lie_on_the_link_surface():
    """Cylinder-model points are one link radius from their link's axis, circle_points per axis point."""
    q = np.random.default_rng(2).uniform(-3, 3, PAPER_ARM.num_positions)
    model = LinkPointModel("cylinder", circle_points=6)
    pts, owner = link_points(PAPER_ARM, q, model)
    assert pts.shape == (600, 3)
    c = joint_centres(PAPER_ARM, q)
    for k in range(PAPER_ARM.num_links):
        a, b = c[k], c[k + 1]
        u = (b - a) / np.linalg.norm(b - a)
        rel = pts[owner == k] - a
        radial = rel - np.outer(rel @ u, u)
        np.testing.assert_allclose(np.linalg.norm(radial, axis=1), PAPER_ARM.link_radius_m, rtol=1e-9)


def test_points_in_boxes_is_table_2():
    """The vectorised test equals Table 2's loop, bounds included, over random points and boxes."""
    rng = np.random.default_rng(3)
    pts = rng.integers(0, 5, size=(2, 40, 3)).astype(float)  # integer grid: many points on faces
    lo = rng.integers(0, 3, size=(5, 3)).astype(float)
    hi = lo + rng.integers(0, 3, size=(5, 3))
    got = points_in_boxes(pts, lo, hi)
    for i in range(2):
        for p in range(40):
            for b in range(5):
                P = pts[i, p]
                want = (
                    (lo[b, 0] <= P[0] <= hi[b, 0]) and (lo[b, 1] <= P[1] <= hi[b, 1]) and (lo[b, 2] <= P[2] <= hi[b, 2])
                )
                assert got[i, p, b] == want


def test_batched_counts_equal_one_at_a_time():
    """colliding_points over a batch equals the counts of each configuration alone."""
    rng = np.random.default_rng(4)
    q = rng.uniform(-3, 3, size=(7, PAPER_ARM.num_positions))
    lo = np.array([[-0.02, -0.02, 0.03], [0.0, 0.0, 0.0]])
    hi = np.array([[0.02, 0.02, 0.06], [0.03, 0.03, 0.03]])
    for model in (LinkPointModel(), LinkPointModel("cylinder")):
        batch = colliding_points(PAPER_ARM, q, lo, hi, model)
        assert batch.shape == (7,)
        assert list(batch) == [int(colliding_points(PAPER_ARM, qi, lo, hi, model)) for qi in q]


def test_eq6_adds_the_penalty_per_colliding_point():
    """At zero (links 2-5 along +x at z = 20 mm), a box around link 3 adds 100 per point inside to D^2 (mm^2)."""
    q = np.zeros(PAPER_ARM.num_positions)  # tip at (80, 0, 20) mm
    lo, hi = np.array([[0.0205, -1e-3, 0.019]]), np.array([[0.0395, 1e-3, 0.021]])
    pts, owner = link_points(PAPER_ARM, q)
    n_in = int(colliding_points(PAPER_ARM, q, lo, hi))
    assert n_in == int(np.sum((pts[:, 0] >= 0.0205) & (pts[:, 0] <= 0.0395))) and n_in > 10
    assert set(owner[(pts[:, 0] >= 0.0205) & (pts[:, 0] <= 0.0395)]) == {2}
    target = np.array([0.083, 0.004, 0.020])
    f = penalty_objective_mm2(PAPER_ARM, q, target, lo, hi)
    assert f == pytest.approx(25.0 + 100.0 * n_in)
    assert penalty_objective_mm2(PAPER_ARM, q, target, lo[:0], hi[:0]) == pytest.approx(25.0)


def test_bad_point_models_are_input_errors():
    """Unknown link models and non-positive densities raise InputError naming the field."""
    with pytest.raises(InputError, match="link_model"):
        LinkPointModel("spheres")
    with pytest.raises(InputError, match="points_per_m"):
        LinkPointModel(points_per_m=0)
    with pytest.raises(InputError, match="circle_points"):
        LinkPointModel("cylinder", circle_points=2)
