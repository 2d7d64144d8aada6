"""The compiled Eq. (6) count (scene.point_kernel) against the numpy points of scene.points."""

import numpy as np
import pytest

from drake_hyperik.arm._kinematics import PAPER_ARM, ArmSpec
from drake_hyperik.ik._starts import random_configurations
from drake_hyperik.scene._point_kernel import PointCounter
from drake_hyperik.scene._points import LinkPointModel, colliding_points, link_points


def _boxes(rng, count):
    centres = PAPER_ARM.shoulder_m + rng.uniform(-0.08, 0.08, (count, 3))
    centres[0] = PAPER_ARM.shoulder_m  # one box every configuration's first links cross
    half = rng.uniform(0.002, 0.02, (count, 3))
    return centres - half, centres + half


@pytest.mark.parametrize(
    "model",
    [
        LinkPointModel(),
        LinkPointModel(link_model="cylinder"),
        LinkPointModel(points_per_m=300.0, skip_base_link=True),
        LinkPointModel(link_model="cylinder", circle_points=5, skip_base_link=True),
    ],
)
@pytest.mark.parametrize("count", [1, 7, 60])
def test_counts_equal_the_numpy_points_in_boxes(model, count):
    """The compiled count of every configuration equals the numpy (point, box) count of the same points."""
    rng = np.random.default_rng(count)
    lo, hi = _boxes(rng, count)
    Q = random_configurations(PAPER_ARM, rng, 300)
    counts = PointCounter(PAPER_ARM, lo, hi, model).counts(Q)
    assert np.array_equal(counts, colliding_points(PAPER_ARM, Q, lo, hi, model))
    assert counts.sum() > 0


def test_grown_axis_only_count_is_the_axis_points_in_grown_boxes():
    """With grow_m and axis_only the count is that of the axis points in boxes grown by grow_m."""
    rng = np.random.default_rng(3)
    lo, hi = _boxes(rng, 20)
    Q = random_configurations(PAPER_ARM, rng, 200)
    model = LinkPointModel(link_model="cylinder")
    got = PointCounter(PAPER_ARM, lo, hi, model, grow_m=0.003, axis_only=True).counts(Q)
    assert np.array_equal(got, colliding_points(PAPER_ARM, Q, lo - 0.003, hi + 0.003, LinkPointModel()))


def test_skeleton_of_a_longer_arm_is_that_of_joint_centres():
    """On a 17-DOF arm the count of boxes around each link point is one per point, as numpy places them."""
    arm = ArmSpec.uniform(8)
    q = random_configurations(arm, np.random.default_rng(1), 1)[0]
    pts = link_points(arm, q)[0]
    counter = PointCounter(arm, pts - 1e-7, pts + 1e-7)
    assert counter.counts(q) >= len(pts)
    assert counter.counts(q[None, :]).shape == (1,)


def test_no_boxes_count_zero():
    """Without boxes every configuration counts zero, in the batch's shape."""
    counts = PointCounter(PAPER_ARM, np.zeros((0, 3)), np.zeros((0, 3))).counts(
        np.zeros((2, 3, PAPER_ARM.num_positions))
    )
    assert counts.shape == (2, 3) and not counts.any()


def test_eq6_of_one_configuration_is_the_numpy_objective():
    """``eq6_mm2`` equals scene.points.penalty_objective_mm2 (squared mm distance plus the penalty per point)."""
    from drake_hyperik.scene._points import penalty_objective_mm2

    rng = np.random.default_rng(5)
    lo, hi = _boxes(rng, 12)
    counter = PointCounter(PAPER_ARM, lo, hi)
    target = PAPER_ARM.shoulder_m + np.array([0.03, 0.01, 0.02])
    for q in random_configurations(PAPER_ARM, rng, 50):
        want = float(penalty_objective_mm2(PAPER_ARM, q, target, lo, hi, penalty=100.0))
        assert counter.eq6_mm2(q, target, 100.0) == pytest.approx(want, rel=1e-12, abs=1e-9)


def test_plain_python_backend_counts_and_solves_alike(tmp_path):
    """Without numba (DRAKE_HYPERIK_NO_NUMBA=1) the count is the same and the LM stage of a paper scene still verifies."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    code = (
        "import sys, numpy as np\n"
        "from drake_hyperik.arm._kinematics import PAPER_ARM\n"
        "from drake_hyperik.bench._clutter import paper_scene_files\n"
        "import drake_hyperik.ik._chain_kernel as chain_kernel\n"
        "from drake_hyperik.ik._clutter import build_clutter\n"
        "from drake_hyperik.ik._starts import random_configurations\n"
        "from drake_hyperik.scenario._load import load_scenario\n"
        "from drake_hyperik.scenario._options import clutter_options\n"
        "from drake_hyperik.scene._obstacles import build_scene\n"
        "from drake_hyperik.scene._point_kernel import PointCounter\n"
        "assert chain_kernel.BACKEND == 'python'\n"
        "sc = load_scenario(paper_scene_files()[2])\n"
        "scene = build_scene(sc.obstacles)\n"
        "lo, hi = scene.box_bounds_m()\n"
        "Q = random_configurations(PAPER_ARM, np.random.default_rng(4), 100)\n"
        "r = build_clutter(sc.arm_spec(), scene, clutter_options(sc)).solve(sc.targets_m()[0], seed=0)\n"
        "assert r.success, r.reason\n"
        "np.save(sys.argv[1], PointCounter(PAPER_ARM, lo, hi).counts(Q))\n"
    )
    out = tmp_path / "counts.npy"
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, DRAKE_HYPERIK_NO_NUMBA="1", PYTHONPATH=str(root))
    subprocess.run([sys.executable, "-c", code, str(out)], env=env, check=True)
    from drake_hyperik.bench._clutter import paper_scene_files
    from drake_hyperik.scenario._load import load_scenario
    from drake_hyperik.scene._obstacles import build_scene

    lo, hi = build_scene(load_scenario(paper_scene_files()[2]).obstacles).box_bounds_m()
    Q = random_configurations(PAPER_ARM, np.random.default_rng(4), 100)
    assert np.array_equal(np.load(out), PointCounter(PAPER_ARM, lo, hi).counts(Q))


@pytest.mark.parametrize("rho_mm", [0.0, 4.0, 30.0])
def test_count_away_from_a_target_is_axis_points_far_off_and_surface_points_near(rho_mm):
    """``count_axis_away`` counts the axis points in a box beyond rho of the target, and near it their circles in the box shrunk by the radius."""
    from drake_hyperik.scene._point_kernel import count_axis_away, skeleton_walk

    rng = np.random.default_rng(11)
    lo, hi = _boxes(rng, 12)
    counter = PointCounter(PAPER_ARM, lo, hi, LinkPointModel())
    radius = PAPER_ARM.link_radius_m
    Q = random_configurations(PAPER_ARM, rng, 200)
    axis, owner = link_points(PAPER_ARM, Q, LinkPointModel())
    ring, _ = link_points(PAPER_ARM, Q, LinkPointModel(link_model="cylinder"))
    c = len(counter.cosv)
    total = 0
    for q, pts, surf in zip(Q, axis, ring):
        skeleton_walk(counter.geom, counter.skel, counter.chain_q(q), counter.C, counter.aw, counter.ow)
        target = counter.C[-1].copy()  # the tool point: the last link's points are near it
        got = count_axis_away(
            counter.C,
            counter.wts,
            counter.wstart,
            1,
            lo,
            hi,
            target,
            (rho_mm * 1e-3) ** 2,
            radius,
            counter.cosv,
            counter.sinv,
        )
        want = 0
        for j in np.flatnonzero(owner >= 1):
            inside = np.all((pts[j] >= lo) & (pts[j] <= hi), axis=1)
            if np.linalg.norm(pts[j] - target) < rho_mm * 1e-3:
                circle = surf[j * c : (j + 1) * c]
                want += int(
                    np.sum(
                        np.all((circle[:, None] >= lo + radius) & (circle[:, None] <= hi - radius), axis=2)[:, inside]
                    )
                )
            else:
                want += int(np.sum(inside))
        assert got == want
        total += got
    assert total > 0
