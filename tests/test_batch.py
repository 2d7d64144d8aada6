"""The batched Levenberg-Marquardt solves many targets at once, each verified by Drake FK."""

import math

import numpy as np

from drake_hyperik.arm._kinematics import PAPER_ARM, ArmSpec, tip_position
from drake_hyperik.arm._plant import build_model
from drake_hyperik.ik._batch import BatchOptions, solve_ik_batch
from drake_hyperik.ik._fast import lm_solve_many


def test_batch_solves_every_random_target_to_paper_precision(paper_model):
    """300 random reachable targets in one batch: all verified with error <= 1e-6 mm."""
    rng = np.random.default_rng(4)
    P = tip_position(PAPER_ARM, rng.uniform(-math.pi, math.pi, (300, 9)))
    results = solve_ik_batch(paper_model, P, seed=1)
    assert len(results) == 300
    for r, p in zip(results, P):
        assert r.success
        assert np.linalg.norm(tip_position(PAPER_ARM, r.q) - p) <= 1e-9
        assert r.seed == 1


def test_unconverged_targets_are_not_called_success(paper_model):
    """Without fallback, an out-of-reach target in the batch is reported unsolved, the others solved."""
    P = np.array([[0.018, 0.018, 0.02], [0.5, 0.0, 0.0], [0.028, 0.028, 0.02]])
    results = solve_ik_batch(paper_model, P, seed=0, options=BatchOptions(fallback=False))
    assert [r.success for r in results] == [True, False, True]
    assert results[1].status == "not_solved"


def test_joint_limits_are_kept_by_projection():
    """With joint limits, the kernel's and the batch's answers stay within them."""
    lim = math.radians(50)
    arm = ArmSpec(q_lower_rad=(-lim,) * 9, q_upper_rad=(lim,) * 9)
    rng = np.random.default_rng(2)
    P = tip_position(arm, rng.uniform(-lim, lim, (50, 9)))
    q0 = rng.uniform(-lim, lim, (50, 9))
    q, err, _ = lm_solve_many(arm, P, q0, max_iterations=60)
    assert np.all(np.abs(q) <= lim + 1e-12)
    assert np.mean(err < 1e-12) > 0.8
    model = build_model(arm)
    for r in solve_ik_batch(model, P, seed=0):
        assert r.success and np.all(np.abs(r.q) <= lim + 1e-9)
